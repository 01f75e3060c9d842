#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Surface.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>

namespace volclip::test {
namespace {

namespace fs = std::filesystem;
using segmentation::checkMesh;
using segmentation::MeshReport;

/// The unit corner tetrahedron, triangles counter-clockwise seen from outside.
io::Mesh cornerTetrahedron()
{
    io::Mesh mesh;
    mesh.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    return mesh;
}

/// An axis-aligned box, outward.
io::Mesh box(glm::vec3 min, glm::vec3 max)
{
    io::Mesh mesh;
    for (int corner = 0; corner < 8; ++corner)
        mesh.positions.push_back(
            {corner & 1 ? max.x : min.x, corner & 2 ? max.y : min.y, corner & 4 ? max.z : min.z});
    // Two triangles per face; corner bit 1 is x, 2 is y, 4 is z.
    mesh.triangles = {{0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}, {0, 1, 5}, {0, 5, 4},
                      {2, 6, 7}, {2, 7, 3}, {0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5}};
    return mesh;
}

void append(io::Mesh& to, const io::Mesh& from)
{
    const auto offset = unsigned(to.positions.size());
    to.positions.insert(to.positions.end(), from.positions.begin(), from.positions.end());
    for (const glm::uvec3& t : from.triangles) to.triangles.push_back(t + offset);
}

void reverse(io::Mesh& mesh)
{
    for (glm::uvec3& t : mesh.triangles) std::swap(t.y, t.z);
}

/// Two tetrahedra touching at their tips: closed, but the tip is not a 2-manifold point.
io::Mesh bowTie()
{
    io::Mesh mesh = cornerTetrahedron();
    io::Mesh mirrored = cornerTetrahedron();
    for (glm::vec3& p : mirrored.positions) p = -p;
    // Point reflection turns the triangles inside out; turn them back.
    reverse(mirrored);
    append(mesh, mirrored);
    // Share the tip: the second tetrahedron's vertex 0 becomes the first one's.
    for (glm::uvec3& t : mesh.triangles)
        for (int i = 0; i < 3; ++i)
            if (t[i] == 4) t[i] = 0;
    return mesh;
}

void expectError(const std::function<void()>& action, const std::string& part1,
                 const std::string& part2 = {})
{
    try {
        action();
        ADD_FAILURE() << "no error; expected one mentioning " << part1;
    } catch (const Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(part1), std::string::npos) << message;
        EXPECT_NE(message.find(part2), std::string::npos) << message;
    }
}

void writeFile(const fs::path& path, const std::string& bytes)
{
    std::ofstream file(path, std::ios::binary);
    file << bytes;
    ASSERT_TRUE(file.good()) << path;
}

TEST(MeshTest, TetrahedronIsClosedManifoldOutward)
{
    const MeshReport report = checkMesh(cornerTetrahedron());
    EXPECT_EQ(report.vertices, 4u);
    EXPECT_EQ(report.triangles, 4u);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_EQ(report.components, 1);
    EXPECT_NEAR(report.volumeMm3, 1.0 / 6.0, 1e-12);
    EXPECT_NO_THROW(segmentation::requireClosedManifold(cornerTetrahedron(), "tetrahedron"));
}

TEST(MeshTest, ReversedTetrahedronIsInward)
{
    io::Mesh mesh = cornerTetrahedron();
    reverse(mesh);
    const MeshReport report = checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_FALSE(report.outward);
    EXPECT_NEAR(report.volumeMm3, 1.0 / 6.0, 1e-12);
}

TEST(MeshTest, TetrahedronWithoutATriangleIsOpen)
{
    io::Mesh mesh = cornerTetrahedron();
    mesh.triangles.pop_back();
    const MeshReport report = checkMesh(mesh);
    EXPECT_FALSE(report.closed);
    // A disc with a boundary is still a 2-manifold (with boundary).
    EXPECT_TRUE(report.manifold);
    expectError([&] { segmentation::requireClosedManifold(mesh, "open tet"); }, "open tet",
                "not closed (3 boundary edges)");
}

TEST(MeshTest, TetrahedraSharingAVertexAreNotManifold)
{
    const io::Mesh mesh = bowTie();
    const MeshReport report = checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_FALSE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_EQ(report.components, 1);
    EXPECT_NEAR(report.volumeMm3, 2.0 / 6.0, 1e-12);
    expectError([&] { segmentation::requireClosedManifold(mesh, "bow tie"); }, "bow tie",
                "not 2-manifold");
}

TEST(MeshTest, EdgeWithThreeTrianglesIsNotManifold)
{
    io::Mesh mesh;
    mesh.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, -1, 0}};
    mesh.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
    const MeshReport report = checkMesh(mesh);
    EXPECT_FALSE(report.closed);
    EXPECT_FALSE(report.manifold);
}

TEST(MeshTest, TwoBoxesAreTwoComponents)
{
    io::Mesh mesh = box({0, 0, 0}, {1, 2, 3});
    append(mesh, box({5, 5, 5}, {7, 7, 7}));
    const MeshReport report = checkMesh(mesh);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    EXPECT_TRUE(report.outward);
    EXPECT_EQ(report.components, 2);
    EXPECT_NEAR(report.volumeMm3, 6.0 + 8.0, 1e-9);
}

TEST(MeshTest, EmptyMeshHasNoTriangles)
{
    const MeshReport report = checkMesh(io::Mesh{});
    EXPECT_FALSE(report.closed);
    EXPECT_FALSE(report.manifold);
    EXPECT_EQ(report.components, 0);
    expectError([] { segmentation::requireClosedManifold(io::Mesh{}, "nothing"); }, "nothing",
                "no triangles");
}

/// A smoothed sphere far from the origin, so that positions carry many significant digits.
io::Mesh testSphere()
{
    segmentation::Mask mask;
    mask.grid.dims = glm::ivec3(24);
    mask.grid.worldFromVoxel[3] = glm::dvec4(-93.25, 117.5, 41.125, 1.0);
    mask.inside.resize(mask.grid.voxelCount());
    for (int k = 0; k < 24; ++k)
        for (int j = 0; j < 24; ++j)
            for (int i = 0; i < 24; ++i)
                mask.inside[mask.grid.index(i, j, k)] =
                    glm::length(glm::dvec3(i, j, k) - 11.7) <= 8.0;
    return segmentation::surfaceFromMask(mask);
}

class MeshRoundTripTest : public testing::TestWithParam<std::string> {};

TEST_P(MeshRoundTripTest, KeepsTrianglesAndPositions)
{
    const io::Mesh mesh = testSphere();
    ASSERT_GT(mesh.triangles.size(), 500u);
    const auto path = scratchDir("MeshRoundTrip" + GetParam()) / ("sphere." + GetParam());
    io::writeMesh(mesh, path);
    const io::Mesh back = io::readMesh(path);

    // The STL reader merges equal positions; a sphere has none, so the counts agree for all.
    EXPECT_EQ(back.positions.size(), mesh.positions.size());
    ASSERT_EQ(back.triangles.size(), mesh.triangles.size());
    // STL numbers vertices in the order the triangles meet them: compare corners, not indices.
    float worst = 0.0f;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        for (int i = 0; i < 3; ++i)
            worst = std::max(worst, glm::length(back.positions[back.triangles[t][i]] -
                                                mesh.positions[mesh.triangles[t][i]]));
    EXPECT_LT(worst, 1e-4f);
    const MeshReport expected = checkMesh(mesh);
    const MeshReport actual = checkMesh(back);
    EXPECT_TRUE(actual.closed);
    EXPECT_TRUE(actual.outward);
    EXPECT_NEAR(actual.volumeMm3, expected.volumeMm3, 1e-3 * expected.volumeMm3);
    // Only the file's own name is left in the folder: the temporary has been renamed.
    EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()),
              1);
}

TEST(MeshTest, DecimatingANonManifoldMeshIsAnError)
{
    expectError([] { segmentation::decimateMesh(bowTie(), 0.5); }, "not 2-manifold");
}

INSTANTIATE_TEST_SUITE_P(Formats, MeshRoundTripTest,
                         testing::Values("stl", "obj", "ply", "off", "STL"));

TEST(MeshTest, ReadsAsciiStl)
{
    const auto path = scratchDir("MeshAsciiStl") / "tet.stl";
    const io::Mesh tet = cornerTetrahedron();
    std::string text = "solid tet\n";
    for (const glm::uvec3& t : tet.triangles) {
        text += "  facet normal 0 0 0\n    outer loop\n";
        for (int i = 0; i < 3; ++i) {
            const glm::vec3 p = tet.positions[t[i]];
            text += "      vertex " + std::to_string(p.x) + " " + std::to_string(p.y) + " " +
                    std::to_string(p.z) + "\n";
        }
        text += "    endloop\n  endfacet\n";
    }
    text += "endsolid tet\n";
    writeFile(path, text);
    const io::Mesh back = io::readMesh(path);
    const MeshReport report = checkMesh(back);
    EXPECT_EQ(report.vertices, 4u);
    EXPECT_EQ(report.triangles, 4u);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.outward);
    EXPECT_NEAR(report.volumeMm3, 1.0 / 6.0, 1e-6);
}

TEST(MeshTest, BadFilesAreErrorsNamingTheFile)
{
    const auto dir = scratchDir("MeshBadFiles");
    expectError([&] { io::readMesh(dir / "missing.stl"); }, (dir / "missing.stl").string(),
                "no such file");
    writeFile(dir / "empty.stl", "");
    expectError([&] { io::readMesh(dir / "empty.stl"); }, (dir / "empty.stl").string());
    writeFile(dir / "empty.obj", "");
    expectError([&] { io::readMesh(dir / "empty.obj"); }, (dir / "empty.obj").string(),
                "no triangles");

    std::mt19937 random(7);
    std::string garbage(1000, '\0');
    for (char& c : garbage) c = char(random() & 0xff);
    writeFile(dir / "garbage.stl", garbage);
    expectError([&] { io::readMesh(dir / "garbage.stl"); }, (dir / "garbage.stl").string());
    writeFile(dir / "garbage.off", garbage);
    expectError([&] { io::readMesh(dir / "garbage.off"); }, (dir / "garbage.off").string());

    writeFile(dir / "points.xyz", "0 0 0\n");
    expectError([&] { io::readMesh(dir / "points.xyz"); }, (dir / "points.xyz").string(),
                "unknown mesh format");
    expectError([&] { io::readMesh(dir); }, dir.string());
}

TEST(MeshTest, WriteFailuresLeaveNoFile)
{
    const auto dir = scratchDir("MeshWriteFailures");
    const auto missing = dir / "missing" / "tet.stl";
    expectError([&] { io::writeMesh(cornerTetrahedron(), missing); }, missing.string());
    EXPECT_FALSE(fs::exists(dir / "missing"));
    expectError([&] { io::writeMesh(cornerTetrahedron(), dir / "tet.xyz"); },
                (dir / "tet.xyz").string(), "unknown mesh format");
    expectError([&] { io::writeMesh(io::Mesh{}, dir / "none.ply"); }, (dir / "none.ply").string(),
                "no triangles");
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(MeshTest, NonManifoldMeshIsWrittenWhole)
{
    // OpenMesh's halfedge mesh cannot hold the bow tie's shared tip as one vertex; the writer
    // must still keep every triangle.
    const io::Mesh mesh = bowTie();
    const auto path = scratchDir("MeshBowTie") / "bowtie.ply";
    io::writeMesh(mesh, path);
    const io::Mesh back = io::readMesh(path);
    EXPECT_EQ(back.triangles.size(), 8u);
    EXPECT_NEAR(checkMesh(back).volumeMm3, 2.0 / 6.0, 1e-6);
}

} // namespace
} // namespace volclip::test

namespace volclip::test {

namespace {

using segmentation::countSelfIntersections;
using segmentation::SelfIntersections;

/// An icosphere of `subdivisions` (7: fsaverage's 163 842 vertices and 327 680 triangles),
/// outward.
io::Mesh icosphere(int subdivisions, float radius, glm::vec3 centre = glm::vec3(0.0f))
{
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    std::vector<glm::vec3> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (glm::vec3& p : v) p = glm::normalize(p);
    std::vector<glm::uvec3> faces = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                     {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                     {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                     {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
    for (int s = 0; s < subdivisions; ++s) {
        std::map<std::pair<unsigned, unsigned>, unsigned> middles;
        const auto middle = [&](unsigned a, unsigned b) {
            const auto key = std::minmax(a, b);
            const auto [it, added] = middles.try_emplace(key, unsigned(v.size()));
            if (added) v.push_back(glm::normalize(v[a] + v[b]));
            return it->second;
        };
        std::vector<glm::uvec3> finer;
        for (const glm::uvec3& f : faces) {
            const unsigned ab = middle(f.x, f.y), bc = middle(f.y, f.z), ca = middle(f.z, f.x);
            finer.insert(finer.end(), {{f.x, ab, ca}, {f.y, bc, ab}, {f.z, ca, bc}, {ab, bc, ca}});
        }
        faces.swap(finer);
    }
    io::Mesh mesh;
    for (const glm::vec3& p : v) mesh.positions.push_back(centre + radius * p);
    mesh.triangles = faces;
    return mesh;
}

/// `count` copies of one triangle stacked `step` mm apart along z, each with corners of its own:
/// every pair shares the grid cells, none shares a corner.
io::Mesh stackedTriangles(std::size_t count, float step)
{
    io::Mesh mesh;
    mesh.positions.reserve(3 * count);
    for (std::size_t i = 0; i < count; ++i) {
        const float z = step * float(i);
        mesh.positions.insert(mesh.positions.end(), {{0, 0, z}, {1, 0, z}, {0, 1, z}});
        const auto first = unsigned(3 * i);
        mesh.triangles.push_back({first, first + 1, first + 2});
    }
    return mesh;
}

void expectTooDense(const SelfIntersections& result, const std::string& why)
{
    EXPECT_FALSE(result.checked);
    EXPECT_EQ(result.whyNotChecked.rfind("too dense: ", 0), 0u) << result.whyNotChecked;
    EXPECT_NE(result.whyNotChecked.find(why), std::string::npos) << result.whyNotChecked;
}

} // namespace

TEST(MeshTest, SelfIntersectionsAreCountedAndTouchingNeighboursAreNot)
{
    // A closed box: neighbours share corners, nothing crosses.
    const SelfIntersections closedBox = countSelfIntersections(box({0, 0, 0}, {10, 10, 10}));
    EXPECT_TRUE(closedBox.checked);
    EXPECT_EQ(closedBox.pairs, 0u);
    // Two separate boxes: none either.
    io::Mesh apart = box({0, 0, 0}, {10, 10, 10});
    append(apart, box({20, 0, 0}, {30, 10, 10}));
    EXPECT_EQ(countSelfIntersections(apart).pairs, 0u);
    // Two boxes passing through each other, as one mesh (closed, manifold, and still wrong):
    // the second's faces at x = 5 .. 15 cut the first's face x = 10, and so on.
    io::Mesh crossing = box({0, 0, 0}, {10, 10, 10});
    append(crossing, box({5, 2, 2}, {15, 8, 8}));
    const MeshReport report = checkMesh(crossing);
    EXPECT_TRUE(report.closed);
    EXPECT_TRUE(report.manifold);
    const SelfIntersections crossings = countSelfIntersections(crossing);
    ASSERT_TRUE(crossings.checked);
    // The second box's 8 triangles of its y and z faces cross the first's two x = 10 triangles
    // (each strip of faces meets at least one of them); at least 8 pairs.
    EXPECT_GE(crossings.pairs, 8u);
    EXPECT_LE(crossings.pairs, 12u * 12u);
    // A budget too small for its exact tests: not checked, rather than a partial count.
    segmentation::SelfIntersectionBudget small;
    small.exactTests = 3;
    expectTooDense(countSelfIntersections(crossing, small), "exact test");
    EXPECT_EQ(countSelfIntersections(cornerTetrahedron()).pairs, 0u);
}

TEST(MeshTest, HonestSurfacesAreCountedInFullWithinTheBudget)
{
    // fsaverage's size (163 842 vertices, 327 680 triangles): the default budget checks it all,
    // and a sphere does not cross itself.
    const io::Mesh fsaverage = icosphere(7, 80.0f);
    ASSERT_EQ(fsaverage.triangles.size(), 327680u);
    const SelfIntersections sphere = countSelfIntersections(fsaverage);
    EXPECT_TRUE(sphere.checked) << sphere.whyNotChecked;
    EXPECT_EQ(sphere.pairs, 0u);
    // Two fine spheres through each other: the triangles along the circle where they cross.
    io::Mesh two = icosphere(5, 30.0f);
    append(two, icosphere(5, 30.0f, {20.0f, 5.0f, 3.0f}));
    const SelfIntersections through = countSelfIntersections(two);
    ASSERT_TRUE(through.checked) << through.whyNotChecked;
    // The circle of intersection has a radius of about 26 mm; the 1.2 mm triangles of both
    // spheres along it meet in pairs, each crossing triangle at least once.
    EXPECT_GT(through.pairs, 2u * 100u);
    EXPECT_LT(through.pairs, 10000u);
}

TEST(MeshTest, SelfIntersectionsOfSurfacesTooDenseToCheckAreNotCounted)
{
    // 300 000 triangles of 1 mm stacked 0.00001 mm apart (3 mm in all) share two or three
    // grid cells: tens of billions of pairs, refused by the pair budget before any is tested.
    expectTooDense(countSelfIntersections(stackedTriangles(300000, 1e-5f)), "pairs of triangles");
    // 2 million of them, 0.000001 mm apart.
    expectTooDense(countSelfIntersections(stackedTriangles(2000000, 1e-6f)), "pairs of triangles");
    // 1 million copies of one face (the same three corners): all in the same cells.
    io::Mesh copies;
    copies.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    copies.triangles.assign(1000000, glm::uvec3(0, 1, 2));
    expectTooDense(countSelfIntersections(copies), "pairs of triangles");
    // Tiny triangles scattered through a 10 mm cube make a 1024^3 grid, and one triangle
    // across the cube's diagonal has a box that covers every cell of it.
    io::Mesh scattered;
    std::mt19937 random(7);
    std::uniform_real_distribution<float> place(0.0f, 10.0f);
    for (unsigned i = 0; i < 1000; ++i) {
        const glm::vec3 p(place(random), place(random), place(random));
        scattered.positions.insert(scattered.positions.end(),
                                   {p, p + glm::vec3(1e-3f, 0, 0), p + glm::vec3(0, 1e-3f, 0)});
        scattered.triangles.push_back({3 * i, 3 * i + 1, 3 * i + 2});
    }
    const auto first = unsigned(scattered.positions.size());
    scattered.positions.insert(scattered.positions.end(), {{0, 0, 0}, {10, 10, 0}, {0, 10, 10}});
    scattered.triangles.push_back({first, first + 1, first + 2});
    expectTooDense(countSelfIntersections(scattered), "grid cells");
    // All corners at one point: no grid to speak of, and every pair meets.
    io::Mesh point;
    point.positions.assign(3000, glm::vec3(1.0f));
    for (unsigned i = 0; i < 1000; ++i) point.triangles.push_back({3 * i, 3 * i + 1, 3 * i + 2});
    const SelfIntersections onePoint = countSelfIntersections(point);
    ASSERT_TRUE(onePoint.checked);
    EXPECT_EQ(onePoint.pairs, 1000u * 999u / 2u);
}

} // namespace volclip::test
