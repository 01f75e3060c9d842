#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/LabelMap.h"

#include <cstdint>
#include <map>

namespace volclip::segmentation {

/// The tag volume of paper §7 (volume tagging) on `volumeGrid`: per voxel 0 (untagged) or a tag.
/// The label map is resampled (nearest) onto the grid when its own differs; label l becomes tag
/// groupOf[l], labels absent from a non-empty groupOf become 0, and an empty groupOf keeps every
/// label as its own tag.
io::LabelMap makeTagVolume(const io::LabelMap& labels, const io::Grid& volumeGrid,
                           const std::map<std::uint16_t, std::uint16_t>& groupOf = {});

} // namespace volclip::segmentation
