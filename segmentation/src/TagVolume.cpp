#include "volclip/segmentation/TagVolume.h"

#include "volclip/segmentation/Resample.h"

#include <algorithm>
#include <numeric>
#include <vector>

namespace volclip::segmentation {

io::LabelMap makeTagVolume(const io::LabelMap& labels, const io::Grid& volumeGrid,
                           const std::map<std::uint16_t, std::uint16_t>& groupOf)
{
    std::vector<std::uint16_t> tagOfLabel(65536, 0);
    if (groupOf.empty())
        std::iota(tagOfLabel.begin(), tagOfLabel.end(), std::uint16_t(0));
    else
        for (const auto& [label, tag] : groupOf) tagOfLabel[label] = tag;
    io::LabelMap tags =
        sameGrid(labels.grid, volumeGrid) ? labels : resampleNearest(labels, volumeGrid);
    for (std::uint16_t& value : tags.labels) value = tagOfLabel[value];
    return tags;
}

} // namespace volclip::segmentation
