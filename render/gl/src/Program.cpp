#include "volclip/gl/Program.h"

#include "volclip/io/Error.h"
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

} // namespace

Program buildProgram(const std::vector<ShaderStage>& stages, const std::vector<std::string>& defines)
{
    const auto files = render::builtinShaderFiles();
    Program program(glCreateProgram());
    std::vector<Shader> shaders;
    std::string names;
    for (const auto& stage : stages) {
        const render::ShaderSource source = render::preprocessShader(stage.file, defines, files);
        Shader shader(glCreateShader(stage.type));
        const char* text = source.text.c_str();
        glShaderSource(shader.id(), 1, &text, nullptr);
        glCompileShader(shader.id());
        GLint ok = GL_FALSE;
        glGetShaderiv(shader.id(), GL_COMPILE_STATUS, &ok);
        if (ok != GL_TRUE)
            throw Error("shader " + stage.file + " does not compile:\n" +
                        source.translateLog(shaderLog(shader.id())));
        glAttachShader(program.id(), shader.id());
        shaders.push_back(std::move(shader));
        names += (names.empty() ? "" : " + ") + stage.file;
    }
    glLinkProgram(program.id());
    GLint linked = GL_FALSE;
    glGetProgramiv(program.id(), GL_LINK_STATUS, &linked);
    if (linked != GL_TRUE)
        throw Error("shader program " + names + " does not link:\n" + programLog(program.id()));
    for (const auto& shader : shaders) glDetachShader(program.id(), shader.id());
    return program;
}

void throwOnGlError(const char* what)
{
    const GLenum error = glGetError();
    if (error == GL_NO_ERROR) return;
    const char* name = "unknown";
    switch (error) {
    case GL_INVALID_ENUM: name = "GL_INVALID_ENUM"; break;
    case GL_INVALID_VALUE: name = "GL_INVALID_VALUE"; break;
    case GL_INVALID_OPERATION: name = "GL_INVALID_OPERATION"; break;
    case GL_OUT_OF_MEMORY: name = "GL_OUT_OF_MEMORY"; break;
    case GL_INVALID_FRAMEBUFFER_OPERATION: name = "GL_INVALID_FRAMEBUFFER_OPERATION"; break;
    default: break;
    }
    // Drain the rest so the next check reports its own error.
    while (glGetError() != GL_NO_ERROR) {
    }
    throw Error(std::string(what) + ": OpenGL error " + name);
}

} // namespace volclip::gl
