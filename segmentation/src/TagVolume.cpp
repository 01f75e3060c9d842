#include "volclip/segmentation/TagVolume.h"

#include <algorithm>
#include <numeric>

namespace volclip::segmentation {

TagVolume makeTagVolume(const io::LabelMap& labelsOnVolumeGrid,
                        const std::map<std::uint16_t, std::uint16_t>& groupOf)
{
    std::vector<std::uint16_t> tagOfLabel(65536, 0);
    if (groupOf.empty())
        std::iota(tagOfLabel.begin(), tagOfLabel.end(), std::uint16_t(0));
    else
        for (const auto& [label, tag] : groupOf) tagOfLabel[label] = tag;
    TagVolume tags;
    tags.grid = labelsOnVolumeGrid.grid;
    tags.tags.resize(labelsOnVolumeGrid.labels.size());
    std::transform(labelsOnVolumeGrid.labels.begin(), labelsOnVolumeGrid.labels.end(),
                   tags.tags.begin(), [&](std::uint16_t label) { return tagOfLabel[label]; });
    return tags;
}

} // namespace volclip::segmentation
