#include "volclip/segmentation/TagVolume.h"

#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::segmentation;

TEST(TagVolumeTest, GroupsLabelsIntoTagsAndDropsTheRest)
{
    io::LabelMap labels;
    labels.grid.dims = {6, 1, 1};
    labels.labels = {0, 37, 38, 71, 1605, 9};
    const TagVolume grouped = makeTagVolume(labels, {{37, 1}, {38, 1}, {71, 2}, {1605, 3}});
    EXPECT_EQ(grouped.tags, (std::vector<std::uint16_t>{0, 1, 1, 2, 3, 0}));
    EXPECT_EQ(grouped.grid.dims, labels.grid.dims);
    const TagVolume identity = makeTagVolume(labels);
    EXPECT_EQ(identity.tags, labels.labels) << "no grouping keeps every label (up to 65535)";
}
