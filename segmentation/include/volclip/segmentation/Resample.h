#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/LabelMap.h"

namespace volclip::segmentation {

/// The label map on `target`: each target voxel takes the label of the source voxel nearest to
/// the same world position (through both worldFromVoxel transforms); 0 outside the source.
io::LabelMap resampleNearest(const io::LabelMap& labels, const io::Grid& target);

/// Whether two grids are the same (dims equal, transforms equal within 1e-6 mm).
bool sameGrid(const io::Grid& a, const io::Grid& b);

} // namespace volclip::segmentation
