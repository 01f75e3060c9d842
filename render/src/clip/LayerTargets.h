#pragma once

#include "volclip/gl/GlObject.h"
#include "volclip/io/Mesh.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

#include <cstddef>

namespace volclip::render {

/// A clip mesh on the GPU: its vertex array, and the buffers the layer shaders also read for
/// the wireframe (wireframe.glsl).
struct ClipMesh {
    gl::VertexArray vertexArray;
    gl::Buffer positions;
    gl::Buffer triangles;
    GLsizei indexCount = 0;

    explicit ClipMesh(const io::Mesh& mesh);
    void bind() const;
};

/// What the depth-layer techniques render into, shared by all objects of a clip set: the
/// nearest-layer framebuffer (depth and normal), the array of every object's layers (depth and
/// normal) that the ray caster reads, the per-pixel fragment lists of one-pass peeling, and the
/// programs that draw into them. Needs a current context.
class LayerTargets {
public:
    /// Build the programs for a clip set (the sort's local array is sized by its peel cap).
    void setClipSet(const ClipSet& clips);

    /// Start a frame: the cap not yet reached.
    void beginFrame() { capReached_ = false; }
    /// Bind the framebuffer for `layers` layers at `size` and the state the layers are drawn
    /// with; returns the draw framebuffer that was bound.
    GLint bind(glm::ivec2 size, int layers);
    /// Restore the state bind() changed, with `previousFramebuffer` bound again.
    void unbind(GLint previousFramebuffer);

    /// The uniforms of the object drawn next, in both layer programs.
    void setObject(const glm::mat4& worldFromObject, bool wireframe, glm::ivec2 size);
    /// The nearest surface of `mesh` (culling `cull`: GL_NONE, GL_BACK, GL_FRONT) into the
    /// nearest-layer framebuffer.
    void renderNearest(const ClipMesh& mesh, const glm::mat4& clipFromObject, GLenum cull,
                       bool frontIsClockwise);
    /// Copy the nearest layer inside `rect` into layer `layer` of the array.
    void keepNearest(const glm::ivec4& rect, int layer);
    /// Depth-peel in one pass: every fragment of `mesh` inside `rect` into layers from
    /// `layerFirst` on, sorted front to back per pixel; returns how many (capped).
    int peelInOnePass(const ClipMesh& mesh, const glm::mat4& clipFromObject, const glm::ivec4& rect,
                      int layerFirst);
    int maxPeelLayers() const { return maxPeelLayers_; }
    bool capReached() const { return capReached_; }

    /// Bind the layer arrays on the ray caster's units.
    void bindLayers() const;
    std::size_t gpuBytes() const;

private:
    void ensure(glm::ivec2 size, int layers);

    gl::Program layerProgram_;
    gl::Program fragmentsProgram_;
    gl::Program sortProgram_;
    gl::Texture fragmentCounts_;
    gl::Buffer depthComplexity_;
    gl::Framebuffer framebuffer_;
    gl::Texture nearest_;
    gl::Texture nearestNormal_;
    gl::Texture layerNormals_;
    gl::Renderbuffer depthBuffer_;
    gl::Texture layers_;
    glm::ivec2 size_{0};
    int layersAllocated_ = 0;
    int maxPeelLayers_ = kDefaultPeelLayers;
    bool capReached_ = false;
};

} // namespace volclip::render
