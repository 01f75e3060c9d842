#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/Mesh.h"

#include <gtest/gtest.h>

#include <bit>

namespace volclip::test {
namespace {

std::vector<glm::uvec3> triangles(std::initializer_list<glm::uvec3> list)
{
    return list;
}

/// Big-endian bytes of one value.
template <typename T>
Bytes bigEndian(T value)
{
    Bytes bytes = bytesOf(std::vector<T>{value});
    if (std::endian::native == std::endian::little) std::reverse(bytes.begin(), bytes.end());
    return bytes;
}

TEST(MeshFileTest, AsciiPlyKeepsPositionsAndFansPolygons)
{
    const auto path = scratchDir("MeshAsciiPly") / "quad.ply";
    writeText(path, "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info a quad\r\n"
                    "element vertex 5\nproperty float x\nproperty float nx\nproperty float y\n"
                    "property float z\nproperty uchar red\nproperty list uchar float extra\n"
                    "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
                    "element face 4\nproperty list uchar int vertex_indices\nproperty int tag\n"
                    "element material 1\nproperty float shininess\n"
                    "end_header\n"
                    "0 0 0 0 255 0\n1 0 0 0 1 2 0.5 0.25\n1 0 1 0 0 0\n0 0 1 0 0 1 9\n"
                    "-2.5 0 1e-3 7 3 2 2 3\n"
                    "0 1\n"
                    "4 0 1 2 3 17\n3 0 0 4 1\n2 0 4 1\n3 3 2 4 8\n");
    const io::Mesh mesh = io::readMesh(path);
    ASSERT_EQ(mesh.positions.size(), 5u);
    EXPECT_EQ(mesh.positions[1], glm::vec3(1, 0, 0));
    EXPECT_EQ(mesh.positions[2], glm::vec3(1, 1, 0));
    EXPECT_EQ(mesh.positions[4], glm::vec3(-2.5f, 1e-3f, 7));
    // The quad as a fan around its first corner; the faces with a corner twice or two corners
    // are dropped, as OpenMesh drops them; the material after the faces, not in the file, is
    // never read.
    EXPECT_EQ(mesh.triangles, triangles({{0, 1, 2}, {0, 2, 3}, {3, 2, 4}}));
}

TEST(MeshFileTest, BigEndianPlyReadsEveryType)
{
    const auto path = scratchDir("MeshBinaryPly") / "triangle.ply";
    Bytes bytes = textBytes("ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
                            "property double x\nproperty double y\nproperty double z\n"
                            "property short s\nelement face 1\n"
                            "property list ushort uint vertex_index\nend_header\n");
    for (const glm::dvec3& p :
         {glm::dvec3(0.5, 0, 0), glm::dvec3(0, 1.5, 0), glm::dvec3(0, 0, -2)}) {
        for (int i = 0; i < 3; ++i) bytes = concat(bytes, bigEndian(p[i]));
        bytes = concat(bytes, bigEndian(std::int16_t(-7)));
    }
    bytes = concat(bytes, bigEndian(std::uint16_t(3)));
    for (std::uint32_t corner : {2u, 1u, 0u}) bytes = concat(bytes, bigEndian(corner));
    writeBytes(path, bytes);
    const io::Mesh mesh = io::readMesh(path);
    ASSERT_EQ(mesh.positions.size(), 3u);
    EXPECT_EQ(mesh.positions[1], glm::vec3(0, 1.5f, 0));
    EXPECT_EQ(mesh.positions[2], glm::vec3(0, 0, -2));
    EXPECT_EQ(mesh.triangles, triangles({{2, 1, 0}}));
}

TEST(MeshFileTest, ObjKeepsPositionsAndFansPolygons)
{
    const auto path = scratchDir("MeshObj") / "quad.obj";
    writeText(path, "# corners of every form\nmtllib none.mtl\no quad\n"
                    "v 0 0 0\nv 1 0 0 0.5 0.5 0.5\nv 1 1 0\r\nv 0 1 0 1\n"
                    "vt 0 0\nvn 0 0 1\ng side\ns off\nusemtl red\n"
                    "f 1/1/1 2/1/1 3//1 4\nf 1 1 2\nf 1 2\nv 0 0 5\nf -5 -4 -1 # relative\n");
    const io::Mesh mesh = io::readMesh(path);
    ASSERT_EQ(mesh.positions.size(), 5u);
    EXPECT_EQ(mesh.positions[1], glm::vec3(1, 0, 0));
    EXPECT_EQ(mesh.positions[4], glm::vec3(0, 0, 5));
    EXPECT_EQ(mesh.triangles, triangles({{0, 1, 2}, {0, 2, 3}, {0, 1, 4}}));
}

TEST(MeshFileTest, OffWithColoursAndCommentsKeepsPositionsAndFansPolygons)
{
    const auto path = scratchDir("MeshOff") / "pentagon.off";
    writeText(path, "# a pentagon with colours\nCOFF 6 3 0\n\n"
                    "0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n2 1 0 0 0 255 255 # a comment\n"
                    "1 2 0 1 1 1 1\n0 1 0 0 0 0 0\n5 5 5 0 0 0 0\n"
                    "5 0 1 2 3 4 0.5 0.5 0.5\n3 5 5 0\n3 0 4 5\n");
    const io::Mesh mesh = io::readMesh(path);
    ASSERT_EQ(mesh.positions.size(), 6u);
    EXPECT_EQ(mesh.positions[2], glm::vec3(2, 1, 0));
    EXPECT_EQ(mesh.triangles, triangles({{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 5}}));
}

} // namespace
} // namespace volclip::test
