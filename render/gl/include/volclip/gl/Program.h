#pragma once

#include "volclip/gl/Debug.h"
#include "volclip/gl/GlObject.h"
#include "volclip/render/ShaderSource.h"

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
/// stage. A compile or link error is a bug in volclip or a limit of the driver, never bad input:
/// it throws volclip::InternalError whose message names the stage's file and has the driver's
/// log, its lines as `file:line` of the original source. Requires a current context.
Program buildProgram(const std::vector<ShaderStage>& stages,
                     const std::vector<std::string>& defines);

/// The same from the shader files that `files` provides (tests build broken shaders with it).
Program buildProgram(const std::vector<ShaderStage>& stages,
                     const std::vector<std::string>& defines,
                     const render::ShaderFileProvider& files);

/// A uniform's location in `program` by name; -1 where the program has none, which
/// glProgramUniform* ignores (a variant without the feature). The one lookup of uniforms.
inline GLint uniformLocation(const Program& program, const char* name)
{
    return glGetUniformLocation(program.id(), name);
}
inline GLint uniformLocation(const Program& program, const std::string& name)
{
    return uniformLocation(program, name.c_str());
}

} // namespace volclip::gl
