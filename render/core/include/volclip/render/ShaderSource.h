#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace volclip::render {

/// Where one line of preprocessed shader text came from.
struct SourceLocation {
    std::string file;
    int line = 0;
};

/// Shader text after `#include "name"` expansion and `#define` injection, with a line map so a
/// compiler message can name the original file and line (`clip.glsl:17`).
struct ShaderSource {
    std::string text;
    /// lineMap[n] is the origin of output line n + 1.
    std::vector<SourceLocation> lineMap;

    SourceLocation locate(int outputLine) const;
    /// Rewrite the line references of a GLSL info log ("0:17(5): error", "0(17) : error") as
    /// "file:line".
    std::string translateLog(const std::string& log) const;
};

/// Returns a file's text by name, or nothing when there is no such file.
using ShaderFileProvider = std::function<std::optional<std::string>(const std::string& name)>;

/// Expand `name`: its `#version` line stays first, then one `#define` line per entry of
/// `defines` ("CLIP_DEPTH_PEEL", "STEPS 4"), then the body with each `#include "x.glsl"` replaced
/// by x's expanded text. Each file is expanded once, so include cycles end; a missing file throws
/// volclip::Error naming the file that included it.
ShaderSource preprocessShader(const std::string& name, const std::vector<std::string>& defines,
                              const ShaderFileProvider& files);

/// The shader files built into the binary (or read from the source tree when built with
/// VOLCLIP_SHADERS_FROM_SOURCE), and the one made from the clip technique names:
/// clip_techniques.glsl includes clip_<name>.glsl for each technique of ClipTechnique.
ShaderFileProvider builtinShaderFiles();
/// The names of those files ("raycast.frag", "clip.glsl"), as builtinShaderFiles takes them.
std::vector<std::string> builtinShaderNames();

/// The stored files alone, without the made one (EmbedShaders.cmake, ShaderFilesFromSource.cpp).
ShaderFileProvider storedShaderFiles();
std::vector<std::string> storedShaderNames();

} // namespace volclip::render
