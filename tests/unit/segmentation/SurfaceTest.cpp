#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Surface.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

namespace volclip::test {
namespace {

using segmentation::Mask;

constexpr double kRadiusMm = 20.0;
const double kSphereVolumeMm3 = 4.0 / 3.0 * std::numbers::pi * std::pow(kRadiusMm, 3);

/// Voxels whose centre lies within `radiusMm` of `centreWorld`.
Mask ballMask(const io::Grid& grid, glm::dvec3 centreWorld, double radiusMm)
{
    Mask mask;
    mask.grid = grid;
    mask.inside.resize(grid.voxelCount());
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j)
            for (int i = 0; i < grid.dims.x; ++i) {
                const glm::dvec3 p(grid.worldFromVoxel * glm::dvec4(i, j, k, 1.0));
                mask.inside[grid.index(i, j, k)] = glm::length(p - centreWorld) <= radiusMm;
            }
    return mask;
}

double voxelVolumeMm3(const io::Grid& grid)
{
    return std::abs(glm::determinant(glm::dmat3(grid.worldFromVoxel)));
}

/// Largest distance of a vertex from the sphere of radius `radiusMm` around `centreWorld`.
double maxRadialError(const io::Mesh& mesh, glm::dvec3 centreWorld, double radiusMm)
{
    double worst = 0.0;
    for (const glm::vec3& p : mesh.positions)
        worst = std::max(worst, std::abs(glm::length(glm::dvec3(p) - centreWorld) - radiusMm));
    return worst;
}

void expectClosedOutwardSphere(const io::Mesh& mesh, glm::dvec3 centreWorld)
{
    const segmentation::MeshReport report = segmentation::checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_EQ(report.components, 1);
    EXPECT_NEAR(report.volumeMm3, kSphereVolumeMm3, 0.02 * kSphereVolumeMm3);
    // Catches a surface in the wrong place (offset or transform) even when its volume is right.
    EXPECT_LT(maxRadialError(mesh, centreWorld, kRadiusMm), 1.0);
}

TEST(SurfaceTest, SphereIsClosedOutwardWithTheAnalyticVolume)
{
    io::Grid grid;
    grid.dims = glm::ivec3(64);
    grid.worldFromVoxel[3] = glm::dvec4(-30.0, -40.0, 10.0, 1.0);
    // Off the voxel lattice, so that the mask is not symmetric by construction.
    const glm::dvec3 centre = grid.centreWorld() + glm::dvec3(0.3, -0.2, 0.45);
    const io::Mesh mesh = segmentation::surfaceFromMask(ballMask(grid, centre, kRadiusMm));
    expectClosedOutwardSphere(mesh, centre);
}

TEST(SurfaceTest, AnisotropicRotatedMirroredGridGivesTheSameSphere)
{
    io::Grid grid;
    grid.dims = glm::ivec3(60, 72, 52);
    const glm::dmat4 rotation =
        glm::rotate(glm::dmat4(1.0), 0.6, glm::normalize(glm::dvec3(1.0, 2.0, -0.5)));
    const glm::dmat4 mirrorAndScale = glm::scale(glm::dmat4(1.0), glm::dvec3(-1.0, 0.8, 1.2));
    grid.worldFromVoxel =
        glm::translate(glm::dmat4(1.0), glm::dvec3(12.0, -7.0, 3.0)) * rotation * mirrorAndScale;
    ASSERT_LT(glm::determinant(glm::dmat3(grid.worldFromVoxel)), 0.0);
    const glm::dvec3 centre = grid.centreWorld() + glm::dvec3(-0.35, 0.1, 0.2);
    const Mask mask = ballMask(grid, centre, kRadiusMm);
    const io::Mesh mesh = segmentation::surfaceFromMask(mask);
    expectClosedOutwardSphere(mesh, centre);
}

TEST(SurfaceTest, MirroredGridStillGivesAnOutwardMesh)
{
    io::Grid grid;
    grid.dims = glm::ivec3(20);
    // Radiological storage: i runs towards the right, as in many NIfTI files.
    grid.worldFromVoxel[0] = glm::dvec4(-1.0, 0.0, 0.0, 0.0);
    grid.worldFromVoxel[3] = glm::dvec4(90.0, -126.0, -72.0, 1.0);
    Mask box;
    box.grid = grid;
    box.inside.assign(grid.voxelCount(), 0);
    for (int k = 5; k < 15; ++k)
        for (int j = 4; j < 12; ++j)
            for (int i = 3; i < 9; ++i) box.inside[grid.index(i, j, k)] = 1;

    for (const segmentation::SurfaceOptions& options :
         {segmentation::SurfaceOptions{0, 0.1}, segmentation::SurfaceOptions{}}) {
        const io::Mesh mesh = segmentation::surfaceFromMask(box, options);
        const segmentation::MeshReport report = segmentation::checkMesh(mesh);
        EXPECT_TRUE(report.closed);
        EXPECT_TRUE(report.manifold);
        EXPECT_TRUE(report.outward);
        if (options.smoothIterations == 0) {
            // Unsmoothed, the surface runs through the midpoints between inside and outside
            // voxel centres with the corners cut: a little less than the 480 voxels.
            EXPECT_GT(report.volumeMm3, 0.9 * 480.0);
            EXPECT_LT(report.volumeMm3, 480.0);
        }
        for (const glm::vec3& p : mesh.positions) {
            // Voxels i = 3..8 lie at x = 87..82 mm; the surface stays within a voxel of them.
            EXPECT_GT(p.x, 81.0f - 0.01f);
            EXPECT_LT(p.x, 88.0f + 0.01f);
        }
    }
}

TEST(SurfaceTest, MaskTouchingTheVolumeBorderGivesAClosedSurface)
{
    io::Grid grid;
    grid.dims = glm::ivec3(30, 24, 20);
    // The ball is cut by three faces of the volume; padding closes it there.
    const Mask mask = ballMask(grid, glm::dvec3(2.0, 3.0, 1.0), 10.0);
    const io::Mesh mesh = segmentation::surfaceFromMask(mask);
    const segmentation::MeshReport report = segmentation::checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_EQ(report.components, 1);
    EXPECT_NEAR(report.volumeMm3, double(mask.count()), 0.05 * double(mask.count()));
}

TEST(SurfaceTest, EmptyMaskIsAnError)
{
    Mask mask;
    mask.grid.dims = glm::ivec3(8);
    mask.inside.assign(mask.grid.voxelCount(), 0);
    try {
        segmentation::surfaceFromMask(mask);
        FAIL() << "no error";
    } catch (const Error& error) {
        EXPECT_NE(std::string(error.what()).find("empty"), std::string::npos) << error.what();
    }
}

TEST(SurfaceTest, DecimatedSphereStaysClosedWithItsVolume)
{
    io::Grid grid;
    grid.dims = glm::ivec3(64);
    const glm::dvec3 centre = grid.centreWorld() + glm::dvec3(0.3, -0.2, 0.45);
    const io::Mesh mesh = segmentation::surfaceFromMask(ballMask(grid, centre, kRadiusMm));
    const segmentation::MeshReport before = segmentation::checkMesh(mesh);

    const io::Mesh decimated = segmentation::decimateMesh(mesh, 0.25);
    const segmentation::MeshReport after = segmentation::checkMesh(decimated);
    EXPECT_TRUE(after.closed);
    EXPECT_TRUE(after.manifold);
    EXPECT_TRUE(after.outward);
    EXPECT_EQ(after.components, 1);
    const double target = 0.25 * double(before.triangles);
    EXPECT_NEAR(double(after.triangles), target, 0.05 * target);
    EXPECT_NEAR(after.volumeMm3, before.volumeMm3, 0.03 * before.volumeMm3);
    EXPECT_NO_THROW(segmentation::requireClosedManifold(decimated, "decimated sphere"));

    const io::Mesh same = segmentation::decimateMesh(mesh, 1.0);
    EXPECT_EQ(same.triangles.size(), mesh.triangles.size());
}

/// Surface of `ids` with its timing printed (for information; timings are never asserted).
io::Mesh timedSurface(const Mask& mask, const std::string& what)
{
    const auto start = std::chrono::steady_clock::now();
    io::Mesh mesh = segmentation::surfaceFromMask(mask);
    const std::chrono::duration<double> seconds = std::chrono::steady_clock::now() - start;
    std::cout << "[ timing   ] surfaceFromMask " << what << ": " << mask.count() << " voxels -> "
              << mesh.positions.size() << " vertices, " << mesh.triangles.size() << " triangles in "
              << seconds.count() << " s\n";
    return mesh;
}

void expectVoxelVolume(const io::Mesh& mesh, const Mask& mask)
{
    const segmentation::MeshReport report = segmentation::checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_NO_THROW(segmentation::requireClosedManifold(mesh, "atlas surface"));
    const double voxelMm3 = double(mask.count()) * voxelVolumeMm3(mask.grid);
    EXPECT_NEAR(report.volumeMm3, voxelMm3, 0.05 * voxelMm3);
}

TEST(SurfaceTest, AalHippocampiGiveAClosedManifoldWithTheirVoxelVolume)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const io::LabelMap aal = io::readLabelMap(path);
    const Mask mask = segmentation::maskOfLabels(aal, {37, 38});
    ASSERT_GT(mask.count(), 1000u);
    const io::Mesh mesh = timedSurface(mask, "AAL 37,38");
    expectVoxelVolume(mesh, mask);
    // Left and right hippocampus lie apart, each in one piece.
    EXPECT_EQ(segmentation::checkMesh(mesh).components, 2);
}

TEST(SurfaceTest, AllAalLabelsGiveAClosedManifoldWithTheirVoxelVolume)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const io::LabelMap aal = io::readLabelMap(path);
    std::vector<std::uint16_t> all(116);
    for (std::uint16_t id = 1; id <= 116; ++id) all[id - 1] = id;
    const Mask mask = segmentation::maskOfLabels(aal, all);
    const io::Mesh mesh = timedSurface(mask, "AAL 1..116");
    expectVoxelVolume(mesh, mask);
}

} // namespace
} // namespace volclip::test
