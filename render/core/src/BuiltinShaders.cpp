#include "volclip/render/Bindings.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/ShaderSource.h"

#include <cctype>

namespace volclip::render {

namespace {

constexpr const char* kClipTechniques = "clip_techniques.glsl";

/// clip_techniques.glsl: each clip technique's own GLSL, by its name ("depth-pair" ->
/// clip_depth_pair.glsl), so a new technique's file is included without editing a shader.
std::string clipTechniquesShader()
{
    std::string text = "// Made by render/core BuiltinShaders.cpp from the clip technique names.\n";
    for (const auto& entry : NameTable<ClipTechnique>::entries) {
        std::string file = shaderToken(entry.name);
        for (char& c : file) c = char(std::tolower(static_cast<unsigned char>(c)));
        text += "#include \"clip_" + file + ".glsl\"\n";
    }
    return text;
}

} // namespace

ShaderFileProvider builtinShaderFiles()
{
    return [stored = storedShaderFiles()](const std::string& name) -> std::optional<std::string> {
        if (name == kClipTechniques) return clipTechniquesShader();
        return stored(name);
    };
}

std::vector<std::string> builtinShaderNames()
{
    std::vector<std::string> names = storedShaderNames();
    names.emplace_back(kClipTechniques);
    return names;
}

} // namespace volclip::render
