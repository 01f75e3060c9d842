#pragma once

#include "volclip/io/Grid.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace volclip::render {

/// Smooth fading (paper §7): a per-voxel weight that scales every sample's opacity, on a grid of
/// its own (like a clip volume, its resolution is independent of the volume's). 255 keeps a
/// sample as it is, 0 makes it transparent. Sampled trilinearly, clamped to its edge voxels.
struct FadeField {
    io::Grid grid;
    std::vector<std::uint8_t> weights;
    bool empty() const { return weights.empty(); }
};

/// The fade field's texture coordinates ([0, 1] over its voxel box) of a volume voxel position.
glm::dmat4 fadeTextureFromVoxel(const FadeField& fade, const io::Grid& volumeGrid);

/// The weight (0..1) at a texture coordinate, as GL_LINEAR with GL_CLAMP_TO_EDGE computes it.
float fadeWeightAt(const FadeField& fade, const glm::vec3& coordinate);

} // namespace volclip::render
