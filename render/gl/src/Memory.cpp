#include "volclip/gl/Memory.h"

#include "volclip/io/ReadLimits.h"

#include <epoxy/gl.h>

#include <cstdlib>

namespace volclip::gl {

namespace {

std::size_t textureBytes(GLuint texture)
{
    GLint levels = 0;
    glGetTextureParameteriv(texture, GL_TEXTURE_IMMUTABLE_LEVELS, &levels);
    std::size_t bytes = 0;
    for (GLint level = 0; level < (levels > 0 ? levels : 1); ++level) {
        const auto query = [&](GLenum parameter) {
            GLint value = 0;
            glGetTextureLevelParameteriv(texture, level, parameter, &value);
            return std::size_t(value > 0 ? value : 0);
        };
        // Bits per texel as the GL stores the format (1D arrays count layers as height, 2D
        // arrays and cube maps as depth).
        const std::size_t bits = query(GL_TEXTURE_RED_SIZE) + query(GL_TEXTURE_GREEN_SIZE) +
                                 query(GL_TEXTURE_BLUE_SIZE) + query(GL_TEXTURE_ALPHA_SIZE) +
                                 query(GL_TEXTURE_DEPTH_SIZE) + query(GL_TEXTURE_STENCIL_SIZE);
        bytes += query(GL_TEXTURE_WIDTH) * query(GL_TEXTURE_HEIGHT) * query(GL_TEXTURE_DEPTH) *
                 ((bits + 7) / 8);
    }
    return bytes;
}

} // namespace

std::size_t allocatedBytes(unsigned maxName)
{
    std::size_t bytes = 0;
    for (GLuint name = 1; name <= maxName; ++name) {
        if (glIsTexture(name)) bytes += textureBytes(name);
        if (glIsBuffer(name)) {
            GLint64 size = 0;
            glGetNamedBufferParameteri64v(name, GL_BUFFER_SIZE, &size);
            bytes += std::size_t(size > 0 ? size : 0);
        }
        if (glIsRenderbuffer(name)) {
            const auto query = [&](GLenum parameter) {
                GLint value = 0;
                glGetNamedRenderbufferParameteriv(name, parameter, &value);
                return std::size_t(value > 0 ? value : 0);
            };
            const std::size_t bits =
                query(GL_RENDERBUFFER_RED_SIZE) + query(GL_RENDERBUFFER_GREEN_SIZE) +
                query(GL_RENDERBUFFER_BLUE_SIZE) + query(GL_RENDERBUFFER_ALPHA_SIZE) +
                query(GL_RENDERBUFFER_DEPTH_SIZE) + query(GL_RENDERBUFFER_STENCIL_SIZE);
            bytes +=
                query(GL_RENDERBUFFER_WIDTH) * query(GL_RENDERBUFFER_HEIGHT) * ((bits + 7) / 8);
        }
    }
    return bytes;
}

std::optional<std::uint64_t> reportedFreeGpuBytes()
{
    if (const char* value = std::getenv("VOLCLIP_GPU_MEMORY"))
        if (const auto bytes = io::parseMemorySize(value)) return *bytes;
    const std::uint64_t kib = 1024;
    if (epoxy_has_gl_extension("GL_NVX_gpu_memory_info")) {
        GLint available = 0; // GPU_MEMORY_INFO_CURRENT_AVAILABLE_VIDMEM_NVX, in KiB
        glGetIntegerv(0x9049, &available);
        if (glGetError() == GL_NO_ERROR && available > 0) return std::uint64_t(available) * kib;
    }
    if (epoxy_has_gl_extension("GL_ATI_meminfo")) {
        GLint free[4] = {}; // TEXTURE_FREE_MEMORY_ATI: total free, largest block, ... in KiB
        glGetIntegerv(0x87FC, free);
        if (glGetError() == GL_NO_ERROR && free[0] > 0) return std::uint64_t(free[0]) * kib;
    }
    return std::nullopt;
}

} // namespace volclip::gl
