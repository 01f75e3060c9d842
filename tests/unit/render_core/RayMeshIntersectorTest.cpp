#include "Pinhole.h"

#include "volclip/render/Camera.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RayMeshIntersector.h"
#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>
#include <vector>

using namespace volclip;
using namespace volclip::render;

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// The box of every cube test: dyadic bounds, so the grazing rays below hit edges and vertices
/// exactly in double arithmetic, and a different size along each axis.
const glm::dvec3 kLow{-1.0, -2.0, 0.0};
const glm::dvec3 kHigh{3.0, 2.0, 4.0};

/// 12 triangles, counter-clockwise seen from outside when `outward` (clockwise when not). Face
/// of axis a spans the two other axes b = a + 1, c = a + 2 (cyclic); its quad runs (b, c) =
/// (0, 0), (1, 0), (1, 1), (0, 1), whose normal e_b x e_c is +e_a, and is split along the
/// diagonal from (0, 0) to (1, 1). Each face has its own four corners: the intersector takes
/// triangles, not shared vertices, and coincident corners are still a closed surface.
io::Mesh cubeMesh(const glm::dvec3& low, const glm::dvec3& high, bool outward = true)
{
    io::Mesh mesh;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const int b = (axis + 1) % 3, c = (axis + 2) % 3;
            const unsigned first = unsigned(mesh.positions.size());
            for (const glm::ivec2 corner :
                 {glm::ivec2(0, 0), glm::ivec2(1, 0), glm::ivec2(1, 1), glm::ivec2(0, 1)}) {
                glm::dvec3 p;
                p[axis] = side ? high[axis] : low[axis];
                p[b] = corner.x ? high[b] : low[b];
                p[c] = corner.y ? high[c] : low[c];
                mesh.positions.emplace_back(p);
            }
            const bool ccw = (side == 1) == outward;
            if (ccw) {
                mesh.triangles.emplace_back(first, first + 1, first + 2);
                mesh.triangles.emplace_back(first, first + 2, first + 3);
            } else {
                mesh.triangles.emplace_back(first, first + 3, first + 2);
                mesh.triangles.emplace_back(first, first + 2, first + 1);
            }
        }
    return mesh;
}

void append(io::Mesh& to, const io::Mesh& from)
{
    const unsigned offset = unsigned(to.positions.size());
    to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
    for (const glm::uvec3& t : from.triangles) to.triangles.push_back(t + glm::uvec3(offset));
}

glm::dvec3 triangleNormal(const io::Mesh& mesh, const glm::uvec3& t)
{
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    return glm::normalize(glm::cross(b - a, c - a));
}

glm::dvec3 triangleCentre(const io::Mesh& mesh, const glm::uvec3& t)
{
    const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
    return (a + b + c) / 3.0;
}

/// A torus about the z axis through `centre`: major radius R, tube radius r, vertices on the
/// surface at half-step angles (so no vertex lies in the planes y = 0 or z = 0 of the centre).
struct Torus {
    glm::dvec3 centre{0.5, -0.25, 1.0};
    double major = 3.0;
    double minor = 1.0;
    int around = 48; // about the z axis
    int tube = 24;   // about the tube's centre circle
    // How far the flat facets can be from the true surface: the chords of both circles.
    double deviation() const
    {
        return (major + minor) * (1.0 - std::cos(std::numbers::pi / around)) +
               minor * (1.0 - std::cos(std::numbers::pi / tube));
    }
    io::Mesh mesh() const
    {
        io::Mesh mesh;
        for (int i = 0; i < around; ++i)
            for (int j = 0; j < tube; ++j) {
                const double theta = 2.0 * std::numbers::pi * (i + 0.5) / around;
                const double phi = 2.0 * std::numbers::pi * (j + 0.5) / tube;
                const double rho = major + minor * std::cos(phi);
                mesh.positions.emplace_back(centre + glm::dvec3(rho * std::cos(theta),
                                                                rho * std::sin(theta),
                                                                minor * std::sin(phi)));
            }
        const auto at = [&](int i, int j) { return unsigned((i % around) * tube + (j % tube)); };
        // dp/dtheta x dp/dphi points out of the tube, so (i, j) -> (i + 1, j) -> (i + 1, j + 1) is
        // counter-clockwise seen from outside.
        for (int i = 0; i < around; ++i)
            for (int j = 0; j < tube; ++j) {
                mesh.triangles.emplace_back(at(i, j), at(i + 1, j), at(i + 1, j + 1));
                mesh.triangles.emplace_back(at(i, j), at(i + 1, j + 1), at(i, j + 1));
            }
        return mesh;
    }
    // The nearest point of the tube's centre circle.
    glm::dvec3 coreNear(const glm::dvec3& p) const
    {
        const glm::dvec3 q = p - centre;
        return centre + major * glm::normalize(glm::dvec3(q.x, q.y, 0.0));
    }
};

std::vector<double> crossings(const RayMeshIntersector& intersector, const glm::dvec3& origin,
                              const glm::dvec3& direction, double tMin = -kInfinity,
                              double tMax = kInfinity)
{
    std::vector<double> result{-123.0}; // intersect must clear what was there
    intersector.intersect(origin, direction, tMin, tMax, result);
    return result;
}

} // namespace

TEST(RayMeshIntersectorTest, EveryTriangleIsHitWithItsOutwardNormal)
{
    // Each facet of the test meshes, shot at its centre from just outside along its own
    // counter-clockwise normal: the first crossing is that facet, a quarter mm away, with that
    // normal. The normals the meshes are built with point away from the solid (checked here
    // against the shapes' geometry), so the reported ones are outward.
    const io::Mesh cube = cubeMesh(kLow, kHigh);
    ASSERT_EQ(cube.triangles.size(), 12u);
    const Torus torus;
    const io::Mesh ring = torus.mesh();
    const glm::dvec3 middle = 0.5 * (kLow + kHigh);
    for (const io::Mesh* mesh : {&cube, &ring}) {
        const RayMeshIntersector intersector(*mesh);
        std::vector<RayMeshIntersector::Hit> hits;
        for (std::uint32_t i = 0; i < mesh->triangles.size(); ++i) {
            const glm::uvec3& t = mesh->triangles[i];
            const glm::dvec3 normal = triangleNormal(*mesh, t);
            const glm::dvec3 centre = triangleCentre(*mesh, t);
            const glm::dvec3 away =
                mesh == &cube ? centre - middle : centre - torus.coreNear(centre);
            ASSERT_GT(glm::dot(normal, away), 0.0)
                << "the test mesh's triangle " << i << " faces inward";
            intersector.intersectWithNormals(centre + 0.25 * normal, -normal, 0.0, kInfinity, hits);
            ASSERT_FALSE(hits.empty()) << "triangle " << i;
            EXPECT_EQ(hits[0].triangle, i);
            EXPECT_NEAR(hits[0].t, 0.25, 1e-6) << "triangle " << i;
            EXPECT_NEAR(glm::distance(hits[0].normal, normal), 0.0, 1e-6) << "triangle " << i;
        }
    }
}

TEST(RayMeshIntersectorTest, CubeCrossingsAreItsFacesSortedAndInTheWindow)
{
    const RayMeshIntersector cube(cubeMesh(kLow, kHigh));
    // A direction of length != 1: t counts multiples of it. x = -1 at t = 1.5 (y 0.6, z 1.55),
    // x = 3 at t = 3.5 (y 1.0, z 2.15): both inside their faces, off the diagonals.
    const glm::dvec3 origin{-4.0, 0.3, 1.1};
    const glm::dvec3 direction{2.0, 0.2, 0.3};
    const std::vector<double> all = crossings(cube, origin, direction);
    ASSERT_EQ(all.size(), 2u);
    EXPECT_NEAR(all[0], 1.5, 1e-12);
    EXPECT_NEAR(all[1], 3.5, 1e-12);
    // The window [tMin, tMax] keeps only the crossings inside it.
    EXPECT_EQ(crossings(cube, origin, direction, 0.0, 100.0).size(), 2u);
    const std::vector<double> late = crossings(cube, origin, direction, 2.0, 100.0);
    ASSERT_EQ(late.size(), 1u);
    EXPECT_NEAR(late[0], 3.5, 1e-12);
    const std::vector<double> early = crossings(cube, origin, direction, -100.0, 2.0);
    ASSERT_EQ(early.size(), 1u);
    EXPECT_NEAR(early[0], 1.5, 1e-12);
    EXPECT_TRUE(crossings(cube, origin, direction, 0.0, 1.4).empty());
    EXPECT_TRUE(crossings(cube, origin, direction, 1.6, 3.4).empty());
    EXPECT_TRUE(crossings(cube, origin, direction, 3.6, 100.0).empty());
    // Reversed, from the other side: still ascending.
    const std::vector<double> back = crossings(cube, origin + 5.0 * direction, -direction);
    ASSERT_EQ(back.size(), 2u);
    EXPECT_NEAR(back[0], 1.5, 1e-12);
    EXPECT_NEAR(back[1], 3.5, 1e-12);
    // From inside: one crossing behind the origin, one ahead; none ahead of it with tMin 0
    // behind.
    const glm::dvec3 inside = origin + 2.5 * direction;
    const std::vector<double> around = crossings(cube, inside, direction);
    ASSERT_EQ(around.size(), 2u);
    EXPECT_NEAR(around[0], -1.0, 1e-12);
    EXPECT_NEAR(around[1], 1.0, 1e-12);
    const std::vector<double> ahead = crossings(cube, inside, direction, 0.0, kInfinity);
    ASSERT_EQ(ahead.size(), 1u);
    EXPECT_NEAR(ahead[0], 1.0, 1e-12);
    // A ray that passes the cube by.
    EXPECT_TRUE(crossings(cube, {-4.0, 2.5, 1.0}, {1.0, 0.0, 0.0}).empty());
}

TEST(RayMeshIntersectorTest, CubeHitsHaveTheFacesOutwardUnitNormals)
{
    const io::Mesh mesh = cubeMesh(kLow, kHigh);
    const RayMeshIntersector outward(mesh);
    const RayMeshIntersector inward(cubeMesh(kLow, kHigh, false));
    std::mt19937 random(3);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<RayMeshIntersector::Hit> hits{{-1.0, {}, 99}};
    for (int sample = 0; sample < 300; ++sample) {
        const glm::dvec3 target =
            kLow + glm::dvec3(unit(random), unit(random), unit(random)) * (kHigh - kLow);
        const glm::dvec3 direction =
            glm::normalize(glm::dvec3(unit(random), unit(random), unit(random)) - 0.5);
        const glm::dvec3 origin = target - 20.0 * direction;
        outward.intersectWithNormals(origin, direction, -kInfinity, kInfinity, hits);
        ASSERT_EQ(hits.size(), 2u) << "sample " << sample;
        EXPECT_LT(hits[0].t, hits[1].t);
        for (int h = 0; h < 2; ++h) {
            const RayMeshIntersector::Hit& hit = hits[h];
            const glm::dvec3 point = origin + hit.t * direction;
            // The face the point is on: the axis where it is on the box's bound.
            glm::dvec3 expected(0.0);
            for (int axis = 0; axis < 3; ++axis) {
                if (std::abs(point[axis] - kLow[axis]) < 1e-9) expected[axis] = -1.0;
                if (std::abs(point[axis] - kHigh[axis]) < 1e-9) expected[axis] = 1.0;
            }
            ASSERT_NEAR(glm::length(expected), 1.0, 1e-12) << "sample " << sample; // not on an edge
            EXPECT_NEAR(glm::length(hit.normal), 1.0, 1e-12);
            EXPECT_NEAR(glm::distance(hit.normal, expected), 0.0, 1e-12) << "sample " << sample;
            // Into the solid at the first crossing, out of it at the second.
            EXPECT_EQ(glm::dot(hit.normal, direction) < 0.0, h == 0);
            // The triangle reported is one of that face.
            ASSERT_LT(hit.triangle, mesh.triangles.size());
            glm::dvec3 corners[3];
            outward.corners(hit.triangle, corners);
            for (const glm::dvec3& corner : corners)
                EXPECT_NEAR(glm::dot(corner - point, expected), 0.0, 1e-9);
        }
        // The same cube wound the other way: the same crossings (no culling), normals inward.
        std::vector<RayMeshIntersector::Hit> flipped;
        inward.intersectWithNormals(origin, direction, -kInfinity, kInfinity, flipped);
        ASSERT_EQ(flipped.size(), 2u);
        for (int h = 0; h < 2; ++h) {
            EXPECT_NEAR(flipped[h].t, hits[h].t, 1e-12);
            EXPECT_NEAR(glm::distance(flipped[h].normal, -hits[h].normal), 0.0, 1e-12);
        }
    }
}

TEST(RayMeshIntersectorTest, SphereCrossingsAreTheSpheresWithinTheTessellation)
{
    const segmentation::Shape shape = segmentation::Shape::parse("sphere:1,2,3,4");
    const int segments = 96;
    const RayMeshIntersector sphere(shape.mesh(segments));
    const glm::dvec3 centre{1.0, 2.0, 3.0};
    const double radius = 4.0;
    // The UV sphere's vertices are on the sphere and no facet spans more than one step of
    // 2 pi / segments, so every facet is inside the sphere by at most r (1 - cos(step)). Along a
    // ray that passes the centre at <= 0.6 r, the surface meets it at more than cos = 0.8 (the
    // facet turned by under a step more): the crossing moves by at most deviation / 0.7.
    const double step = 2.0 * std::numbers::pi / segments;
    const double deviation = radius * (1.0 - std::cos(step));
    const double tolerance = deviation / 0.7;
    const double rounding = 1e-5; // vertices are stored in float
    std::mt19937 random(17);
    std::normal_distribution<double> gauss;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<RayMeshIntersector::Hit> hits;
    for (int sample = 0; sample < 500; ++sample) {
        const glm::dvec3 direction =
            glm::normalize(glm::dvec3(gauss(random), gauss(random), gauss(random)));
        const glm::dvec3 other{gauss(random), gauss(random), gauss(random)};
        const glm::dvec3 side = glm::normalize(glm::cross(direction, other));
        const double impact = 0.6 * radius * std::sqrt(unit(random));
        const glm::dvec3 origin = centre + impact * side - (10.0 + 3.0 * unit(random)) * direction;
        const auto exact = volclip::test::sphereInterval(origin, direction, centre, radius);
        ASSERT_TRUE(exact);
        sphere.intersectWithNormals(origin, direction, -kInfinity, kInfinity, hits);
        ASSERT_EQ(hits.size(), 2u) << "sample " << sample;
        // Inside the sphere, by no more than the tessellation allows.
        EXPECT_GE(hits[0].t, exact->near - rounding) << "sample " << sample;
        EXPECT_LE(hits[0].t, exact->near + tolerance) << "sample " << sample;
        EXPECT_LE(hits[1].t, exact->far + rounding) << "sample " << sample;
        EXPECT_GE(hits[1].t, exact->far - tolerance) << "sample " << sample;
        for (const RayMeshIntersector::Hit& hit : hits) {
            const glm::dvec3 radial = glm::normalize(origin + hit.t * direction - centre);
            EXPECT_NEAR(glm::length(hit.normal), 1.0, 1e-12);
            EXPECT_GT(glm::dot(hit.normal, radial), std::cos(step)) << "sample " << sample;
        }
        // A parallel ray that passes outside the sphere crosses nothing.
        EXPECT_TRUE(crossings(sphere, centre + (radius + 0.05) * side - 10.0 * direction, direction)
                        .empty());
    }
}

TEST(RayMeshIntersectorTest, SphereContainsThePointsWellInsideIt)
{
    const segmentation::Shape shape = segmentation::Shape::parse("sphere:1,2,3,4");
    const RayMeshIntersector sphere(shape.mesh(64));
    const glm::dvec3 centre{1.0, 2.0, 3.0};
    const double deviation = 4.0 * (1.0 - std::cos(2.0 * std::numbers::pi / 64));
    std::mt19937 random(23);
    std::uniform_real_distribution<double> coordinate(-6.0, 6.0);
    int in = 0, out = 0;
    for (int sample = 0; sample < 3000; ++sample) {
        const glm::dvec3 p =
            centre + glm::dvec3(coordinate(random), coordinate(random), coordinate(random));
        const double r = glm::distance(p, centre);
        if (r < 4.0 - deviation - 1e-4) {
            ASSERT_TRUE(sphere.contains(p)) << p.x << " " << p.y << " " << p.z;
            ++in;
        } else if (r > 4.0 + 1e-4) {
            ASSERT_FALSE(sphere.contains(p)) << p.x << " " << p.y << " " << p.z;
            ++out;
        }
    }
    EXPECT_GT(in, 300);
    EXPECT_GT(out, 300);
    EXPECT_TRUE(sphere.contains(centre));
}

TEST(RayMeshIntersectorTest, TorusHasFourSortedCrossingsAcrossItsHole)
{
    const Torus torus;
    const RayMeshIntersector ring(torus.mesh());
    // Along x, just off the torus's plane of symmetry and its centre line: where
    // (sqrt(x^2 + y0^2) - R)^2 + z0^2 = r^2, x = +-sqrt((R +- sqrt(r^2 - z0^2))^2 - y0^2).
    const double y0 = 0.013, z0 = 0.021;
    const double h = std::sqrt(torus.minor * torus.minor - z0 * z0);
    const double outer = std::sqrt((torus.major + h) * (torus.major + h) - y0 * y0);
    const double inner = std::sqrt((torus.major - h) * (torus.major - h) - y0 * y0);
    const glm::dvec3 origin = torus.centre + glm::dvec3(-10.0, y0, z0);
    const std::vector<double> t = crossings(ring, origin, {1.0, 0.0, 0.0});
    ASSERT_EQ(t.size(), 4u);
    EXPECT_TRUE(std::is_sorted(t.begin(), t.end()));
    // The ray meets the tube nearly square on: the facets are off by at most the deviation.
    const double tolerance = 2.0 * torus.deviation();
    EXPECT_NEAR(t[0], 10.0 - outer, tolerance);
    EXPECT_NEAR(t[1], 10.0 - inner, tolerance);
    EXPECT_NEAR(t[2], 10.0 + inner, tolerance);
    EXPECT_NEAR(t[3], 10.0 + outer, tolerance);
    // Only the two of the far half with tMin in the hole.
    const std::vector<double> far = crossings(ring, origin, {1.0, 0.0, 0.0}, 10.0, kInfinity);
    ASSERT_EQ(far.size(), 2u);
    EXPECT_NEAR(far[0], 10.0 + inner, tolerance);
    // Along z through the tube: two crossings at z = +-r; through the hole: none.
    const std::vector<double> through =
        crossings(ring, torus.centre + glm::dvec3(torus.major, 0.0, -5.0), {0.0, 0.0, 1.0});
    ASSERT_EQ(through.size(), 2u);
    EXPECT_NEAR(through[0], 5.0 - torus.minor, tolerance);
    EXPECT_NEAR(through[1], 5.0 + torus.minor, tolerance);
    EXPECT_TRUE(
        crossings(ring, torus.centre + glm::dvec3(0.0, 0.0, -5.0), {0.0, 0.0, 1.0}).empty());
}

TEST(RayMeshIntersectorTest, TorusContainsItsTubeButNotItsHole)
{
    const Torus torus;
    const RayMeshIntersector ring(torus.mesh());
    const glm::dvec3 c = torus.centre;
    const auto atAngle = [&](double degrees, double radial, double height) {
        const double a = degrees * std::numbers::pi / 180.0;
        return c + glm::dvec3(radial * std::cos(a), radial * std::sin(a), height);
    };
    EXPECT_FALSE(ring.contains(c)) << "the hole's centre";
    EXPECT_FALSE(ring.contains(atAngle(30.0, 1.5, 0.0))) << "in the hole, 1.5 from the axis";
    EXPECT_TRUE(ring.contains(atAngle(0.0, 3.0, 0.0))) << "on the tube's centre circle";
    EXPECT_TRUE(ring.contains(atAngle(100.0, 3.0, 0.0)));
    EXPECT_TRUE(ring.contains(atAngle(215.0, 3.0, 0.9))) << "near the top of the tube";
    EXPECT_TRUE(ring.contains(atAngle(290.0, 2.1, 0.0))) << "near the inner rim";
    EXPECT_TRUE(ring.contains(atAngle(45.0, 3.9, 0.0))) << "near the outer rim";
    EXPECT_FALSE(ring.contains(atAngle(215.0, 3.0, 1.1))) << "above the tube";
    EXPECT_FALSE(ring.contains(atAngle(290.0, 1.9, 0.0))) << "inside the inner rim";
    EXPECT_FALSE(ring.contains(atAngle(45.0, 4.1, 0.0))) << "outside the outer rim";
    EXPECT_FALSE(ring.contains(c + glm::dvec3(20.0, -3.0, 0.0)));
}

TEST(RayMeshIntersectorTest, NestedCubesHaveFourCrossingsAndAHollowInside)
{
    // A shell: the outer cube outward, a cube inside it wound inward (the cavity's surface).
    io::Mesh shell = cubeMesh(kLow, kHigh);
    append(shell, cubeMesh({0.0, -1.0, 1.0}, {2.0, 1.0, 3.0}, false));
    const RayMeshIntersector intersector(shell);
    const std::vector<double> t = crossings(intersector, {-5.0, 0.25, 1.75}, {0.5, 0.0, 0.0});
    ASSERT_EQ(t.size(), 4u);
    // x = -1, 0, 2, 3 at t = (x + 5) / 0.5.
    EXPECT_NEAR(t[0], 8.0, 1e-12);
    EXPECT_NEAR(t[1], 10.0, 1e-12);
    EXPECT_NEAR(t[2], 14.0, 1e-12);
    EXPECT_NEAR(t[3], 16.0, 1e-12);
    std::vector<RayMeshIntersector::Hit> hits;
    intersector.intersectWithNormals({-5.0, 0.25, 1.75}, {1.0, 0.0, 0.0}, -kInfinity, kInfinity,
                                     hits);
    ASSERT_EQ(hits.size(), 4u);
    // Normals point out of the solid shell: against the ray where it enters solid, along it
    // where it leaves.
    EXPECT_NEAR(hits[0].normal.x, -1.0, 1e-12);
    EXPECT_NEAR(hits[1].normal.x, 1.0, 1e-12);
    EXPECT_NEAR(hits[2].normal.x, -1.0, 1e-12);
    EXPECT_NEAR(hits[3].normal.x, 1.0, 1e-12);
    EXPECT_TRUE(intersector.contains({-0.5, 0.1, 2.2})) << "in the shell";
    EXPECT_TRUE(intersector.contains({2.5, 1.5, 0.5})) << "in the shell";
    EXPECT_FALSE(intersector.contains({1.0, 0.1, 2.2})) << "in the cavity";
    EXPECT_FALSE(intersector.contains({4.0, 0.1, 2.2})) << "outside";
}

// Rays that meet the cube at an edge or a vertex shared by several triangles and go on through
// its inside: each crosses the surface exactly twice, once in and once out. A crossing counted
// twice (by both triangles of a shared edge) flips the reference renderer's parity and shows
// the inside as outside, or the other way, for the rest of the ray.
TEST(RayMeshIntersectorTest, RayThroughTheDiagonalOfAFaceCrossesItOnce)
{
    const RayMeshIntersector cube(cubeMesh(kLow, kHigh));
    // Through the centres of the faces x = -1 and x = 3, where both diagonals of a face meet
    // (this cube's diagonal is the edge its two triangles share).
    const std::vector<double> straight = crossings(cube, {-3.0, 0.0, 2.0}, {1.0, 0.0, 0.0});
    EXPECT_EQ(straight.size() % 2, 0u);
    ASSERT_EQ(straight.size(), 2u) << "t: " << testing::PrintToString(straight);
    EXPECT_DOUBLE_EQ(straight[0], 2.0);
    EXPECT_DOUBLE_EQ(straight[1], 6.0);
    // In through the centre of face x = -1 (on its diagonal), out through face x = 3 at
    // (y 1, z 2.5), off its diagonal z = y + 2.
    const std::vector<double> oblique = crossings(cube, {-2.0, -0.25, 1.875}, {1.0, 0.25, 0.125});
    EXPECT_EQ(oblique.size() % 2, 0u) << "t: " << testing::PrintToString(oblique);
    ASSERT_EQ(oblique.size(), 2u) << "t: " << testing::PrintToString(oblique);
    EXPECT_DOUBLE_EQ(oblique[0], 1.0);
    EXPECT_DOUBLE_EQ(oblique[1], 5.0);
}

TEST(RayMeshIntersectorTest, RayInThroughAnEdgeOfTheCubeCrossesTwice)
{
    const RayMeshIntersector cube(cubeMesh(kLow, kHigh));
    // In through the edge x = -1, z = 0 at y = 0.625 (t = 1), out through face x = 3 at
    // (y 1.125, z 3), an inner point of that face off its diagonal.
    const std::vector<double> t = crossings(cube, {-2.0, 0.5, -0.75}, {1.0, 0.125, 0.75});
    EXPECT_EQ(t.size() % 2, 0u) << "t: " << testing::PrintToString(t);
    ASSERT_EQ(t.size(), 2u) << "t: " << testing::PrintToString(t);
    EXPECT_DOUBLE_EQ(t[0], 1.0);
    EXPECT_DOUBLE_EQ(t[1], 5.0);
}

TEST(RayMeshIntersectorTest, RayInThroughAVertexOfTheCubeCrossesTwice)
{
    const RayMeshIntersector cube(cubeMesh(kLow, kHigh));
    // In through the corner (-1, -2, 0), where all three faces' diagonals end (six triangles
    // meet), out through face x = 3 at (y 1, z 2).
    const std::vector<double> t = crossings(cube, {-2.0, -2.75, -0.5}, {1.0, 0.75, 0.5});
    EXPECT_EQ(t.size() % 2, 0u) << "t: " << testing::PrintToString(t);
    ASSERT_EQ(t.size(), 2u) << "t: " << testing::PrintToString(t);
    EXPECT_DOUBLE_EQ(t[0], 1.0);
    EXPECT_DOUBLE_EQ(t[1], 5.0);
    // In through the corner (3, -2, 0), where one diagonal ends (four triangles meet), out
    // through face y = 2 at (x 1, z 1), off its diagonal x = z - 1.
    const std::vector<double> u = crossings(cube, {3.5, -3.0, -0.25}, {-0.5, 1.0, 0.25});
    EXPECT_EQ(u.size() % 2, 0u) << "t: " << testing::PrintToString(u);
    ASSERT_EQ(u.size(), 2u) << "t: " << testing::PrintToString(u);
    EXPECT_DOUBLE_EQ(u[0], 1.0);
    EXPECT_DOUBLE_EQ(u[1], 5.0);
}

TEST(RayMeshIntersectorTest, RaysThatOnlyTouchTheCubeCrossItAnEvenNumberOfTimes)
{
    // Touching is not crossing: whatever a ray that stays outside reports, its parity must not
    // change, or everything behind it would be taken as inside.
    const RayMeshIntersector cube(cubeMesh(kLow, kHigh));
    // Over the edge x = -1, z = 4 from outside to outside.
    const std::vector<double> edge = crossings(cube, {-2.0, 0.25, 3.0}, {1.0, 0.25, 1.0});
    EXPECT_EQ(edge.size() % 2, 0u) << "t: " << testing::PrintToString(edge);
    // Through the corner (-1, 2, 4) only: before it x < -1, after it y > 2.
    const std::vector<double> vertex = crossings(cube, {-2.0, 1.0, 5.0}, {1.0, 1.0, -1.0});
    EXPECT_EQ(vertex.size() % 2, 0u) << "t: " << testing::PrintToString(vertex);
    // Along the top face z = 4, in its plane.
    const std::vector<double> along = crossings(cube, {-2.0, 0.5, 4.0}, {1.0, 0.0, 0.0});
    EXPECT_EQ(along.size() % 2, 0u) << "t: " << testing::PrintToString(along);
}

TEST(RayMeshIntersectorTest, RaysOfAnAxisAlignedViewCrossABoxShapeTwice)
{
    // What the reference renderer asks for with `--clip-shape box:...` centred in a cubic grid
    // seen from the front: each pixel's ray in object space, from RayGeometry as the renderer
    // takes it. The box's faces are split along their diagonals and the view is symmetric, so
    // many rays meet a diagonal (or an edge) exactly; each must still cross the box twice or
    // not at all, with two different crossings, or the parity behind it is wrong.
    io::Grid grid;
    grid.dims = glm::ivec3(33);
    const RayMeshIntersector box(segmentation::Shape::parse("box:6,6,6,26,26,26").mesh());
    const OrbitCamera camera = OrbitCamera::framing(grid);
    const RayGeometry geometry = RayGeometry::make(grid, camera, {33, 33});
    int hitting = 0, wrong = 0;
    std::string first;
    std::vector<double> t;
    for (int y = 0; y < 33; ++y)
        for (int x = 0; x < 33; ++x) {
            const VoxelRay ray = geometry.ray(x, y);
            const glm::dvec3 origin(grid.worldFromVoxel *
                                    glm::dvec4(glm::dvec3(ray.originVoxel), 1.0));
            const glm::dvec3 direction =
                glm::dmat3(grid.worldFromVoxel) * glm::dvec3(ray.directionVoxel);
            box.intersect(origin, direction, -kInfinity, kInfinity, t);
            hitting += !t.empty();
            const bool ok = t.empty() || (t.size() == 2 && t[0] < t[1]);
            if (!ok && wrong++ == 0)
                first = "pixel " + std::to_string(x) + ", " + std::to_string(y) + ": " +
                        testing::PrintToString(t);
        }
    EXPECT_GT(hitting, 100);
    EXPECT_EQ(wrong, 0) << "first: " << first;
}

TEST(RayMeshIntersectorTest, AxisAlignedRaysThroughThePolesOfASphereCrossItTwice)
{
    // A sphere mesh has its poles and the seams of its rings on the planes through its centre,
    // and the boxes of the search tree have faces there: a ray along an axis through the centre
    // lies in those planes. Each such ray must still cross the sphere exactly twice, at the
    // sphere's surface (the poles are vertices of the mesh).
    const glm::dvec3 centre{8.0, -4.0, 10.0};
    const double radius = 12.0;
    for (const int segments : {16, 48, 96}) {
        const RayMeshIntersector sphere(
            segmentation::Shape::parse("sphere:8,-4,10,12").mesh(segments));
        for (int axis = 0; axis < 3; ++axis)
            for (const double sign : {1.0, -1.0}) {
                glm::dvec3 direction(0.0);
                direction[axis] = sign;
                const std::vector<double> t =
                    crossings(sphere, centre - 30.0 * direction, direction);
                ASSERT_EQ(t.size(), 2u) << segments << " segments, axis " << axis << ", sign "
                                        << sign << ": " << testing::PrintToString(t);
                // The surface is within the tessellation's chord error of the sphere.
                EXPECT_NEAR(t[0], 30.0 - radius, 0.2) << segments;
                EXPECT_NEAR(t[1], 30.0 + radius, 0.2) << segments;
            }
    }
}

TEST(RayMeshIntersectorTest, RaysOfAnOddSizedFrontViewCrossACentredSphereWhereTheSphereIs)
{
    // The reference renderer's rays for a sphere centred in a cubic grid, seen from the front
    // at an odd size: the central column's rays lie in the sphere's meridian plane. A ray that
    // meets a slightly smaller sphere must cross the mesh twice; one that misses the sphere
    // (the mesh lies inside it) not at all.
    io::Grid grid;
    grid.dims = glm::ivec3(33);
    const glm::dvec3 centre(16.0);
    const double radius = 10.0;
    const RayMeshIntersector sphere(segmentation::Shape::parse("sphere:16,16,16,10").mesh(48));
    // A mesh of 48 segments lies within r (1 - cos(pi / 24)) = 0.09 mm inside the sphere.
    const double inset = 0.1;
    const OrbitCamera camera = OrbitCamera::framing(grid);
    const RayGeometry geometry = RayGeometry::make(grid, camera, {65, 49});
    int inside = 0, wrong = 0;
    std::string first;
    std::vector<double> t;
    for (int y = 0; y < 49; ++y)
        for (int x = 0; x < 65; ++x) {
            const VoxelRay ray = geometry.ray(x, y);
            const glm::dvec3 origin(grid.worldFromVoxel *
                                    glm::dvec4(glm::dvec3(ray.originVoxel), 1.0));
            const glm::dvec3 direction =
                glm::normalize(glm::dmat3(grid.worldFromVoxel) * glm::dvec3(ray.directionVoxel));
            sphere.intersect(origin, direction, -kInfinity, kInfinity, t);
            const bool meetsInner =
                test::sphereInterval(origin, direction, centre, radius - inset).has_value();
            const bool meetsOuter =
                test::sphereInterval(origin, direction, centre, radius).has_value();
            inside += meetsInner;
            const bool ok = meetsInner    ? (t.size() == 2 && t[0] < t[1])
                            : !meetsOuter ? t.empty()
                                          : t.size() % 2 == 0;
            if (!ok && wrong++ == 0)
                first = "pixel " + std::to_string(x) + ", " + std::to_string(y) + ": " +
                        testing::PrintToString(t);
        }
    EXPECT_GT(inside, 200); // measured 221 rays that must cross
    EXPECT_EQ(wrong, 0) << "first: " << first;
}
