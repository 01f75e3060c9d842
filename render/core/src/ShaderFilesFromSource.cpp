#include "volclip/render/ShaderSource.h"

#include <fstream>
#include <sstream>

namespace volclip::render {

// Built with VOLCLIP_SHADERS_FROM_SOURCE: shaders are read from the source tree at every load,
// so an edited shader takes effect without rebuilding.
ShaderFileProvider builtinShaderFiles()
{
    return [](const std::string& name) -> std::optional<std::string> {
        std::ifstream in(std::string(VOLCLIP_SHADER_DIR) + "/" + name, std::ios::binary);
        if (!in) in.open(std::string(VOLCLIP_SHADER_DIR) + "/include/" + name, std::ios::binary);
        if (!in) return std::nullopt;
        std::ostringstream text;
        text << in.rdbuf();
        return text.str();
    };
}

} // namespace volclip::render
