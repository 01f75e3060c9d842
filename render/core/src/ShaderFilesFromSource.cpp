#include "volclip/render/ShaderSource.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace volclip::render {

// Built with VOLCLIP_SHADERS_FROM_SOURCE: shaders are read from the source tree at every load,
// so an edited shader takes effect without rebuilding.
ShaderFileProvider storedShaderFiles()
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

std::vector<std::string> storedShaderNames()
{
    std::vector<std::string> names;
    for (const char* folder : {"", "/include"})
        for (const auto& entry :
             std::filesystem::directory_iterator(std::string(VOLCLIP_SHADER_DIR) + folder))
            if (entry.is_regular_file()) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

} // namespace volclip::render
