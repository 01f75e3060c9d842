#include "volclip/segmentation/Mask.h"

#include <algorithm>
#include <array>

namespace volclip::segmentation {

std::size_t Mask::count() const
{
    return std::size_t(std::count(inside.begin(), inside.end(), std::uint8_t(1)));
}

void Mask::bounds(glm::ivec3& min, glm::ivec3& max) const
{
    min = grid.dims;
    max = glm::ivec3(-1);
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j) {
            const std::uint8_t* row = &inside[grid.index(0, j, k)];
            for (int i = 0; i < grid.dims.x; ++i)
                if (row[i]) {
                    min = glm::min(min, glm::ivec3(i, j, k));
                    max = glm::max(max, glm::ivec3(i, j, k));
                }
        }
}

Mask maskOfLabels(const io::LabelMap& labels, const std::vector<std::uint16_t>& ids)
{
    // A lookup table over all 65 536 IDs keeps the per-voxel work to one load.
    std::vector<std::uint8_t> selected(65536, 0);
    for (std::uint16_t id : ids) selected[id] = 1;
    Mask mask;
    mask.grid = labels.grid;
    mask.inside.resize(labels.labels.size());
    std::transform(labels.labels.begin(), labels.labels.end(), mask.inside.begin(),
                   [&](std::uint16_t label) { return selected[label]; });
    return mask;
}

} // namespace volclip::segmentation
