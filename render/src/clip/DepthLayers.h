#pragma once

#include "clip/ClipPart.h"
#include "clip/LayerTargets.h"

namespace volclip::render {

/// The depth-layer family (paper §3-§5, and peeling beyond it): the clip mesh is rasterized into
/// depth layers per frame, inside the screen rectangle of its bounding box; along a pixel's ray
/// each layer is a crossing that flips the object's inside state (clip.glsl). A technique says
/// how many layers it needs and how it makes them (makeLayers); the rest is here.
class DepthLayers : public ClipPart {
public:
    /// Uploads the object's mesh (throws volclip::Error without one).
    explicit DepthLayers(const ClipObject& object);

    static constexpr ClipFamily kFamily = ClipFamily::DepthLayers;
    ClipFamily family() const final { return kFamily; }
    void beginFrame() final;
    void prepare(const ClipObject& object, LayerTargets& targets, const ClipFrame& frame,
                 int& nextLayer) final;
    int layerCount() const final { return layerCount_; }
    void addDefines(const ClipSet& clips, std::vector<std::string>& defines) const override;
    void bind(const ClipObject& object, std::size_t index, const gl::Program& program,
              const io::Grid& volumeGrid, GLuint linearSampler) const override;
    glm::ivec4 footprint(const ClipObject& object, const glm::dmat4& clipFromWorld,
                         glm::ivec2 size) const final;
    std::size_t gpuBytes(const ClipObject& object) const final;

protected:
    /// What a technique's makeLayers gets: the object and the frame, the mesh, its projection,
    /// its screen rectangle (not empty; the scissor is set to it), and whether the transform
    /// mirrors it (its counter-clockwise triangles then face away).
    struct LayerJob {
        const ClipObject& object;
        const ClipFrame& frame;
        const ClipMesh& mesh;
        glm::mat4 clipFromObject;
        glm::ivec4 rect;
        bool mirrored;
    };
    /// Render this object's layers from `firstLayer` on into `targets`; returns how many.
    virtual int makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer) = 0;

    /// Techniques whose layers start inside the object when the eye is (peeling) say so.
    void setEyeInside(bool inside) { eyeInside_ = inside; }

private:
    ClipMesh mesh_;
    glm::dvec3 boxLow_{0.0}; // the mesh's bounding box, object space
    glm::dvec3 boxHigh_{0.0};
    // The last frame's layers.
    bool prepared_ = false;
    int layerFirst_ = 0;
    int layerCount_ = 0;
    bool eyeInside_ = false;
    glm::ivec4 rect_{0};
};

} // namespace volclip::render
