#pragma once

#include "volclip/io/Grid.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

namespace volclip::render {

/// The transforms from a volume into one clip object's spaces at its current clip transform.
/// The clip transform is part of each matrix, so moving an object never re-voxelizes it (§6).
/// The GPU ray caster and the CPU reference both take them from here, so both sample a clip
/// volume through the same float matrix.
struct ClipObjectTransforms {
    /// World (mm) -> object (mm): the inverse of the object's clip transform.
    glm::dmat4 objectFromWorld{1.0};
    /// Volume voxel -> object (mm): where ray crossings with the mesh are found.
    glm::dmat4 objectFromVoxel{1.0};
    /// Volume voxel -> the clip volume's texture coordinates (0..1 over its voxels' corners), in
    /// float, as the GPU's uniform; identity for an object without a clip volume.
    glm::mat4 clipTextureFromVoxel{1.0f};
    /// A gradient per clip texture coordinate -> the same gradient per world mm (a normal).
    glm::mat3 worldGradientFromTexture{1.0f};
};

ClipObjectTransforms clipObjectTransforms(const ClipObject& object, const io::Grid& volumeGrid);

} // namespace volclip::render
