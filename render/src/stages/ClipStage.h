#pragma once

#include "clip/ClipPart.h"
#include "clip/LayerTargets.h"
#include "stages/RayCasterStage.h"

#include "volclip/gl/GlObject.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

namespace volclip::render {

/// The clip objects and planes (paper §3-§6), GPU side (CLIP, clip.glsl): one part per object,
/// of its technique (render/src/clip), which holds its uploads, renders its depth layers per
/// frame, and adds its #defines and uniforms to the ray caster; the layer targets the depth
/// techniques share; and the clip set's own shape in the ray caster. The planes apply to every
/// program, the objects to the programs built with clipping. Knows no technique by name. Needs
/// a current context.
class ClipStage final : public RayCasterStage {
public:
    /// Upload the objects' meshes and clip volumes (once per clip set, not per frame). A
    /// technique that lacks its geometry throws volclip::Error; the planes apply even then.
    void setClipSet(const ClipSet& clips);
    /// Probe or cut and the overlay only: no upload.
    void setAppearance(ClipMode mode, float overlayOpacity, bool overlayWireframe)
    {
        clips_.mode = mode;
        clips_.overlayOpacity = overlayOpacity;
        clips_.overlayWireframe = overlayWireframe;
    }
    /// As many planes as the clip set has.
    void setPlanes(const std::vector<ClipPlane>& planes);
    void setTransform(std::size_t object, const glm::dmat4& worldFromObject);
    /// Off: neither the objects nor the planes clip.
    void setEnabled(bool enabled) { enabled_ = enabled; }
    /// Clip objects clip (the programs are built with clipping).
    bool active() const { return enabled_ && !clips_.empty(); }
    ClipMode mode() const { return clips_.mode; }

    /// Pixels (x0, y0, x1, y1) of a `size` viewport outside which every ray misses every object
    /// (the screen rectangles of their bounding boxes, after prepare() for that frame): there no
    /// object holds a sample, so a cut keeps them all and a probe none. The whole viewport when
    /// the eye is inside an object (or its box).
    glm::ivec4 footprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const;

    /// The #defines that compile the clip set's shape into a program with clipping: object
    /// count, techniques, operations, mode and the features in use (clip-surface shading needs
    /// the program to light samples).
    void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const override;
    /// Render the depth layers of this frame at the viewport's size.
    void prepare(const StageFrame& frame) override;
    /// The planes' uniforms; with clipping, the objects' uniforms and textures too.
    void bind(const gl::Program& program, const ProgramShape& shape,
              const StageFrame& frame) const override;
    std::size_t gpuBytes() const override;

    /// Layers each object had in the last frame (depth-peel: its depth complexity, capped; 0
    /// for voxel objects), and whether the cap ended the peeling for any.
    const std::vector<int>& layerCounts() const { return layerCount_; }
    bool peelCapReached() const { return targets_.capReached(); }

private:
    ClipSet clips_;
    bool enabled_ = true;
    /// One per object: its technique's part (ClipTechniques.cpp).
    std::vector<std::unique_ptr<ClipPart>> parts_;
    std::vector<int> layerCount_;
    LayerTargets targets_;
    // The voxel objects' clip volumes, trilinear, for their gradients (binary ones are nearest).
    gl::Sampler linearSampler_;
};

} // namespace volclip::render
