#pragma once

#include "volclip/io/ClipVolume.h"
#include "volclip/io/Grid.h"
#include "volclip/io/Mesh.h"
#include "volclip/segmentation/Mask.h"

#include <cstdint>
#include <vector>

namespace volclip::segmentation {

/// Signed Euclidean distance to a clip surface in mm on a grid: negative inside, positive
/// outside. Exact within +-bandMm of the surface; beyond it the sign is right and the magnitude
/// is clamped to bandMm.
struct DistanceField {
    io::Grid grid;
    std::vector<float> distanceMm;
    float bandMm = 0.0f;
};

/// From a closed mesh (exact point-triangle distances in the band; inside by ray parity).
DistanceField distanceFromMesh(const io::Mesh& mesh, const io::Grid& grid, float bandMm);

/// From a mask directly, no mesh: Euclidean distance transforms of the inside and the outside
/// (spacing-aware), the surface taken half a voxel past the boundary voxel centres. On the
/// mask's grid.
DistanceField distanceFromMask(const Mask& mask, float bandMm);

enum class ClipFieldKind { Binary, Distance };

/// The clip volume (io::ClipVolume) of a distance field: binary or distance-mapped.
io::ClipVolume clipFieldFrom(const DistanceField& field, ClipFieldKind kind);

/// Focus + context fading (paper §7, smooth fading): per voxel of the field's grid an opacity
/// weight, 1 inside the focus structure (d <= 0) falling smoothly (smoothstep) to `context`
/// at `widthMm` outside it and beyond; as bytes, 255 for 1. Needs field.bandMm >= widthMm.
std::vector<std::uint8_t> fadeWeights(const DistanceField& field, float widthMm, float context);

/// A grid over the same box as `like` with `longestAxis` voxels along its longest side (in mm)
/// and cubic voxels: the clip texture resolution is independent of the volume's (paper §7).
io::Grid gridWithResolution(const io::Grid& like, int longestAxis);

} // namespace volclip::segmentation
