#pragma once

#include "volclip/gl/GlObject.h"
#include "volclip/io/Grid.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/RayMeshIntersector.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

namespace volclip::render {

/// GPU side of the clip objects: mesh buffers and clip volume textures, the per-frame depth
/// layers of the depth techniques, and the ray caster's clip uniforms. Needs a current context.
class ClipRenderer {
public:
    /// Upload the objects' meshes and clip volumes (once per clip set, not per frame).
    void setClipSet(const ClipSet& clips);
    /// Probe or cut and the overlay only: no upload.
    void setAppearance(ClipMode mode, float overlayOpacity, bool overlayWireframe)
    {
        clips_.mode = mode;
        clips_.overlayOpacity = overlayOpacity;
        clips_.overlayWireframe = overlayWireframe;
    }
    bool active() const { return !clips_.empty(); }
    void setTransform(std::size_t object, const glm::dmat4& worldFromObject)
    {
        clips_.objects[object].worldFromObject = worldFromObject;
    }

    /// Render the depth layers of this frame at `size` (the ray caster's viewport) and leave
    /// the previously bound draw framebuffer bound again.
    void prepare(const glm::dmat4& clipFromWorld, const glm::dvec3& eyeWorld, glm::ivec2 size);

    /// Pixels (x0, y0, x1, y1) of a `size` viewport outside which every ray misses every object
    /// (the screen rectangles of their bounding boxes, after prepare() for that frame): there no
    /// object holds a sample, so a cut keeps them all and a probe none. The whole viewport when
    /// the eye is inside an object (or its box).
    glm::ivec4 footprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const;
    ClipMode mode() const { return clips_.mode; }

    /// The #defines that compile the clip set's shape into the ray caster (clip.glsl): object
    /// count, techniques, operations, mode and the features in use. `shading`: the program
    /// lights samples (clip-surface shading needs it).
    std::vector<std::string> shaderDefines(bool shading) const;

    /// Set the clip uniforms of the ray caster program and bind the clip textures, for a volume
    /// on `volumeGrid`.
    void bind(GLuint program, const io::Grid& volumeGrid) const;

    /// Layers each object had in the last frame (depth-peel: its depth complexity, capped) for each object in the last frame, and whether the cap ended
    /// the peeling for any.
    const std::vector<int>& layerCounts() const { return layerCount_; }
    bool peelCapReached() const { return capReached_; }

    std::size_t gpuBytes() const;

private:
    struct GpuObject {
        gl::VertexArray vertexArray;
        gl::Buffer positions;
        gl::Buffer triangles;
        GLsizei indexCount = 0;
        gl::Texture volume;
        gl::Texture blocks; // binary objects: the state of each block (binaryClipBlocks)
        glm::vec3 insideLow{1.0f};   // texture coordinates of the clip volume's inside box
        glm::vec3 insideHigh{0.0f};
        glm::vec3 volumeScale{1.0f}; // lookup coordinates from the clip volume's texture's
        glm::vec3 volumeOffset{0.0f};
        std::size_t volumeBytes = 0;
        std::unique_ptr<RayMeshIntersector> intersector;
        glm::dvec3 boxLow{0.0}; // the mesh's bounding box, object space
        glm::dvec3 boxHigh{0.0};
    };
    int layerCapacity(const ClipObject& object) const;
    void ensureTargets(glm::ivec2 size, int layers);
    static void bindMeshBuffers(const GpuObject& gpu);
    void renderLayer(const GpuObject& gpu, const glm::mat4& clipFromObject, GLenum cull,
                     bool frontIsClockwise);

    ClipSet clips_;
    std::vector<GpuObject> gpu_;
    std::vector<int> layerFirst_;
    std::vector<int> layerCount_;
    std::vector<int> eyeInside_;
    std::vector<glm::ivec4> layerRect_;
    bool capReached_ = false;
    void peelInOnePass(const GpuObject& gpu, const glm::mat4& clipFromObject,
                       const glm::ivec4& rect, int layerFirst, int& layers);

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
    // The voxel objects' clip volumes, trilinear, for their gradients (binary ones are nearest).
    gl::Sampler linearSampler_;
    glm::ivec2 size_{0};
    int layersAllocated_ = 0;
};

} // namespace volclip::render
