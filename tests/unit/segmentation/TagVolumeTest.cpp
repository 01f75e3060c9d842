#include "volclip/segmentation/TagVolume.h"

#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::segmentation;

TEST(TagVolumeTest, GroupsLabelsIntoTagsAndDropsTheRest)
{
    io::LabelMap labels;
    labels.grid.dims = {6, 1, 1};
    labels.labels = {0, 37, 38, 71, 1605, 9};
    const io::LabelMap grouped =
        makeTagVolume(labels, labels.grid, {{37, 1}, {38, 1}, {71, 2}, {1605, 3}});
    EXPECT_EQ(grouped.labels, (std::vector<std::uint16_t>{0, 1, 1, 2, 3, 0}));
    EXPECT_EQ(grouped.grid.dims, labels.grid.dims);
    const io::LabelMap identity = makeTagVolume(labels, labels.grid);
    EXPECT_EQ(identity.labels, labels.labels) << "no grouping keeps every label (up to 65535)";
}

TEST(TagVolumeTest, ALabelMapOnAnotherGridIsResampledOntoTheVolumes)
{
    io::LabelMap labels;
    labels.grid.dims = {2, 1, 1};
    labels.grid.worldFromVoxel[0][0] = 2.0; // 2 mm voxels
    labels.labels = {37, 71};
    io::Grid volume;
    volume.dims = {4, 1, 1}; // 1 mm voxels over the same box, less half a voxel at each end
    volume.worldFromVoxel[3][0] = -0.5;
    const io::LabelMap tags = makeTagVolume(labels, volume, {{37, 1}, {71, 2}});
    EXPECT_EQ(tags.grid.dims, volume.dims);
    EXPECT_EQ(tags.labels, (std::vector<std::uint16_t>{1, 1, 2, 2}));
}
