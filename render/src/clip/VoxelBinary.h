#pragma once

#include "clip/VoxelVolume.h"

namespace volclip::render {

/// voxel-binary (paper §6): the binary clip volume, sampled nearest; a march skips the blocks of
/// one state (8^3 voxels, with their distance to a block of both states) without looking the
/// volume up (clip_voxel_binary.glsl).
class VoxelBinary final : public VoxelVolume {
public:
    explicit VoxelBinary(const ClipObject& object);
    void addDefines(const ClipSet& clips, std::vector<std::string>& defines) const override;

private:
    void bindTechnique(const ClipObject& object, std::size_t index, const gl::Program& program,
                       const ClipObjectTransforms& transforms) const override;
    gl::Texture blocks_;
};

} // namespace volclip::render
