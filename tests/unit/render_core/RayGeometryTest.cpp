#include "Pinhole.h"

#include "volclip/render/Camera.h"
#include "volclip/render/RayGeometry.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace volclip;
using namespace volclip::render;
using volclip::test::Pinhole;

namespace {

/// A grid turned about an oblique axis, flipped along voxel y and anisotropic (0.8 x 1.3 x 2.5 mm),
/// away from the origin: every shortcut that holds only for axis-aligned, isotropic or
/// right-handed grids shows here.
io::Grid obliqueGrid()
{
    io::Grid grid;
    grid.dims = {20, 14, 9};
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(30.0, -12.0, 7.0));
    m = glm::rotate(m, glm::radians(37.0), glm::normalize(glm::dvec3(1.0, 2.0, -0.5)));
    grid.worldFromVoxel = glm::scale(m, glm::dvec3(0.8, -1.3, 2.5));
    return grid;
}

glm::dvec3 worldOf(const io::Grid& grid, const glm::dvec3& voxel)
{
    return glm::dvec3(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
}

glm::dvec3 voxelOf(const io::Grid& grid, const glm::dvec3& world)
{
    return glm::dvec3(grid.voxelFromWorld() * glm::dvec4(world, 1.0));
}

/// Two unit vectors spanning the plane orthogonal to n.
void planeAxes(const glm::dvec3& n, glm::dvec3& u, glm::dvec3& v)
{
    const glm::dvec3 unit = glm::normalize(n);
    const glm::dvec3 other = std::abs(unit.x) < 0.8 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    u = glm::normalize(glm::cross(unit, other));
    v = glm::cross(unit, u);
}

/// World planes through and around the grid, with normals of any length and direction.
std::vector<ClipPlane> worldPlanes(const io::Grid& grid)
{
    const glm::dvec3 c = grid.centreWorld();
    return {
        {c, {0.3, -1.0, 2.0}},
        {c + glm::dvec3(4.0, 1.0, -3.0), {-5.0, 0.5, 0.25}},
        {c + glm::dvec3(-2.0, 6.0, 1.0), {0.0, 0.0, 1.0}},
        {worldOf(grid, {3.0, 2.0, 1.0}), {1.0, 1.0, 1.0}},
        // A world axis that is none of the grid's.
        {c + glm::dvec3(0.0, -7.0, 0.0), {0.0, 3.0, 0.0}},
    };
}

double signedDistanceMm(const ClipPlane& plane, const glm::dvec3& world)
{
    return glm::dot(glm::normalize(plane.normalWorld), world - plane.pointWorld);
}

double planeValue(const glm::vec4& plane, const glm::dvec3& voxel)
{
    return glm::dot(glm::dvec3(plane), voxel) + double(plane.w);
}

/// A ray in voxel space through `fromVoxel` towards `toVoxel`, as RayGeometry::ray hands it over.
VoxelRay voxelRay(const glm::dvec3& fromVoxel, const glm::dvec3& toVoxel, float tEnter, float tExit)
{
    VoxelRay ray;
    ray.originVoxel = glm::vec3(fromVoxel);
    ray.directionVoxel = glm::vec3(glm::normalize(toVoxel - fromVoxel));
    ray.tEnter = tEnter;
    ray.tExit = tExit;
    return ray;
}

/// The ray parameter where the ray's world point crosses the plane, solved in world mm: the
/// world point moves linearly with t, so is its signed distance.
double worldCrossing(const io::Grid& grid, const ClipPlane& plane, const VoxelRay& ray,
                     double& slope)
{
    const glm::dvec3 o = glm::dvec3(ray.originVoxel);
    const glm::dvec3 d = glm::dvec3(ray.directionVoxel);
    const double at0 = signedDistanceMm(plane, worldOf(grid, o));
    slope = signedDistanceMm(plane, worldOf(grid, o + d)) - at0;
    return -at0 / slope;
}

struct CameraCase {
    const char* name;
    OrbitCamera camera;
    glm::ivec2 size;
};

std::vector<CameraCase> cameraCases(const io::Grid& grid)
{
    std::vector<CameraCase> cases;
    OrbitCamera framed = OrbitCamera::framing(grid);
    framed.azimuthDeg = 30.0;
    framed.elevationDeg = 20.0;
    cases.push_back({"framed, turned and raised", framed, {96, 64}});

    // Zoomed in on a target off the grid centre: the box fills the picture, corners included.
    OrbitCamera zoomed = OrbitCamera::framing(grid);
    zoomed.target += glm::dvec3(2.0, -1.5, 1.0);
    zoomed.zoom = 3.5;
    zoomed.azimuthDeg = -65.0;
    zoomed.elevationDeg = -35.0;
    cases.push_back({"zoomed, off centre", zoomed, {50, 120}});

    // Other axes: view-up and front neither unit nor orthogonal, a wide view angle from close
    // by, so the rays fan out widely.
    OrbitCamera tilted;
    tilted.target = grid.centreWorld() + glm::dvec3(-3.0, 2.0, 4.0);
    tilted.distanceMm = 60.0;
    tilted.viewUp = {0.2, 1.0, 0.3};
    tilted.front = {1.0, 0.0, -0.4};
    tilted.azimuthDeg = 140.0;
    tilted.elevationDeg = 10.0;
    tilted.zoom = 1.8;
    tilted.viewAngleDeg = 60.0;
    cases.push_back({"other view-up and front", tilted, {96, 64}});

    OrbitCamera wide = tilted;
    wide.azimuthDeg = -100.0;
    wide.elevationDeg = 55.0;
    wide.zoom = 1.3;
    cases.push_back({"other view-up, steep", wide, {50, 120}});
    return cases;
}

/// Pixels to check: the four corners of the picture, the centre, the middles of the edges and a
/// lattice over the rest.
std::vector<glm::ivec2> pixelsOf(glm::ivec2 size)
{
    std::vector<glm::ivec2> pixels{{0, 0},
                                   {size.x - 1, 0},
                                   {0, size.y - 1},
                                   {size.x - 1, size.y - 1},
                                   {size.x / 2, size.y / 2},
                                   {size.x / 2, 0},
                                   {0, size.y / 2},
                                   {size.x - 1, size.y / 3},
                                   {size.x / 3, size.y - 1}};
    for (int y = 1; y < size.y; y += 7)
        for (int x = 2; x < size.x; x += 9) pixels.push_back({x, y});
    return pixels;
}

double distanceToLine(const glm::dvec3& point, const glm::dvec3& origin,
                      const glm::dvec3& unitDirection)
{
    return glm::length(glm::cross(point - origin, unitDirection));
}

} // namespace

TEST(RayGeometryTest, VoxelPlanesHaveTheWorldSideSignAndTheWorldDistance)
{
    const io::Grid grid = obliqueGrid();
    ASSERT_LT(glm::determinant(glm::dmat3(grid.worldFromVoxel)), 0.0); // the grid is flipped
    const std::vector<ClipPlane> planes = worldPlanes(grid);
    const std::vector<glm::vec4> voxel = voxelPlanes(planes, grid);
    ASSERT_EQ(voxel.size(), planes.size());
    std::mt19937 random(11);
    std::uniform_real_distribution<double> unit(-0.3, 1.3);
    for (std::size_t p = 0; p < planes.size(); ++p) {
        int kept = 0, cut = 0;
        for (int sample = 0; sample < 400; ++sample) {
            const glm::dvec3 v =
                glm::dvec3(unit(random), unit(random), unit(random)) * glm::dvec3(grid.dims);
            const double world = signedDistanceMm(planes[p], worldOf(grid, v));
            const double value = planeValue(voxel[p], v);
            // (A^T n) . v + n . b - n . point = n . (A v + b - point) with a unit n: the value is
            // the signed world distance in mm itself, whatever the grid's scale and flip.
            ASSERT_NEAR(value, world, 2e-4 * (1.0 + std::abs(world))) << "plane " << p;
            if (std::abs(world) > 1e-3) {
                ASSERT_EQ(value > 0.0, world > 0.0) << "plane " << p << " sample " << sample;
                ++(world > 0.0 ? kept : cut);
            }
        }
        // Every plane cuts the sampled region, so both signs were checked.
        EXPECT_GT(kept, 20) << "plane " << p;
        EXPECT_GT(cut, 20) << "plane " << p;
    }
}

TEST(RayGeometryTest, VoxelPlaneNormalIsTheVoxelSpacePlanesNormalScaledByMmPerVoxel)
{
    // The world plane maps to a voxel-space plane; build it from three of its world points
    // mapped into voxel space. A voxel point at Euclidean voxel distance e from it is at world
    // distance e * |A^T n| (n the unit world normal): so (n_v, d) must be that plane's unit
    // normal times |A^T n| = world distance / voxel distance.
    const io::Grid grid = obliqueGrid();
    const std::vector<ClipPlane> planes = worldPlanes(grid);
    const std::vector<glm::vec4> voxel = voxelPlanes(planes, grid);
    for (std::size_t p = 0; p < planes.size(); ++p) {
        glm::dvec3 u, w;
        planeAxes(planes[p].normalWorld, u, w);
        const glm::dvec3 p0 = voxelOf(grid, planes[p].pointWorld);
        const glm::dvec3 p1 = voxelOf(grid, planes[p].pointWorld + 10.0 * u);
        const glm::dvec3 p2 = voxelOf(grid, planes[p].pointWorld + 10.0 * w);
        glm::dvec3 normalVoxel = glm::normalize(glm::cross(p1 - p0, p2 - p0));
        // Orient it towards the kept side: the world normal's end point, mapped.
        if (glm::dot(normalVoxel,
                     voxelOf(grid, planes[p].pointWorld + planes[p].normalWorld) - p0) < 0.0)
            normalVoxel = -normalVoxel;
        const glm::dvec3 probeVoxel = p0 + 3.0 * normalVoxel; // 3 voxels off the plane
        const double worldPerVoxel = signedDistanceMm(planes[p], worldOf(grid, probeVoxel)) / 3.0;
        const glm::dvec3 expected = worldPerVoxel * normalVoxel;
        EXPECT_NEAR(voxel[p].x, expected.x, 1e-5 * (1.0 + std::abs(expected.x))) << "plane " << p;
        EXPECT_NEAR(voxel[p].y, expected.y, 1e-5 * (1.0 + std::abs(expected.y))) << "plane " << p;
        EXPECT_NEAR(voxel[p].z, expected.z, 1e-5 * (1.0 + std::abs(expected.z))) << "plane " << p;
        // Between the grid's shortest (0.8) and longest (2.5) mm per voxel.
        EXPECT_GT(worldPerVoxel, 0.8 - 1e-9);
        EXPECT_LT(worldPerVoxel, 2.5 + 1e-9);
    }
}

TEST(RayGeometryTest, PointsOnAWorldPlaneAreOnItsVoxelPlane)
{
    const io::Grid grid = obliqueGrid();
    const std::vector<ClipPlane> planes = worldPlanes(grid);
    const std::vector<glm::vec4> voxel = voxelPlanes(planes, grid);
    for (std::size_t p = 0; p < planes.size(); ++p) {
        glm::dvec3 u, w;
        planeAxes(planes[p].normalWorld, u, w);
        for (double a = -20.0; a <= 20.0; a += 5.0)
            for (double b = -20.0; b <= 20.0; b += 5.0) {
                const glm::dvec3 v = voxelOf(grid, planes[p].pointWorld + a * u + b * w);
                ASSERT_NEAR(planeValue(voxel[p], v), 0.0, 1e-4)
                    << "plane " << p << " at " << a << ", " << b;
            }
    }
}

TEST(RayGeometryTest, ClipRayToPlanesCutsTheRayWhereItsWorldPointCrossesThePlane)
{
    const io::Grid grid = obliqueGrid();
    const std::vector<ClipPlane> planes = worldPlanes(grid);
    const std::vector<glm::vec4> voxel = voxelPlanes(planes, grid);
    const glm::dvec3 centre = 0.5 * (glm::dvec3(grid.dims) - 1.0);
    // Rays across the grid from many directions, each long enough to cross every plane.
    std::mt19937 random(5);
    std::uniform_real_distribution<double> spread(-1.0, 1.0);
    int entering = 0, leaving = 0;
    for (std::size_t p = 0; p < planes.size(); ++p)
        for (int sample = 0; sample < 60; ++sample) {
            const glm::dvec3 offset =
                glm::normalize(glm::dvec3(spread(random), spread(random), spread(random))) * 30.0;
            VoxelRay ray = voxelRay(centre - offset, centre + offset, 2.0f, 58.0f);
            const VoxelRay before = ray;
            double slope = 0.0;
            const double crossing = worldCrossing(grid, planes[p], ray, slope);
            if (std::abs(slope) < 1e-3) continue; // nearly parallel: its own test
            clipRayToPlanes(ray, {voxel[p]});
            const double tolerance = 1e-4 * (1.0 + std::abs(crossing));
            if (slope > 0.0) {
                // Moving towards the kept side: the part before the crossing is cut.
                ASSERT_FLOAT_EQ(ray.tExit, before.tExit);
                ASSERT_NEAR(ray.tEnter, std::max(crossing, double(before.tEnter)), tolerance)
                    << "plane " << p;
                entering += crossing > before.tEnter && crossing < before.tExit;
            } else {
                ASSERT_FLOAT_EQ(ray.tEnter, before.tEnter);
                ASSERT_NEAR(ray.tExit, std::min(crossing, double(before.tExit)), tolerance)
                    << "plane " << p;
                leaving += crossing > before.tEnter && crossing < before.tExit;
            }
            // The kept stretch is on the kept side: its middle has a non-negative world distance.
            if (ray.hitsVolume()) {
                const double mid = 0.5 * (ray.tEnter + ray.tExit);
                const glm::dvec3 at =
                    glm::dvec3(ray.originVoxel) + mid * glm::dvec3(ray.directionVoxel);
                ASSERT_GE(signedDistanceMm(planes[p], worldOf(grid, at)), -1e-3) << "plane " << p;
            }
        }
    EXPECT_GT(entering, 50);
    EXPECT_GT(leaving, 50);
}

TEST(RayGeometryTest, TwoOppositePlanesKeepTheSlabBetweenThem)
{
    const io::Grid grid = obliqueGrid();
    const glm::dvec3 c = grid.centreWorld();
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.4, -0.7, 0.6));
    const std::vector<ClipPlane> planes{{c - 3.0 * n, n}, {c + 2.0 * n, -n}};
    // A ray through the centre at an angle to the slab: it is kept where the world distance to
    // the centre plane lies in [-3, 2] mm.
    const glm::dvec3 centreVoxel = voxelOf(grid, c);
    const glm::dvec3 towards =
        voxelOf(grid, c + 40.0 * glm::normalize(n + glm::dvec3(0.5, 0.5, -0.2)));
    VoxelRay ray = voxelRay(2.0 * centreVoxel - towards, towards, 0.0f, 1e4f);
    clipRayToPlanes(ray, voxelPlanes(planes, grid));
    ASSERT_TRUE(ray.hitsVolume());
    const auto distanceAt = [&](double t) {
        const glm::dvec3 v = glm::dvec3(ray.originVoxel) + t * glm::dvec3(ray.directionVoxel);
        return glm::dot(n, worldOf(grid, v) - c);
    };
    EXPECT_NEAR(distanceAt(ray.tEnter), -3.0, 1e-3);
    EXPECT_NEAR(distanceAt(ray.tExit), 2.0, 1e-3);
}

TEST(RayGeometryTest, ARayParallelToAPlaneIsKeptOrCutWhole)
{
    // Voxel planes written by hand with exact zeros, so the ray is exactly parallel.
    const glm::vec4 keepsZAboveThree{0.0f, 0.0f, 2.0f, -6.0f}; // 2 z - 6 >= 0
    VoxelRay above = voxelRay({-5.0, 1.0, 4.0}, {5.0, 1.0, 4.0}, 1.0f, 9.0f);
    clipRayToPlanes(above, {keepsZAboveThree});
    EXPECT_FLOAT_EQ(above.tEnter, 1.0f);
    EXPECT_FLOAT_EQ(above.tExit, 9.0f);
    EXPECT_TRUE(above.hitsVolume());
    VoxelRay below = voxelRay({-5.0, 1.0, 2.5}, {5.0, 1.0, 2.5}, 1.0f, 9.0f);
    clipRayToPlanes(below, {keepsZAboveThree});
    EXPECT_FALSE(below.hitsVolume());
    // The same case on the oblique grid: a ray along a direction within the world plane,
    // on either side of it.
    const io::Grid grid = obliqueGrid();
    const ClipPlane plane{grid.centreWorld(), {0.3, -1.0, 2.0}};
    glm::dvec3 u, w;
    planeAxes(plane.normalWorld, u, w);
    const glm::dvec3 n = glm::normalize(plane.normalWorld);
    for (const double side : {4.0, -4.0}) {
        const glm::dvec3 from = plane.pointWorld + side * n - 30.0 * (u + w);
        const glm::dvec3 to = plane.pointWorld + side * n + 30.0 * (u + w);
        VoxelRay ray = voxelRay(voxelOf(grid, from), voxelOf(grid, to), 3.0f, 40.0f);
        clipRayToPlanes(ray, voxelPlanes({plane}, grid));
        if (side > 0.0) {
            EXPECT_FLOAT_EQ(ray.tEnter, 3.0f);
            EXPECT_FLOAT_EQ(ray.tExit, 40.0f);
        } else {
            EXPECT_FALSE(ray.hitsVolume());
        }
    }
}

TEST(RayGeometryTest, RaysFollowAPinholeCameraOffAxisOnAnObliqueGrid)
{
    const io::Grid grid = obliqueGrid();
    const glm::dmat3 voxelFromWorldLinear = glm::inverse(glm::dmat3(grid.worldFromVoxel));
    const glm::dvec3 low(-0.5), high = glm::dvec3(grid.dims) - 0.5;
    for (const CameraCase& c : cameraCases(grid)) {
        SCOPED_TRACE(c.name);
        const Pinhole pinhole = Pinhole::of(c.camera, c.size);
        // The eye outside the grid, so every ray enters the box after the near plane.
        const glm::dvec3 eyeVoxel = voxelOf(grid, pinhole.eye);
        ASSERT_FALSE(glm::all(glm::greaterThan(eyeVoxel, low)) &&
                     glm::all(glm::lessThan(eyeVoxel, high)));
        const RayGeometry geometry = RayGeometry::make(grid, c.camera, c.size);
        EXPECT_EQ(geometry.size, c.size);
        EXPECT_EQ(geometry.dims, grid.dims);
        int hits = 0, misses = 0, cornerHits = 0;
        for (const glm::ivec2 pixel : pixelsOf(c.size)) {
            SCOPED_TRACE(testing::Message() << "pixel " << pixel.x << ", " << pixel.y);
            const VoxelRay ray = geometry.ray(pixel.x, pixel.y);
            const glm::dvec3 world = pinhole.direction(pixel.x, pixel.y);
            const glm::dvec3 direction = glm::normalize(voxelFromWorldLinear * world);
            const glm::dvec3 d(ray.directionVoxel);
            EXPECT_NEAR(glm::length(d), 1.0, 1e-6);
            EXPECT_NEAR(d.x, direction.x, 1e-5);
            EXPECT_NEAR(d.y, direction.y, 1e-5);
            EXPECT_NEAR(d.z, direction.z, 1e-5);
            EXPECT_NEAR(ray.directionWorld.x, world.x, 1e-5);
            EXPECT_NEAR(ray.directionWorld.y, world.y, 1e-5);
            EXPECT_NEAR(ray.directionWorld.z, world.z, 1e-5);
            // The ray's line goes through the eye (its origin is on the near plane, in front).
            const glm::dvec3 origin(ray.originVoxel);
            EXPECT_LT(distanceToLine(eyeVoxel, origin, direction), 1e-4);
            EXPECT_GT(glm::dot(origin - eyeVoxel, direction), 0.0);
            // Entry and exit: the test's slab test of the pinhole ray from the eye, in voxels.
            const auto stretch = volclip::test::boxInterval(eyeVoxel, direction, low, high);
            if (!stretch || stretch->length() < 1e-3) {
                if (!stretch) {
                    EXPECT_FALSE(ray.hitsVolume());
                    ++misses;
                }
                continue;
            }
            ASSERT_TRUE(ray.hitsVolume());
            ++hits;
            cornerHits += (pixel.x == 0 || pixel.x == c.size.x - 1) &&
                          (pixel.y == 0 || pixel.y == c.size.y - 1);
            const glm::dvec3 entry = eyeVoxel + stretch->near * direction;
            const glm::dvec3 exit = eyeVoxel + stretch->far * direction;
            const glm::dvec3 rayEntry = origin + double(ray.tEnter) * d;
            const glm::dvec3 rayExit = origin + double(ray.tExit) * d;
            EXPECT_LT(glm::length(rayEntry - entry), 5e-4);
            EXPECT_LT(glm::length(rayExit - exit), 5e-4);
            EXPECT_NEAR(ray.tExit - ray.tEnter, stretch->far - stretch->near, 5e-4);
        }
        EXPECT_GT(hits, 10);
        // The zoomed view has the box behind all four corners; the framed one has room around it.
        if (std::string(c.name) == "zoomed, off centre") {
            EXPECT_EQ(cornerHits, 4);
        }
        if (std::string(c.name) == "framed, turned and raised") {
            EXPECT_GT(misses, 10);
        }
    }
}

TEST(RayGeometryTest, PlanesNarrowEveryPixelsRayToTheWorldHalfSpaces)
{
    const io::Grid grid = obliqueGrid();
    const glm::dmat3 voxelFromWorldLinear = glm::inverse(glm::dmat3(grid.worldFromVoxel));
    const glm::dvec3 low(-0.5), high = glm::dvec3(grid.dims) - 0.5;
    const CameraCase c = cameraCases(grid)[1]; // the box behind every pixel
    const Pinhole pinhole = Pinhole::of(c.camera, c.size);
    // A slab 6 mm thick, oblique to the view: one plane raises entries, the other lowers exits.
    const glm::dvec3 n = glm::normalize(glm::dvec3(0.6, 0.2, -1.0));
    const glm::dvec3 middle = grid.centreWorld() + glm::dvec3(1.0, 0.5, -0.5);
    const std::vector<ClipPlane> planes{{middle - 3.0 * n, 2.0 * n}, {middle + 3.0 * n, -n}};
    RayGeometry geometry = RayGeometry::make(grid, c.camera, c.size);
    geometry.planesVoxel = voxelPlanes(planes, grid);
    int narrowedEnter = 0, narrowedExit = 0;
    for (const glm::ivec2 pixel : pixelsOf(c.size)) {
        SCOPED_TRACE(testing::Message() << "pixel " << pixel.x << ", " << pixel.y);
        const VoxelRay ray = geometry.ray(pixel.x, pixel.y);
        // In world mm along the pinhole ray: the box stretch (through voxel space, where the
        // box is axis-aligned) met with each half-space n . (eye + s w - point) >= 0.
        const glm::dvec3 world = pinhole.direction(pixel.x, pixel.y);
        const glm::dvec3 direction = voxelFromWorldLinear * world; // voxels per mm along it
        const auto box =
            volclip::test::boxInterval(voxelOf(grid, pinhole.eye), direction, low, high);
        if (!box) continue;
        double near = box->near, far = box->far;
        for (const ClipPlane& plane : planes) {
            const glm::dvec3 unit = glm::normalize(plane.normalWorld);
            const double at = glm::dot(unit, pinhole.eye - plane.pointWorld);
            const double along = glm::dot(unit, world);
            if (along > 0.0)
                near = std::max(near, -at / along);
            else
                far = std::min(far, -at / along);
        }
        if (far - near < 1e-2) {
            if (far - near < -1e-2) {
                EXPECT_FALSE(ray.hitsVolume());
            }
            continue;
        }
        ASSERT_TRUE(ray.hitsVolume());
        narrowedEnter += near > box->near + 1e-2;
        narrowedExit += far < box->far - 1e-2;
        const glm::dvec3 origin(ray.originVoxel), d(ray.directionVoxel);
        const glm::dvec3 entry = voxelOf(grid, pinhole.eye + near * world);
        const glm::dvec3 exit = voxelOf(grid, pinhole.eye + far * world);
        EXPECT_LT(glm::length(origin + double(ray.tEnter) * d - entry), 5e-4);
        EXPECT_LT(glm::length(origin + double(ray.tExit) * d - exit), 5e-4);
    }
    EXPECT_GT(narrowedEnter, 10);
    EXPECT_GT(narrowedExit, 10);
}
