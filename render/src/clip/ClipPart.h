#pragma once

#include "volclip/gl/GlObject.h"
#include "volclip/gl/Program.h"
#include "volclip/io/Grid.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <string>
#include <vector>

namespace volclip::render {

class LayerTargets;

/// The macro that lists a family's techniques of the clip set for clip.glsl's hooks.
inline const char* familyTechniqueList(ClipFamily family)
{
    return family == ClipFamily::DepthLayers ? "CLIP_DEPTH_TECHNIQUES" : "CLIP_VOXEL_TECHNIQUES";
}

/// The view of one frame, as the parts render their layers for it.
struct ClipFrame {
    glm::dmat4 clipFromWorld{1.0};
    glm::dvec3 eyeWorld{0.0};
    glm::ivec2 size{0};
    /// The overlay is a wireframe: the layers carry its coverage.
    bool wireframe = false;
};

/// One clip object on the GPU, as its technique draws it: its uploads (made at construction,
/// once per clip set), the layers it renders per frame, the #defines it adds to the ray caster
/// and the uniforms and textures it binds there, the pixels it can change, and its memory. The
/// object itself (its transform changes per frame) is passed to each call. A technique is one
/// class of one of the two families (DepthLayers, VoxelVolume), a GLSL include
/// (clip_<name>.glsl) and one row of the technique table (ClipTechniques.cpp).
class ClipPart {
public:
    virtual ~ClipPart() = default;

    virtual ClipFamily family() const = 0;

    /// Depth layers this object needs per pixel (0: none).
    virtual int layerCapacity() const { return 0; }
    /// Forget the last frame's layers (before prepare(), for every part).
    virtual void beginFrame() {}
    /// Render this frame's layers from `nextLayer` on, and move it past them.
    virtual void prepare(const ClipObject&, LayerTargets&, const ClipFrame&, int& /*nextLayer*/) {}
    /// How many layers the last prepare() made.
    virtual int layerCount() const { return 0; }

    /// The #defines of this technique beyond the clip set's shape (clip.glsl), each once.
    virtual void addDefines(const ClipSet&, std::vector<std::string>&) const {}
    /// Set object `index`'s uniforms of the ray caster `program` and bind its textures, for a
    /// volume on `volumeGrid`.
    virtual void bind(const ClipObject& object, std::size_t index, const gl::Program& program,
                      const io::Grid& volumeGrid, GLuint linearSampler) const = 0;

    /// The pixels (x0, y0, x1, y1) of a `size` viewport outside which no ray meets the object;
    /// an empty rectangle when none does, the whole viewport when any may.
    virtual glm::ivec4 footprint(const ClipObject& object, const glm::dmat4& clipFromWorld,
                                 glm::ivec2 size) const = 0;

    /// Bytes of GPU memory of its uploads.
    virtual std::size_t gpuBytes(const ClipObject& object) const = 0;
};

/// Add `define` to `defines` unless it is there (parts of one technique or family add the same).
inline void addDefine(std::vector<std::string>& defines, const std::string& define)
{
    for (const std::string& present : defines)
        if (present == define) return;
    defines.push_back(define);
}

/// "[i]": the element of a uniform array.
inline std::string uniformIndex(std::size_t index)
{
    return "[" + std::to_string(index) + "]";
}

} // namespace volclip::render
