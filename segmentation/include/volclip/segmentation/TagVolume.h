#pragma once

#include "volclip/io/LabelMap.h"

#include <cstdint>
#include <map>
#include <vector>

namespace volclip::segmentation {

/// Per-voxel tag IDs on the volume grid (paper §7 volume tagging): 0 untagged.
struct TagVolume {
    io::Grid grid;
    std::vector<std::uint16_t> tags;
};

/// Tags from a label map already on the volume grid: label l becomes tag groupOf[l]; labels
/// absent from a non-empty groupOf become 0; an empty groupOf keeps every label as its own tag.
TagVolume makeTagVolume(const io::LabelMap& labelsOnVolumeGrid,
                        const std::map<std::uint16_t, std::uint16_t>& groupOf = {});

} // namespace volclip::segmentation
