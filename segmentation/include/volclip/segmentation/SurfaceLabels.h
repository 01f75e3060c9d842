#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/Mesh.h"

#include <cstdint>
#include <vector>

namespace volclip::segmentation {

/// Which of the selected labels each part of a surface bounds (the surface of their union).
struct SurfaceLabels {
    std::vector<std::uint16_t> vertex;   // one per mesh vertex
    std::vector<std::uint16_t> triangle; // one per triangle
};

/// The label just inside the surface: the label map sampled (nearest voxel) at the vertex, or
/// the triangle's centroid, stepped inward along the negative normal by half a voxel at a time,
/// up to 4 voxels, until one of `ids` is found; failing that (a thin, smoothed-over sliver), the
/// most frequent of `ids` in the 3x3x3 voxels around the point; failing that, ids.front().
/// `ids` must not be empty.
SurfaceLabels labelsInsideSurface(const io::Mesh& mesh, const io::LabelMap& labels,
                                  const std::vector<std::uint16_t>& ids);

} // namespace volclip::segmentation
