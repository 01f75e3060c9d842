#include "volclip/gl/Program.h"

#include "volclip/core/Error.h"
#include "volclip/render/Bindings.h"
#include "volclip/render/ShaderSource.h"

namespace volclip::gl {

namespace {

std::string shaderLog(GLuint shader)
{
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    return log.c_str();
}

std::string programLog(GLuint program)
{
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(std::size_t(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    return log.c_str();
}

/// `log` without the line breaks and spaces it ends with.
std::string trimmed(std::string log)
{
    while (!log.empty() && (log.back() == '\n' || log.back() == ' ')) log.pop_back();
    return log;
}

} // namespace

Program buildProgram(const std::vector<ShaderStage>& stages,
                     const std::vector<std::string>& defines)
{
    return buildProgram(stages, defines, render::builtinShaderFiles());
}

Program buildProgram(const std::vector<ShaderStage>& stages,
                     const std::vector<std::string>& defines,
                     const render::ShaderFileProvider& files)
{
    // The table's VOLCLIP_* numbers first, so every shader can use them.
    std::vector<std::string> allDefines = render::shaderPrelude();
    allDefines.insert(allDefines.end(), defines.begin(), defines.end());
    Program program(glCreateProgram());
    std::vector<Shader> shaders;
    std::string names;
    for (const auto& stage : stages) {
        render::ShaderSource source;
        try {
            source = render::preprocessShader(stage.file, allDefines, files);
        } catch (const Error& e) { // a built-in file missing or malformed: volclip's own fault
            throw InternalError(e.what());
        }
        Shader shader(glCreateShader(stage.type));
        const char* text = source.text.c_str();
        glShaderSource(shader.id(), 1, &text, nullptr);
        glCompileShader(shader.id());
        GLint ok = GL_FALSE;
        glGetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
        if (ok != GL_TRUE)
            throw InternalError("shader " + stage.file + " does not compile",
                                trimmed(source.translateLog(shaderLog(shader.id()))));
        glAttachShader(program.id(), shader.id());
        shaders.push_back(std::move(shader));
        names += (names.empty() ? "" : " + ") + stage.file;
    }
    glLinkProgram(program.id());
    GLint linked = GL_FALSE;
    glGetProgramiv(program.id(), GL_LINK_STATUS, &linked);
    if (linked != GL_TRUE)
        throw InternalError("shader program " + names + " does not link",
                            trimmed(programLog(program.id())));
    for (const auto& shader : shaders) glDetachShader(program.id(), shader.id());
    return program;
}

} // namespace volclip::gl
