// Meshes with per-part colours: what each format stores, and that the readers still read them.

#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/Mesh.h"

#include <gtest/gtest.h>

namespace volclip::test {
namespace {

namespace fs = std::filesystem;

/// A tetrahedron whose first two faces are part 0 (red) and the other two part 1 (blue).
io::Mesh colouredTetrahedron()
{
    io::Mesh mesh;
    mesh.positions = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
    mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    mesh.parts = {{"left hippocampus", {255, 0, 0}}, {"right", {0, 0, 255}}};
    mesh.trianglePart = {0, 0, 1, 1};
    mesh.vertexColours = {{255, 0, 0}, {255, 0, 0}, {0, 0, 255}, {0, 0, 255}};
    return mesh;
}

void expectSameGeometry(const io::Mesh& back, const io::Mesh& mesh)
{
    ASSERT_EQ(back.positions.size(), mesh.positions.size());
    ASSERT_EQ(back.triangles.size(), mesh.triangles.size());
    for (std::size_t v = 0; v < mesh.positions.size(); ++v)
        EXPECT_EQ(back.positions[v], mesh.positions[v]);
}

std::string textOf(const fs::path& path)
{
    const Bytes bytes = readBytes(path);
    return std::string(bytes.begin(), bytes.end());
}

TEST(MeshColourTest, PlyHasVertexAndFaceColoursAndReadsBack)
{
    const auto dir = scratchDir("MeshColourPly");
    const io::Mesh mesh = colouredTetrahedron();
    io::writeMesh(mesh, dir / "t.ply");
    const std::string text = textOf(dir / "t.ply");
    const std::size_t end = text.find("end_header\n");
    ASSERT_NE(end, std::string::npos);
    const std::string header = text.substr(0, end);
    EXPECT_NE(header.find("element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                          "property uchar red\nproperty uchar green\nproperty uchar blue\n"),
              std::string::npos)
        << header;
    const std::size_t data = end + 11;
    // Vertex 2: 12 bytes of position, then its colour (blue).
    EXPECT_EQ(std::uint8_t(text[data + 2 * 15 + 12]), 0);
    EXPECT_EQ(std::uint8_t(text[data + 2 * 15 + 14]), 255);
    // Faces (count byte, 3 ints, 3 colour bytes): the first red, the last blue.
    const std::size_t faces = data + 4 * 15;
    EXPECT_EQ(std::uint8_t(text[faces + 13]), 255);
    EXPECT_EQ(std::uint8_t(text[faces + 3 * 16 + 13]), 0);
    EXPECT_EQ(std::uint8_t(text[faces + 3 * 16 + 15]), 255);
    const io::Mesh back = io::readMesh(dir / "t.ply");
    expectSameGeometry(back, mesh);
    EXPECT_EQ(back.triangles[3], mesh.triangles[3]);
}

TEST(MeshColourTest, StlStoresVisCamFacetColoursAndReadsBack)
{
    const auto dir = scratchDir("MeshColourStl");
    const io::Mesh mesh = colouredTetrahedron();
    io::writeMesh(mesh, dir / "t.stl");
    const Bytes bytes = readBytes(dir / "t.stl");
    ASSERT_EQ(bytes.size(), 84u + 4u * 50u);
    const auto attribute = [&](std::size_t facet) {
        const std::size_t at = 84 + 50 * facet + 48;
        return std::uint16_t(bytes[at] | (bytes[at + 1] << 8));
    };
    EXPECT_EQ(attribute(0), 0x8000 | (31 << 10)); // valid, red
    EXPECT_EQ(attribute(3), 0x8000 | 31);         // valid, blue
    const io::Mesh back = io::readMesh(dir / "t.stl");
    EXPECT_EQ(back.triangles.size(), 4u);
}

TEST(MeshColourTest, ObjWritesAMaterialPerPartBesideItAndReadsBack)
{
    const auto dir = scratchDir("MeshColourObj");
    const io::Mesh mesh = colouredTetrahedron();
    io::writeMesh(mesh, dir / "t.obj");
    const std::string obj = textOf(dir / "t.obj");
    const std::string mtl = textOf(dir / "t.mtl");
    EXPECT_NE(obj.find("mtllib t.mtl\n"), std::string::npos);
    EXPECT_NE(obj.find("usemtl left_hippocampus\nf 1 3 2\nf 1 2 4\n"), std::string::npos) << obj;
    EXPECT_NE(obj.find("usemtl right\n"), std::string::npos);
    EXPECT_NE(mtl.find("newmtl left_hippocampus\nKa 0 0 0\nKd 1 0 0\n"), std::string::npos) << mtl;
    EXPECT_NE(mtl.find("newmtl right\nKa 0 0 0\nKd 0 0 1\n"), std::string::npos) << mtl;
    expectSameGeometry(io::readMesh(dir / "t.obj"), mesh);
}

TEST(MeshColourTest, OffBecomesCoffAndReadsBack)
{
    const auto dir = scratchDir("MeshColourOff");
    const io::Mesh mesh = colouredTetrahedron();
    io::writeMesh(mesh, dir / "t.off");
    const std::string text = textOf(dir / "t.off");
    EXPECT_EQ(text.rfind("COFF\n4 4 0\n0 0 0 255 0 0 255\n", 0), 0u) << text;
    expectSameGeometry(io::readMesh(dir / "t.off"), mesh);
}

TEST(MeshColourTest, UnwritableObjLeavesNeitherFile)
{
    io::Mesh mesh = colouredTetrahedron();
    expectError([&] { io::writeMesh(mesh, "/proc/volclip-t.obj"); }, "/proc/volclip-t",
                "cannot write");
    EXPECT_FALSE(fs::exists("/proc/volclip-t.mtl"));
    EXPECT_FALSE(fs::exists("/proc/volclip-t.obj"));
}

} // namespace
} // namespace volclip::test
