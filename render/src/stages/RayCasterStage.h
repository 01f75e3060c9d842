#pragma once

#include "volclip/gl/GlObject.h"
#include "volclip/gl/Program.h"
#include "volclip/io/Grid.h"
#include "volclip/render/BlockGrid.h"
#include "volclip/render/Camera.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/TransferFunction.h"

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace volclip::render {

/// What one program of the ray caster is built for: a stage's #defines depend on this and on
/// the stage's own inputs (the clip objects' techniques, the tags present).
struct ProgramShape {
    bool mip = false;      ///< maximum intensity projection
    bool shading = false;  ///< samples are lit (SHADING)
    bool withClip = false; ///< the program clips (the clip objects' variant)
    bool slices = false;   ///< the slicing compositor's program
    /// The program of the overlays shown on top, alone (OVERLAY_PASS): the stages that classify
    /// the anatomy (tags, fading) add nothing to it, nor does the clip surface overlay.
    bool overlayPass = false;
};

/// The volume as the stages see it: its grid and blocks, and the transfer function with the
/// mapping of its stored values to intensities (intensity = scale * stored + offset).
struct StageVolume {
    const io::Grid& grid;
    const BlockGrid& blocks;
    const TransferFunction& tf;
    double scale = 1.0;
    double offset = 0.0;
};

/// The frame a stage prepares and binds its uniforms and textures for.
struct StageFrame {
    const OrbitCamera& camera;
    const RenderSettings& settings;
    const RayGeometry& geometry; ///< of the viewport (geometry.size)
    const StageVolume& volume;
    bool mip;
    float step; ///< the sample distance (voxels) the transfer tables are corrected for
};

/// A part of the ray caster beside its core march (clip objects, tags, fading, the slicing
/// compositor), one entry of RayCaster's stage list: the #defines it adds to a program (its
/// GLSL is an include of stages.glsl, under its #define), its work per frame, what it binds to
/// a program, the blocks it makes visible for empty-space skipping, and the GPU memory it
/// holds. A stage that is off adds and prepares nothing, and binds at most the uniforms that
/// say it is off (the clip stage's clipPlaneCount of 0).
class RayCasterStage {
public:
    virtual ~RayCasterStage() = default;

    virtual void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const = 0;

    /// Once per frame, before any program of the frame is bound: what the frame needs made
    /// (tables baked for its step, depth layers rendered for its view). Leaves the draw
    /// framebuffer bound as it found it.
    virtual void prepare(const StageFrame&) {}

    /// Set the stage's uniforms of `program` (built for `shape`) and bind its textures.
    virtual void bind(const gl::Program& program, const ProgramShape& shape,
                      const StageFrame& frame) const = 0;

    /// The occupancy bits (Bindings.h kOccupied*) the stage adds to each block of
    /// `volume.blocks` (`occupied`, one per block, holds the volume's own and the stages' before).
    /// Called when the transfer function or a stage's input changes, not per frame.
    virtual void addOccupancy(const StageVolume& /*volume*/,
                              std::vector<std::uint8_t>& /*occupied*/) const
    {
    }

    /// The transfer function changed: what was made from it is made again before the next frame.
    virtual void transferFunctionChanged() {}

    /// Some samples that clip objects cut away still show through this stage (then a pixel
    /// outside every clip object's footprint may show something in probe mode).
    virtual bool showsClippedAway(bool /*mip*/) const { return false; }

    virtual std::size_t gpuBytes() const = 0;
};

/// The ray caster's transfer tables have this many entries (the tag stage's too).
inline constexpr int kTransferTableSize = 1024;

} // namespace volclip::render
