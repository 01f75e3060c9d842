#include "TestData.h"

#include "volclip/segmentation/Resample.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::segmentation;

namespace {

glm::dvec3 worldOf(const io::Grid& grid, const glm::ivec3& voxel)
{
    return glm::dvec3(grid.worldFromVoxel * glm::dvec4(glm::dvec3(voxel), 1.0));
}

/// World centroid and count of one label.
std::pair<glm::dvec3, std::size_t> centroid(const io::LabelMap& labels, std::uint16_t id)
{
    glm::dvec3 sum{0.0};
    std::size_t count = 0;
    const glm::ivec3 dims = labels.grid.dims;
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                if (labels.labels[labels.grid.index(i, j, k)] == id) {
                    sum += worldOf(labels.grid, {i, j, k});
                    ++count;
                }
    return {count ? sum / double(count) : sum, count};
}

} // namespace

TEST(ResampleTest, FlippedSourceGridKeepsLabelsAtTheirWorldPositions)
{
    // Source: x flipped as in the FSL atlases, offset by a voxel and a half against the target.
    io::LabelMap source;
    source.grid.dims = {20, 16, 12};
    source.grid.worldFromVoxel = glm::dmat4(1.0);
    source.grid.worldFromVoxel[0] = glm::dvec4(-1.0, 0.0, 0.0, 0.0);
    source.grid.worldFromVoxel[3] = glm::dvec4(10.0, -8.0, -6.0, 1.0);
    source.labels.assign(source.grid.voxelCount(), 0);
    const glm::ivec3 marked{3, 5, 7};
    source.labels[source.grid.index(marked.x, marked.y, marked.z)] = 42;
    const glm::dvec3 markedWorld = worldOf(source.grid, marked);

    io::Grid target;
    target.dims = {24, 20, 16};
    target.worldFromVoxel[3] = glm::dvec4(-12.0, -10.0, -8.0, 1.0);
    const io::LabelMap resampled = resampleNearest(source, target);
    const auto [position, count] = centroid(resampled, 42);
    ASSERT_EQ(count, 1u);
    EXPECT_NEAR(glm::length(position - markedWorld), 0.0, 1e-9);
    // A rotated, coarser target still finds it within half its voxel diagonal.
    io::Grid rotated;
    rotated.dims = {40, 40, 40};
    rotated.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-20.0, -20.0, -20.0)) *
                             glm::rotate(glm::dmat4(1.0), 0.3, glm::dvec3(0.0, 0.0, 1.0));
    const auto [rotatedPosition, rotatedCount] = centroid(resampleNearest(source, rotated), 42);
    ASSERT_GE(rotatedCount, 1u);
    EXPECT_LT(glm::length(rotatedPosition - markedWorld), 0.5 * std::sqrt(3.0) + 1e-9);
}

TEST(ResampleTest, HarvardOxfordOntoColin27LandsWhereItWas)
{
    VOLCLIP_REQUIRE_MRICRON(harvard, "HarvardOxford-cort-maxprob-thr0-1mm.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const io::LabelMap atlas = io::readLabelMap(harvard);
    const io::Grid colin = io::readImage(ch2).grid;
    ASSERT_FALSE(sameGrid(atlas.grid, colin));
    EXPECT_LT(glm::determinant(glm::dmat3(atlas.grid.worldFromVoxel)), 0.0) << "x is flipped";
    const io::LabelMap resampled = resampleNearest(atlas, colin);
    EXPECT_EQ(resampled.grid.dims, colin.dims);
    for (std::uint16_t id : {1, 17, 30, 48}) {
        const auto [before, countBefore] = centroid(atlas, id);
        const auto [after, countAfter] = centroid(resampled, id);
        ASSERT_GT(countBefore, 100u) << id;
        // Both grids are 1 mm and differ by a flip and whole-voxel shifts: the structure moves
        // by less than a voxel and keeps its size.
        EXPECT_LT(glm::length(after - before), 1.0) << "label " << id;
        EXPECT_NEAR(double(countAfter), double(countBefore), 0.02 * double(countBefore)) << id;
    }
    // The frontal pole (label 1) sits anterior, near y = +60 mm in MNI space, on both sides.
    EXPECT_GT(centroid(resampled, 1).first.y, 40.0);
}

TEST(ResampleTest, SameGridIsReturnedAsIs)
{
    io::LabelMap labels;
    labels.grid.dims = {2, 2, 2};
    labels.labels = {1, 2, 3, 4, 5, 6, 7, 8};
    EXPECT_EQ(resampleNearest(labels, labels.grid).labels, labels.labels);
}

TEST(ResampleTest, DownsampledToFitAveragesBlocksAndKeepsTheWorldBox)
{
    io::Volume volume;
    volume.grid.dims = {10, 3, 2};
    volume.grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(5.0, -2.0, 1.0)) *
                                 glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 2.0, 1.0));
    volume.scale = 2.0;
    volume.offset = -7.0;
    volume.stored.resize(volume.grid.voxelCount());
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 3; ++y)
            for (int x = 0; x < 10; ++x)
                volume.stored[volume.grid.index(x, y, z)] = std::uint16_t(10 * x + 1000 * z + y);
    // Nothing to do when every axis fits.
    EXPECT_EQ(segmentation::downsampledToFit(volume, 10).stored, volume.stored);
    // x in blocks of 3 (the last one, voxel 9 alone, repeats it); y and z fit and are kept.
    const io::Volume out = segmentation::downsampledToFit(volume, 4);
    ASSERT_EQ(out.grid.dims, glm::ivec3(4, 3, 2));
    EXPECT_EQ(out.scale, volume.scale);
    EXPECT_EQ(out.offset, volume.offset);
    // Voxel value 10 x + 1000 z + y: a block's mean is 10 (mean x) + 1000 z + y.
    EXPECT_EQ(out.stored[out.grid.index(0, 0, 0)], 10);
    EXPECT_EQ(out.stored[out.grid.index(1, 1, 1)], 1041);
    EXPECT_EQ(out.stored[out.grid.index(3, 2, 0)], 92); // x 9 only
    // Along y and z too: blocks of 2 (3 voxels -> 2, the last repeating y = 2).
    const io::Volume small = segmentation::downsampledToFit(volume, 2);
    ASSERT_EQ(small.grid.dims, glm::ivec3(2, 2, 2));
    EXPECT_EQ(small.stored[small.grid.index(0, 0, 0)], 21);   // 10 * 2 + 0.5, rounded
    EXPECT_EQ(small.stored[small.grid.index(1, 1, 1)], 1072); // 10 * 7 + 1000 + 2
    // New voxel (i, j, k) is centred on its block: old voxel (3 i + 1, j, k).
    const glm::dvec4 centre = out.grid.worldFromVoxel * glm::dvec4(1.0, 1.0, 1.0, 1.0);
    const glm::dvec4 expected = volume.grid.worldFromVoxel * glm::dvec4(4.0, 1.0, 1.0, 1.0);
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(centre[axis], expected[axis], 1e-12);
}
