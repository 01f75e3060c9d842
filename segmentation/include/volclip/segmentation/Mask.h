#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/LabelMap.h"

#include <cstdint>
#include <vector>

namespace volclip::segmentation {

/// A binary mask on a grid: 1 inside, 0 outside.
struct Mask {
    io::Grid grid;
    std::vector<std::uint8_t> inside;

    std::size_t count() const;
    /// Smallest and largest voxel index holding a 1 (min > max when empty).
    void bounds(glm::ivec3& min, glm::ivec3& max) const;
};

/// The union of `ids` in `labels`.
Mask maskOfLabels(const io::LabelMap& labels, const std::vector<std::uint16_t>& ids);

} // namespace volclip::segmentation
