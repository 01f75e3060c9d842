#pragma once

#include "clip/VoxelVolume.h"

namespace volclip::render {

/// voxel-distance (paper §6): a signed distance clip volume, trilinear, compared with 0.5; only
/// its inside box (and a margin) is uploaded. With a known band a march sphere-traces it: the
/// value bounds the distance to the surface (clip_voxel_distance.glsl).
class VoxelDistance final : public VoxelVolume {
public:
    explicit VoxelDistance(const ClipObject& object);
    void addDefines(const ClipSet& clips, std::vector<std::string>& defines) const override;

private:
    void bindTechnique(const ClipObject& object, std::size_t index, const gl::Program& program,
                       const ClipObjectTransforms& transforms) const override;
    float bandMm_ = 0.0f;
};

} // namespace volclip::render
