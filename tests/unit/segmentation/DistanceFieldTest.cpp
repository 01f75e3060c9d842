#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Shape.h"

#include "TestData.h"
#include "volclip/io/LabelMap.h"

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numbers>

namespace volclip::segmentation {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start)
{
    return std::chrono::duration<double>(Clock::now() - start).count();
}

io::Grid cubeGrid(int n, double spacingMm)
{
    io::Grid grid;
    grid.dims = glm::ivec3(n);
    grid.worldFromVoxel = glm::scale(glm::dmat4(1.0), glm::dvec3(spacingMm));
    return grid;
}

/// Rotated about a skew axis, anisotropic, with one axis flipped (negative determinant), and
/// centred on `centre`: nothing in the code may assume an axis-aligned or right-handed grid.
io::Grid skewGrid(const glm::dvec3& centre)
{
    io::Grid grid;
    grid.dims = {70, 56, 44};
    const glm::dvec3 spacing{0.8, -1.0, 1.3};
    glm::dmat4 m = glm::rotate(glm::dmat4(1.0), 0.7, glm::normalize(glm::dvec3(1.0, 2.0, 3.0)));
    m = glm::scale(m, spacing);
    const glm::dvec3 middle = 0.5 * (glm::dvec3(grid.dims) - 1.0);
    m[3] = glm::dvec4(centre - glm::dvec3(m * glm::dvec4(middle, 0.0)), 1.0);
    grid.worldFromVoxel = m;
    return grid;
}

glm::dvec3 voxelCentre(const io::Grid& grid, int i, int j, int k)
{
    return glm::dvec3(grid.worldFromVoxel * glm::dvec4(i, j, k, 1.0));
}

double smallestSpacing(const io::Grid& grid)
{
    const glm::dvec3 s = grid.spacingMm();
    return std::min({s.x, s.y, s.z});
}

/// How far the facets of a mesh inscribed in a sphere sink below it: the centre-to-plane
/// distance bounds each facet's nearest point from below. For a UV sphere of n segments this is
/// about r (1 - cos(pi / n)) plus a little for the diagonal of each quad.
double facetSag(const io::Mesh& mesh, const glm::dvec3& centre, double radius)
{
    double nearest = radius;
    for (const auto& tri : mesh.triangles) {
        const glm::dvec3 a(mesh.positions[tri.x]), b(mesh.positions[tri.y]),
            c(mesh.positions[tri.z]);
        const glm::dvec3 normal = glm::normalize(glm::cross(b - a, c - a));
        nearest = std::min(nearest, std::abs(glm::dot(normal, a - centre)));
    }
    return radius - nearest;
}

struct Comparison {
    double maxError = 0.0;
    int inBand = 0;
    int wrongSign = 0;
    int outOfBandNotClamped = 0;
};

/// Compare a field with an exact signed distance `analytic`, where the field's surface may differ
/// from the analytic one by up to `slack` mm. `tolerance` bounds |d - analytic| in the band.
template <typename Analytic>
Comparison compare(const DistanceField& field, const Analytic& analytic, double slack,
                   double tolerance)
{
    Comparison result;
    const double band = field.bandMm;
    const io::Grid& grid = field.grid;
    for (int k = 0; k < grid.dims.z; ++k) {
        for (int j = 0; j < grid.dims.y; ++j) {
            for (int i = 0; i < grid.dims.x; ++i) {
                const double a = analytic(voxelCentre(grid, i, j, k));
                const double d = field.distanceMm[grid.index(i, j, k)];
                if (std::abs(a) <= band - slack) {
                    ++result.inBand;
                    result.maxError = std::max(result.maxError, std::abs(d - a));
                    if (std::abs(d - a) > tolerance) {
                        ADD_FAILURE() << "voxel " << i << "," << j << "," << k << ": d " << d
                                      << " analytic " << a;
                        return result;
                    }
                }
                if ((a > slack && d <= 0.0) || (a < -slack && d >= 0.0)) ++result.wrongSign;
                if (std::abs(a) > band + slack && std::abs(d) != band) ++result.outOfBandNotClamped;
            }
        }
    }
    return result;
}

TEST(DistanceFromMesh, SphereOnCubeGridIsExactUpToFacets)
{
    Shape sphere;
    sphere.centre = {32.3, 31.1, 30.7};
    sphere.radiusMm = 20.0;
    const io::Mesh mesh = sphere.mesh(128);
    const io::Grid grid = cubeGrid(64, 1.0);
    const float band = 4.0f;
    // The mesh lies inside the sphere by at most `sag`, so its exact distance differs from the
    // sphere's by at most that (the Hausdorff distance); 1e-3 mm covers float vertex positions.
    const double sag = facetSag(mesh, sphere.centre, sphere.radiusMm);
    ASSERT_LT(sag, 0.5 * smallestSpacing(grid));
    const DistanceField field = distanceFromMesh(mesh, grid, band);
    ASSERT_EQ(field.distanceMm.size(), grid.voxelCount());
    EXPECT_EQ(field.bandMm, band);
    const auto result = compare(
        field, [&](const glm::dvec3& p) { return sphere.signedDistanceMm(p); }, sag, sag + 1e-3);
    std::cout << "[ mesh sphere 64^3 ] facet sag " << sag << " mm, max |d - analytic| "
              << result.maxError << " mm over " << result.inBand << " voxels in band\n";
    EXPECT_GT(result.inBand, 10000);
    EXPECT_LE(result.maxError, 0.5 * smallestSpacing(grid));
    EXPECT_EQ(result.wrongSign, 0);
    EXPECT_EQ(result.outOfBandNotClamped, 0);
}

TEST(DistanceFromMesh, SphereOnRotatedAnisotropicFlippedGrid)
{
    Shape sphere;
    sphere.centre = {-12.0, 40.0, 7.5};
    sphere.radiusMm = 21.0;
    const io::Mesh mesh = sphere.mesh(128);
    const io::Grid grid = skewGrid(sphere.centre + glm::dvec3(0.4, -0.3, 0.2));
    const float band = 5.0f;
    const double sag = facetSag(mesh, sphere.centre, sphere.radiusMm);
    ASSERT_LT(sag, 0.5 * smallestSpacing(grid));
    const DistanceField field = distanceFromMesh(mesh, grid, band);
    const auto result = compare(
        field, [&](const glm::dvec3& p) { return sphere.signedDistanceMm(p); }, sag, sag + 1e-3);
    std::cout << "[ mesh sphere skew grid ] facet sag " << sag << " mm, max |d - analytic| "
              << result.maxError << " mm over " << result.inBand << " voxels in band\n";
    EXPECT_GT(result.inBand, 10000);
    EXPECT_LE(result.maxError, 0.5 * smallestSpacing(grid));
    EXPECT_EQ(result.wrongSign, 0);
    EXPECT_EQ(result.outOfBandNotClamped, 0);
}

TEST(DistanceFromMesh, BoxOnVoxelCentresHasExactDistancesAndConsistentParity)
{
    // Corners, edges and face diagonals of this box lie exactly on voxel rows, so the parity
    // rays along i run through edges and vertices: the half-open rule must still count right.
    Shape box;
    box.kind = Shape::Kind::Box;
    box.boxMin = {10.0, 12.0, 8.0};
    box.boxMax = {30.0, 32.0, 28.0};
    const io::Grid grid = cubeGrid(40, 1.0);
    const DistanceField field = distanceFromMesh(box.mesh(), grid, 6.0f);
    const auto result = compare(
        field, [&](const glm::dvec3& p) { return box.signedDistanceMm(p); }, 1e-9, 1e-4);
    EXPECT_GT(result.inBand, 10000);
    EXPECT_EQ(result.wrongSign, 0);
    EXPECT_EQ(result.outOfBandNotClamped, 0);
}

TEST(DistanceFromMesh, SphereWithVerticesOnVoxelRows)
{
    // Centred on a voxel with a whole radius: both poles and the equator vertices at 0, 90, 180
    // and 270 degrees project onto voxel rows, where many triangles meet at one point.
    Shape sphere;
    sphere.centre = {32.0, 32.0, 32.0};
    sphere.radiusMm = 20.0;
    const io::Mesh mesh = sphere.mesh(64);
    const io::Grid grid = cubeGrid(64, 1.0);
    const double sag = facetSag(mesh, sphere.centre, sphere.radiusMm);
    const DistanceField field = distanceFromMesh(mesh, grid, 3.0f);
    const auto result = compare(
        field, [&](const glm::dvec3& p) { return sphere.signedDistanceMm(p); }, sag, sag + 1e-3);
    EXPECT_GT(result.inBand, 10000);
    EXPECT_EQ(result.wrongSign, 0);
    EXPECT_EQ(result.outOfBandNotClamped, 0);
}

TEST(DistanceFromMesh, CappedCylinderMatchesItsShape)
{
    Shape cylinder;
    cylinder.kind = Shape::Kind::Cylinder;
    cylinder.centre = {20.2, 19.7, 20.4};
    cylinder.radiusMm = 12.0;
    cylinder.axis = 1;
    cylinder.halfLengthMm = 10.0;
    const io::Grid grid = cubeGrid(40, 1.0);
    // The 128-gon sits inside the circle by r (1 - cos(pi / 128)).
    const double sag = cylinder.radiusMm * (1.0 - std::cos(std::numbers::pi / 128.0));
    const DistanceField field = distanceFromMesh(cylinder.mesh(128), grid, 4.0f);
    const auto result = compare(
        field, [&](const glm::dvec3& p) { return cylinder.signedDistanceMm(p); }, sag, sag + 1e-3);
    EXPECT_GT(result.inBand, 5000);
    EXPECT_EQ(result.wrongSign, 0);
    EXPECT_EQ(result.outOfBandNotClamped, 0);
}

TEST(DistanceFromMesh, EmptyMeshIsOutsideEverywhere)
{
    const DistanceField field = distanceFromMesh(io::Mesh{}, cubeGrid(8, 1.0), 3.0f);
    EXPECT_TRUE(std::all_of(field.distanceMm.begin(), field.distanceMm.end(),
                            [](float d) { return d == 3.0f; }));
}

TEST(DistanceFromMesh, HundredThousandTrianglesOnAtlasGridPrintsTime)
{
    io::Grid grid;
    grid.dims = {181, 217, 181};
    grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-90.0, -126.0, -72.0));
    Shape sphere;
    sphere.centre = grid.centreWorld() + glm::dvec3(0.3, -0.2, 0.1);
    sphere.radiusMm = 70.0;
    const io::Mesh mesh = sphere.mesh(316);
    const auto start = Clock::now();
    const DistanceField field = distanceFromMesh(mesh, grid, 4.0f);
    const double seconds = secondsSince(start);
    std::cout << "[ timing ] distanceFromMesh: " << mesh.triangles.size() << " triangles on "
              << grid.dims.x << "x" << grid.dims.y << "x" << grid.dims.z
              << ", band 4 mm: " << seconds << " s\n";
    EXPECT_GT(mesh.triangles.size(), 95000u);
    // Spot checks along the row through the centre (the full comparison is done above).
    const double sag = facetSag(mesh, sphere.centre, sphere.radiusMm);
    const glm::ivec3 middle = grid.dims / 2;
    for (int i = 0; i < grid.dims.x; ++i) {
        const double a = sphere.signedDistanceMm(voxelCentre(grid, i, middle.y, middle.z));
        const double d = field.distanceMm[grid.index(i, middle.y, middle.z)];
        EXPECT_NEAR(d, std::clamp(a, -4.0, 4.0), sag + 1e-3) << "i " << i;
    }
}

/// Voxel centres within the sphere are inside: the voxelization the mask path starts from.
Mask sphereMask(const io::Grid& grid, const Shape& sphere)
{
    Mask mask;
    mask.grid = grid;
    mask.inside.resize(grid.voxelCount());
    for (int k = 0; k < grid.dims.z; ++k) {
        for (int j = 0; j < grid.dims.y; ++j) {
            for (int i = 0; i < grid.dims.x; ++i) {
                mask.inside[grid.index(i, j, k)] =
                    sphere.signedDistanceMm(voxelCentre(grid, i, j, k)) <= 0.0 ? 1 : 0;
            }
        }
    }
    return mask;
}

TEST(DistanceFromMask, VoxelizedSphereWithinHalfAVoxel)
{
    Shape sphere;
    sphere.centre = {31.6, 32.2, 30.9};
    sphere.radiusMm = 20.0;
    const io::Grid grid = cubeGrid(64, 1.0);
    const Mask mask = sphereMask(grid, sphere);
    const float band = 4.0f;
    const DistanceField field = distanceFromMask(mask, band);
    ASSERT_EQ(field.distanceMm.size(), grid.voxelCount());
    double maxError = 0.0;
    int wrongSign = 0;
    for (int k = 0; k < grid.dims.z; ++k) {
        for (int j = 0; j < grid.dims.y; ++j) {
            for (int i = 0; i < grid.dims.x; ++i) {
                const std::size_t v = grid.index(i, j, k);
                const double d = field.distanceMm[v];
                if ((mask.inside[v] != 0) != (d < 0.0)) ++wrongSign;
                const double a = sphere.signedDistanceMm(voxelCentre(grid, i, j, k));
                if (std::abs(a) <= band) {
                    maxError = std::max(maxError, std::abs(d - std::clamp(a, -4.0, 4.0)));
                }
                EXPECT_LE(std::abs(d), band);
            }
        }
    }
    std::cout << "[ mask sphere 64^3 ] max |d - analytic| in band: " << maxError << " mm\n";
    EXPECT_LE(maxError, 0.5 * smallestSpacing(grid));
    EXPECT_EQ(wrongSign, 0);
}

TEST(DistanceFromMask, BoxFaceEdgeAndCorner)
{
    // Voxels 10..30 on each axis are inside, so the surface lies at 9.5 and 30.5.
    const io::Grid grid = cubeGrid(41, 1.0);
    Mask mask;
    mask.grid = grid;
    mask.inside.resize(grid.voxelCount());
    for (int k = 10; k <= 30; ++k) {
        for (int j = 10; j <= 30; ++j) {
            for (int i = 10; i <= 30; ++i) mask.inside[grid.index(i, j, k)] = 1;
        }
    }
    Shape box;
    box.kind = Shape::Kind::Box;
    box.boxMin = glm::dvec3(9.5);
    box.boxMax = glm::dvec3(30.5);
    const DistanceField field = distanceFromMask(mask, 8.0f);
    auto at = [&](int i, int j, int k) { return double(field.distanceMm[grid.index(i, j, k)]); };
    auto analytic = [&](int i, int j, int k) {
        return box.signedDistanceMm(voxelCentre(grid, i, j, k));
    };
    // Across a face the half-voxel correction is exact, outside and inside.
    EXPECT_NEAR(at(7, 20, 20), 2.5, 1e-5);
    EXPECT_NEAR(at(20, 20, 33), 2.5, 1e-5);
    EXPECT_NEAR(at(12, 20, 20), -2.5, 1e-5);
    EXPECT_NEAR(at(10, 20, 20), -0.5, 1e-5);
    EXPECT_NEAR(at(9, 20, 20), 0.5, 1e-5);
    EXPECT_NEAR(at(12, 12, 12), analytic(12, 12, 12), 1e-5); // inside, nearest face wins
    // Outside an edge and a corner the nearest inside centre is (3, 3) and (3, 3, 3) voxels off:
    // sqrt(18) - 0.5 and sqrt(27) - 0.5 against 2.5 sqrt(2) and 2.5 sqrt(3). The staircase
    // corner is half a voxel further out diagonally, so the error grows to (sqrt(d) - 1) / 2.
    EXPECT_NEAR(at(7, 7, 20), std::sqrt(18.0) - 0.5, 1e-5);
    EXPECT_NEAR(at(7, 7, 7), std::sqrt(27.0) - 0.5, 1e-5);
    EXPECT_NEAR(at(7, 7, 20), analytic(7, 7, 20), 0.5 * (std::sqrt(2.0) - 1.0) + 1e-5);
    EXPECT_NEAR(at(7, 7, 7), analytic(7, 7, 7), 0.5 * (std::sqrt(3.0) - 1.0) + 1e-5);
    EXPECT_EQ(at(0, 0, 0), 8.0); // clamped to the band
    EXPECT_EQ(at(20, 20, 20), -8.0);
}

TEST(DistanceFromMask, EmptyAndFullMasks)
{
    Mask mask;
    mask.grid = cubeGrid(6, 1.0);
    mask.inside.assign(mask.grid.voxelCount(), 0);
    DistanceField field = distanceFromMask(mask, 2.0f);
    EXPECT_TRUE(std::all_of(field.distanceMm.begin(), field.distanceMm.end(),
                            [](float d) { return d == 2.0f; }));
    mask.inside.assign(mask.grid.voxelCount(), 1);
    field = distanceFromMask(mask, 2.0f);
    EXPECT_TRUE(std::all_of(field.distanceMm.begin(), field.distanceMm.end(),
                            [](float d) { return d == -2.0f; }));
}

TEST(DistanceFromMask, AnisotropicSpacingAlongTheFineAxis)
{
    // Spacing (0.5, 1, 2): across x faces the correction is exact.
    Mask mask;
    mask.grid.dims = {40, 10, 10};
    mask.grid.worldFromVoxel = glm::scale(glm::dmat4(1.0), glm::dvec3(0.5, 1.0, 2.0));
    mask.inside.resize(mask.grid.voxelCount());
    for (int k = 0; k < 10; ++k) {
        for (int j = 0; j < 10; ++j) {
            for (int i = 20; i < 40; ++i) mask.inside[mask.grid.index(i, j, k)] = 1;
        }
    }
    const DistanceField field = distanceFromMask(mask, 5.0f);
    EXPECT_NEAR(field.distanceMm[mask.grid.index(19, 5, 5)], 0.25, 1e-5);
    EXPECT_NEAR(field.distanceMm[mask.grid.index(14, 5, 5)], 2.75, 1e-5);
    EXPECT_NEAR(field.distanceMm[mask.grid.index(22, 5, 5)], -1.25, 1e-5);
}

/// The union of `ids` (every non-zero label when empty), built here so this test does not depend
/// on the label selection code.
Mask maskOf(const io::LabelMap& labels, const std::vector<std::uint16_t>& ids)
{
    Mask mask;
    mask.grid = labels.grid;
    mask.inside.resize(labels.labels.size());
    for (std::size_t v = 0; v < labels.labels.size(); ++v) {
        const std::uint16_t id = labels.labels[v];
        mask.inside[v] =
            ids.empty() ? (id != 0) : std::find(ids.begin(), ids.end(), id) != ids.end();
    }
    return mask;
}

TEST(DistanceFromMask, AtlasLabelsPrintTime)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const io::LabelMap labels = io::readLabelMap(path);
    for (const auto& [name, ids] :
         {std::pair<const char*, std::vector<std::uint16_t>>{"labels 37,38", {37, 38}},
          std::pair<const char*, std::vector<std::uint16_t>>{"all labels", {}}}) {
        const Mask mask = maskOf(labels, ids);
        const auto start = Clock::now();
        const DistanceField field = distanceFromMask(mask, 4.0f);
        const double seconds = secondsSince(start);
        std::cout << "[ timing ] distanceFromMask on aal.nii.gz " << name << " ("
                  << labels.grid.dims.x << "x" << labels.grid.dims.y << "x" << labels.grid.dims.z
                  << "): " << seconds << " s\n";
        std::size_t wrongSign = 0, inside = 0;
        for (std::size_t v = 0; v < mask.inside.size(); ++v) {
            inside += mask.inside[v];
            if ((mask.inside[v] != 0) != (field.distanceMm[v] < 0.0f)) ++wrongSign;
        }
        EXPECT_GT(inside, 0u) << name;
        EXPECT_EQ(wrongSign, 0u) << name;
    }
}

TEST(ClipField, DistanceMappingAndBinary)
{
    DistanceField field;
    field.grid.dims = {7, 1, 1};
    field.bandMm = 4.0f;
    field.distanceMm = {0.0f, -4.0f, 4.0f, -2.0f, 2.0f, -100.0f, -1e-4f};
    const io::ClipVolume distance = clipFieldFrom(field, ClipFieldKind::Distance);
    EXPECT_TRUE(distance.distance);
    EXPECT_EQ(distance.bandMm, 4.0f);
    ASSERT_EQ(distance.values.size(), 7u);
    EXPECT_EQ(distance.values[0], 128); // 127.5 rounds half up: the surface reads as 128 / 255
    EXPECT_EQ(distance.values[1], 255);
    EXPECT_EQ(distance.values[2], 0);
    EXPECT_EQ(distance.values[3], 191); // 255 * 0.75 = 191.25
    EXPECT_EQ(distance.values[4], 64);  // 255 * 0.25 = 63.75
    EXPECT_EQ(distance.values[5], 255);
    const io::ClipVolume binary = clipFieldFrom(field, ClipFieldKind::Binary);
    EXPECT_FALSE(binary.distance);
    const std::vector<std::uint8_t> expected{0, 255, 0, 255, 0, 255, 255};
    EXPECT_EQ(binary.values, expected);
}

TEST(ClipField, FadeWeightsFallSmoothlyFromTheFocusToTheContext)
{
    DistanceField field;
    field.grid.dims = {8, 1, 1};
    field.bandMm = 10.0f;
    field.distanceMm = {-3.0f, 0.0f, 2.5f, 5.0f, 7.5f, 10.0f, 10.0f, 1.0f};
    const float context = 0.2f;
    const std::vector<std::uint8_t> w = fadeWeights(field, 10.0f, context);
    ASSERT_EQ(w.size(), 8u);
    EXPECT_EQ(w[0], 255); // inside the focus
    EXPECT_EQ(w[1], 255); // on its surface
    // Half way, smoothstep is 1/2: the weight is half way between 1 and the context.
    EXPECT_EQ(w[3], std::lround(255.0 * (0.2 + 0.8 * 0.5)));
    // smoothstep(0.25) = 0.15625: 1 - 0.8 * 0.15625 = 0.875
    EXPECT_EQ(w[2], std::lround(255.0 * 0.875));
    EXPECT_EQ(w[5], std::lround(255.0 * context)); // at the width and beyond: the context
    for (int i = 1; i < 5; ++i) EXPECT_GT(w[i], w[i + 1]) << i; // strictly falling in between
    // Smooth at the focus: 1 mm out it has fallen by under 3 %.
    EXPECT_GT(w[7], 0.97 * 255);
}

glm::dvec3 boxCorner(const io::Grid& grid, int corner)
{
    const glm::dvec3 v{(corner & 1) ? grid.dims.x - 0.5 : -0.5,
                       (corner & 2) ? grid.dims.y - 0.5 : -0.5,
                       (corner & 4) ? grid.dims.z - 0.5 : -0.5};
    return glm::dvec3(grid.worldFromVoxel * glm::dvec4(v, 1.0));
}

TEST(ClipField, GridWithResolutionKeepsTheBox)
{
    io::Grid like;
    like.dims = {181, 217, 181};
    like.worldFromVoxel = glm::dmat4(1.0);
    like.worldFromVoxel[0] = glm::dvec4(-1.0, 0.0, 0.0, 0.0); // radiological x, as in AAL
    like.worldFromVoxel[3] = glm::dvec4(90.0, -126.0, -72.0, 1.0);
    const io::Grid grid = gridWithResolution(like, 64);
    // 217 mm / 64 = 3.390625 mm; 181 mm / 3.390625 = 53.38 -> 53 voxels of 181 / 53 mm.
    EXPECT_EQ(grid.dims, glm::ivec3(53, 64, 53));
    const glm::dvec3 spacing = grid.spacingMm();
    EXPECT_NEAR(spacing.y, 217.0 / 64.0, 1e-12);
    EXPECT_NEAR(spacing.x, 181.0 / 53.0, 1e-12);
    EXPECT_NEAR(spacing.z, 181.0 / 53.0, 1e-12);
    // Cubic up to whole voxel counts: at most half a voxel over a side of 53.
    EXPECT_LT(std::abs(spacing.x / spacing.y - 1.0), 0.5 / 53.0);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 a = boxCorner(grid, corner), b = boxCorner(like, corner);
        EXPECT_LT(glm::length(a - b), 1e-9) << "corner " << corner;
    }
    for (int axis = 0; axis < 3; ++axis) {
        const glm::dvec3 d = glm::dvec3(grid.worldFromVoxel[axis]) / spacing[axis];
        const glm::dvec3 e = glm::dvec3(like.worldFromVoxel[axis]);
        EXPECT_LT(glm::length(d - e), 1e-12) << "axis " << axis;
    }
}

TEST(ClipField, GridWithResolutionExactlyCubicWhenSidesDivide)
{
    io::Grid like = skewGrid(glm::dvec3(5.0, 6.0, 7.0));
    like.dims = {128, 64, 32};
    like.worldFromVoxel[0] *= 1.0 / glm::length(glm::dvec3(like.worldFromVoxel[0]));
    like.worldFromVoxel[1] *= 1.0 / glm::length(glm::dvec3(like.worldFromVoxel[1]));
    like.worldFromVoxel[2] *= 1.0 / glm::length(glm::dvec3(like.worldFromVoxel[2]));
    const io::Grid grid = gridWithResolution(like, 64);
    EXPECT_EQ(grid.dims, glm::ivec3(64, 32, 16));
    const glm::dvec3 spacing = grid.spacingMm();
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(spacing[axis], 2.0, 1e-12);
    for (int corner = 0; corner < 8; ++corner) {
        EXPECT_LT(glm::length(boxCorner(grid, corner) - boxCorner(like, corner)), 1e-9);
    }
    EXPECT_EQ(gridWithResolution(like, 1).dims, glm::ivec3(1, 1, 1));
}

} // namespace
} // namespace volclip::segmentation
