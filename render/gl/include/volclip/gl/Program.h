#pragma once

#include "volclip/gl/GlObject.h"

#include <string>
#include <vector>

namespace volclip::gl {

/// One stage of a program to build: a shader file name (resolved through the built-in shader
/// files, `#include`s expanded) and its type.
struct ShaderStage {
    GLenum type;
    std::string file;
};

/// Compile and link a program from the built-in shader files with `defines` prepended to every
/// stage. A compile or link error throws volclip::Error whose message names `file:line` of the
/// original source. Requires a current context.
Program buildProgram(const std::vector<ShaderStage>& stages, const std::vector<std::string>& defines);

/// Throw volclip::Error naming `what` when glGetError reports an error (used after uploads and
/// in tests).
void throwOnGlError(const char* what);

} // namespace volclip::gl
