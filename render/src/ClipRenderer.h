#pragma once

#include "clip/ClipPart.h"
#include "clip/LayerTargets.h"

#include "volclip/gl/GlObject.h"
#include "volclip/io/Grid.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

#include <memory>
#include <string>
#include <vector>

namespace volclip::render {

/// GPU side of the clip objects: one part per object, of its technique (render/src/clip), which
/// holds its uploads, renders its depth layers per frame, and adds its #defines and uniforms to
/// the ray caster; the layer targets the depth techniques share; and the clip set's own shape
/// in the ray caster (clip.glsl). Knows no technique by name. Needs a current context.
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

    /// Layers each object had in the last frame (depth-peel: its depth complexity, capped; 0
    /// for voxel objects), and whether the cap ended the peeling for any.
    const std::vector<int>& layerCounts() const { return layerCount_; }
    bool peelCapReached() const { return targets_.capReached(); }

    std::size_t gpuBytes() const;

private:
    ClipSet clips_;
    /// One per object: its technique's part (ClipTechniques.cpp).
    std::vector<std::unique_ptr<ClipPart>> parts_;
    std::vector<int> layerCount_;
    LayerTargets targets_;
    // The voxel objects' clip volumes, trilinear, for their gradients (binary ones are nearest).
    gl::Sampler linearSampler_;
};

} // namespace volclip::render
