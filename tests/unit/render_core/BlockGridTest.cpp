#include "volclip/io/Phantom.h"
#include "volclip/render/BlockGrid.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace volclip;
using namespace volclip::render;

TEST(BlockGridTest, RangesCoverEveryVoxelATrilinearSampleInTheBlockCanTouch)
{
    const io::Phantom phantom = io::makePhantom(40);
    const io::Volume& volume = phantom.volume;
    const BlockGrid blocks = BlockGrid::build(volume, 8);
    EXPECT_EQ(blocks.blockDims, glm::ivec3(5));
    const glm::ivec3 dims = volume.grid.dims;
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                const std::uint16_t v = volume.stored[volume.grid.index(i, j, k)];
                // Voxel i is touched by samples in block i/8 and, as the upper neighbour, by
                // samples in block (i-1)/8.
                for (int dz = 0; dz <= 1; ++dz)
                    for (int dy = 0; dy <= 1; ++dy)
                        for (int dx = 0; dx <= 1; ++dx) {
                            const glm::ivec3 b =
                                glm::max(glm::ivec3(i - dx, j - dy, k - dz), 0) / 8;
                            const std::size_t index =
                                (std::size_t(b.z) * blocks.blockDims.y + b.y) * blocks.blockDims.x +
                                b.x;
                            ASSERT_LE(blocks.minStored[index], v);
                            ASSERT_GE(blocks.maxStored[index], v);
                        }
            }
}

TEST(BlockGridTest, OccupancyMarksAirEmptyAndTissueOccupied)
{
    const io::Phantom phantom = io::makePhantom(64);
    const io::Volume& volume = phantom.volume;
    const BlockGrid blocks = BlockGrid::build(volume, 8);
    TransferFunction tf;
    const double threshold = volume.minValue + 0.1 * (volume.maxValue - volume.minValue);
    tf.points = {{threshold, {1, 1, 1}, 0.0}, {volume.maxValue, {1, 1, 1}, 1.0}};
    const auto occupied = blocks.occupancy(volume.scale, volume.offset, bakeTransferFunction(tf));
    const auto count = std::count(occupied.begin(), occupied.end(), std::uint8_t(1));
    // The head is an ellipsoid in the box: its corners are air, its middle is tissue.
    EXPECT_GT(count, 0);
    EXPECT_LT(count, std::ptrdiff_t(occupied.size()));
    EXPECT_EQ(occupied.front(), 0);
    const glm::ivec3 mid = blocks.blockDims / 2;
    EXPECT_EQ(
        occupied[(std::size_t(mid.z) * blocks.blockDims.y + mid.y) * blocks.blockDims.x + mid.x],
        1);
}

TEST(BlockGridTest, TagsPerBlockIncludeTheTrilinearMarginAndDriveTaggedOccupancy)
{
    const io::Phantom phantom = io::makePhantom(32);
    const io::Volume& volume = phantom.volume;
    const BlockGrid blocks = BlockGrid::build(volume, 8);
    io::LabelMap tags{volume.grid, std::vector<std::uint16_t>(volume.stored.size(), 0)};
    // Tag 2 in the one voxel (8, 3, 3): the first voxel of block x = 1, and the trilinear
    // margin of block x = 0, which reads voxels 0 .. 8.
    tags.labels[volume.grid.index(8, 3, 3)] = 2;
    const auto present = blocks.tagsPerBlock(tags);
    ASSERT_EQ(present.size(), blocks.minStored.size());
    const auto blockIndex = [&](int x, int y, int z) {
        return (std::size_t(z) * blocks.blockDims.y + y) * blocks.blockDims.x + x;
    };
    EXPECT_EQ(present[blockIndex(0, 0, 0)], (std::vector<std::uint16_t>{0, 2}));
    EXPECT_EQ(present[blockIndex(1, 0, 0)], (std::vector<std::uint16_t>{0, 2}));
    EXPECT_EQ(present[blockIndex(2, 0, 0)], (std::vector<std::uint16_t>{0}));
    // Rows: 0 transparent everywhere (untagged hidden), 1 and 2 opaque everywhere: only the
    // blocks holding tag 2 are occupied.
    TransferTable clear;
    clear.rgba.assign(16, glm::vec4(0.0f));
    TransferTable opaque;
    opaque.rgba.assign(16, glm::vec4(1.0f));
    const auto occupied =
        blocks.occupancy(volume.scale, volume.offset, {clear, opaque, opaque}, present);
    EXPECT_EQ(std::count(occupied.begin(), occupied.end(), std::uint8_t(1)), 2);
    EXPECT_EQ(occupied[blockIndex(0, 0, 0)], 1);
    EXPECT_EQ(occupied[blockIndex(1, 0, 0)], 1);
}
