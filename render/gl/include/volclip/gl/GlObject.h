#pragma once

#include <epoxy/gl.h>

#include <utility>

namespace volclip::gl {

/// A move-only owner of one GL object name. `Traits::destroy(GLuint)` deletes it; the
/// destructor skips id 0 and never throws. The context that made it must be current when it
/// is destroyed, and must outlive it.
template <class Traits>
class GlObject {
public:
    GlObject() = default;
    explicit GlObject(GLuint id) : id_(id) {}
    GlObject(const GlObject&) = delete;
    GlObject& operator=(const GlObject&) = delete;
    GlObject(GlObject&& other) noexcept : id_(std::exchange(other.id_, 0)) {}
    GlObject& operator=(GlObject&& other) noexcept
    {
        if (this != &other) {
            reset();
            id_ = std::exchange(other.id_, 0);
        }
        return *this;
    }
    ~GlObject() { reset(); }

    GLuint id() const { return id_; }
    explicit operator bool() const { return id_ != 0; }
    void reset()
    {
        if (id_ == 0) return;
        Traits::destroy(id_);
        id_ = 0;
    }

private:
    GLuint id_ = 0;
};

struct BufferTraits {
    static void destroy(GLuint id) { glDeleteBuffers(1, &id); }
};
struct TextureTraits {
    static void destroy(GLuint id) { glDeleteTextures(1, &id); }
};
struct FramebufferTraits {
    static void destroy(GLuint id) { glDeleteFramebuffers(1, &id); }
};
struct RenderbufferTraits {
    static void destroy(GLuint id) { glDeleteRenderbuffers(1, &id); }
};
struct SamplerTraits {
    static void destroy(GLuint id) { glDeleteSamplers(1, &id); }
};
struct VertexArrayTraits {
    static void destroy(GLuint id) { glDeleteVertexArrays(1, &id); }
};
struct ShaderTraits {
    static void destroy(GLuint id) { glDeleteShader(id); }
};
struct ProgramTraits {
    static void destroy(GLuint id) { glDeleteProgram(id); }
};
struct QueryTraits {
    static void destroy(GLuint id) { glDeleteQueries(1, &id); }
};

using Buffer = GlObject<BufferTraits>;
using Texture = GlObject<TextureTraits>;
using Framebuffer = GlObject<FramebufferTraits>;
using Renderbuffer = GlObject<RenderbufferTraits>;
using VertexArray = GlObject<VertexArrayTraits>;
using Sampler = GlObject<SamplerTraits>;
using Shader = GlObject<ShaderTraits>;
using Program = GlObject<ProgramTraits>;
using Query = GlObject<QueryTraits>;

/// DSA creation (glCreate*), so the object exists with its target fixed before first bind.
inline Texture createTexture(GLenum target)
{
    GLuint id = 0;
    glCreateTextures(target, 1, &id);
    return Texture(id);
}
inline Buffer createBuffer()
{
    GLuint id = 0;
    glCreateBuffers(1, &id);
    return Buffer(id);
}
inline Framebuffer createFramebuffer()
{
    GLuint id = 0;
    glCreateFramebuffers(1, &id);
    return Framebuffer(id);
}
inline Renderbuffer createRenderbuffer()
{
    GLuint id = 0;
    glCreateRenderbuffers(1, &id);
    return Renderbuffer(id);
}
inline VertexArray createVertexArray()
{
    GLuint id = 0;
    glCreateVertexArrays(1, &id);
    return VertexArray(id);
}
inline Sampler createSampler()
{
    GLuint id = 0;
    glCreateSamplers(1, &id);
    return Sampler(id);
}
inline Query createQuery(GLenum target)
{
    GLuint id = 0;
    glCreateQueries(target, 1, &id);
    return Query(id);
}

} // namespace volclip::gl
