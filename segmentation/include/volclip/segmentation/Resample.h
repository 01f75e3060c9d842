#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"

namespace volclip::segmentation {

/// The label map on `target`: each target voxel takes the label of the source voxel nearest to
/// the same world position (through both worldFromVoxel transforms); 0 outside the source.
io::LabelMap resampleNearest(const io::LabelMap& labels, const io::Grid& target);

/// The volume with at most `maxSide` voxels along each axis: along a longer axis, blocks of
/// f = ceil(side / maxSide) voxels averaged into one (a box filter, so nothing aliases), the new
/// voxel at its block's centre (a last, partial block repeats its last voxel).
/// Axes that fit are kept. Intensities keep the volume's scale, offset and range.
io::Volume downsampledToFit(const io::Volume& volume, int maxSide);

/// Whether two grids are the same (dims equal, transforms equal within 1e-6 mm).
bool sameGrid(const io::Grid& a, const io::Grid& b);

} // namespace volclip::segmentation
