#pragma once

#include "volclip/gl/GlObject.h"
#include "volclip/render/Camera.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RenderSettings.h"

#include <cstddef>
#include <string>
#include <vector>

namespace volclip::render {

/// What one program of the ray caster is built for: a stage's #defines depend on this alone.
struct ProgramShape {
    bool mip = false;      ///< maximum intensity projection
    bool withClip = false; ///< the program clips (the clip objects' variant)
    bool slices = false;   ///< the slicing compositor's program
};

/// The frame a stage binds its uniforms and textures for.
struct StageFrame {
    const OrbitCamera& camera;
    const RenderSettings& settings;
    const RayGeometry& geometry;
    bool mip;
};

/// A part of the ray caster beside its core march (tags, fading, the slicing compositor): the
/// #defines it adds to a program, what it binds for a frame, and the GPU memory it holds. A stage
/// that is off adds and binds nothing.
class RayCasterStage {
public:
    virtual ~RayCasterStage() = default;
    virtual void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const = 0;
    /// Set the stage's uniforms of `program` and bind its textures.
    virtual void bind(const gl::Program& program, const StageFrame& frame) const = 0;
    virtual std::size_t gpuBytes() const = 0;
};

/// A uniform's location by name.
inline GLint stageUniform(const gl::Program& program, const char* name)
{
    return glGetUniformLocation(program.id(), name);
}

/// The ray caster's transfer tables have this many entries (the tag stage's too).
inline constexpr int kTransferTableSize = 1024;

} // namespace volclip::render
