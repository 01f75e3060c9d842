#include "volclip/io/Phantom.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

namespace volclip::test {
namespace {

TEST(PhantomTest, IsDeterministic)
{
    const io::Phantom a = io::makePhantom(48);
    const io::Phantom b = io::makePhantom(48);
    EXPECT_EQ(a.volume.stored, b.volume.stored);
    EXPECT_EQ(a.labels.labels, b.labels.labels);
}

TEST(PhantomTest, GridIsCentredOneMillimetreRas)
{
    const io::Phantom phantom = io::makePhantom(64);
    EXPECT_EQ(phantom.volume.grid.dims, glm::ivec3(64));
    EXPECT_EQ(phantom.labels.grid.dims, glm::ivec3(64));
    EXPECT_EQ(phantom.volume.grid.spacingMm(), glm::dvec3(1.0));
    const glm::dvec3 centre = phantom.volume.grid.centreWorld();
    EXPECT_NEAR(glm::length(centre), 0.0, 1e-12);
    EXPECT_EQ(glm::dmat3(phantom.volume.grid.worldFromVoxel), glm::dmat3(1.0));
}

TEST(PhantomTest, AllNineLabelsWithNamedColours)
{
    const io::Phantom phantom = io::makePhantom(96);
    const auto labels = phantom.labels.distinctLabels();
    EXPECT_EQ(labels, (std::vector<std::uint16_t>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
    ASSERT_EQ(phantom.table.entries.size(), 9u);
    std::set<std::array<int, 3>> colours;
    for (const auto& [id, entry] : phantom.table.entries) {
        EXPECT_FALSE(entry.name.empty());
        EXPECT_TRUE(entry.hasColour);
        colours.insert({entry.colour.r, entry.colour.g, entry.colour.b});
    }
    EXPECT_EQ(colours.size(), 9u);
    EXPECT_EQ(phantom.table.entries.at(8).name, "Hippocampus_L");
}

TEST(PhantomTest, LeftStructuresLieAtNegativeX)
{
    const io::Phantom phantom = io::makePhantom(96);
    const io::Grid& grid = phantom.labels.grid;
    std::array<glm::dvec3, 10> sum{};
    std::array<double, 10> count{};
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j)
            for (int i = 0; i < grid.dims.x; ++i) {
                const std::uint16_t label = phantom.labels.labels[grid.index(i, j, k)];
                sum[label] += glm::dvec3(grid.worldFromVoxel * glm::dvec4(i, j, k, 1.0));
                count[label] += 1.0;
            }
    const auto centroid = [&](int label) {
        return sum[std::size_t(label)] / count[std::size_t(label)];
    };
    EXPECT_LT(centroid(8).x, -10.0); // hippocampus L
    EXPECT_GT(centroid(9).x, 10.0);  // hippocampus R
    EXPECT_LT(centroid(6).x, 0.0);   // ventricle L
    EXPECT_GT(centroid(7).x, 0.0);   // ventricle R
    EXPECT_NEAR(centroid(8).x, -centroid(9).x, 1.0);
    // Small but not vanishing: a few hundred voxels each at 96^3.
    EXPECT_GT(count[8], 200.0);
    EXPECT_LT(count[8], 0.01 * double(grid.voxelCount()));
}

TEST(PhantomTest, IntensitiesLookLikeT1)
{
    const io::Phantom phantom = io::makePhantom(96);
    std::array<double, 10> sum{};
    std::array<double, 10> count{};
    for (std::size_t i = 0; i < phantom.volume.stored.size(); ++i) {
        const std::uint16_t label = phantom.labels.labels[i];
        sum[label] += phantom.volume.intensity(phantom.volume.stored[i]);
        count[label] += 1.0;
    }
    const auto mean = [&](int label) {
        return sum[std::size_t(label)] / count[std::size_t(label)];
    };
    EXPECT_EQ(mean(0), 0.0);             // air
    EXPECT_GT(mean(5), mean(4));         // white brighter than grey
    EXPECT_GT(mean(4), 2.0 * mean(3));   // grey much brighter than CSF
    EXPECT_LT(mean(2), mean(3));         // skull darkest tissue
    EXPECT_NEAR(mean(6), mean(3), 30.0); // ventricles hold CSF
    EXPECT_EQ(phantom.volume.minValue, 0.0);
    EXPECT_LE(phantom.volume.maxValue, 1000.0);
    EXPECT_GT(phantom.volume.maxValue, 800.0);
    EXPECT_EQ(phantom.volume.sourceType, io::ScalarType::UInt16);
}

} // namespace
} // namespace volclip::test
