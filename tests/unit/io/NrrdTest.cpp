#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/RawImage.h"

#include <gtest/gtest.h>

namespace volclip::test {
namespace {

using io::RawImage;
using io::ScalarType;

const std::vector<std::int16_t> kShorts{-5, 0,  7,  300, -32768, 32767, 1,  2,  3,  4,  5,  6,
                                        10, 11, 12, 13,  14,     15,    16, 17, 18, 19, 20, 21};

TEST(NrrdTest, AttachedRawInRas)
{
    const auto dir = scratchDir("NrrdRaw");
    const std::string header = "NRRD0004\n"
                               "# Complete NRRD file format specification at:\n"
                               "type: short\n"
                               "dimension: 3\n"
                               "space: right-anterior-superior\n"
                               "sizes: 4 3 2\n"
                               "space directions: (0,2,0) (-1.5,0,0) (0,0,3)\n"
                               "kinds: domain domain domain\n"
                               "endian: little\n"
                               "encoding: raw\n"
                               "space origin: (10,-20,30.5)\n"
                               "key:=value with: colons\n"
                               "\n";
    writeBytes(dir / "a.nrrd", concat(textBytes(header), bytesOf(kShorts)));
    const RawImage raw = io::readImage(dir / "a.nrrd");
    EXPECT_EQ(raw.format, io::ImageFormat::Nrrd);
    EXPECT_EQ(raw.type, ScalarType::Int16);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(4, 3, 2));
    EXPECT_EQ(raw.geometrySource, "space directions");
    const double rows[3][4] = {{0, -1.5, 0, 10}, {2, 0, 0, -20}, {0, 0, 3, 30.5}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    for (std::size_t i = 0; i < kShorts.size(); ++i) EXPECT_EQ(raw.storedValue(i), kShorts[i]);
}

TEST(NrrdTest, AttachedGzipBigEndianInLpsBecomesRas)
{
    const auto dir = scratchDir("NrrdGzip");
    const std::vector<std::uint16_t> values{0, 1, 2, 65535, 1000, 40000, 7, 8};
    const std::string header = "NRRD0005\n"
                               "type: unsigned short\n"
                               "dimension: 3\n"
                               "space: left-posterior-superior\n"
                               "sizes: 2 2 2\n"
                               "space directions: (1,0,0) (0,1,0) (0,0,2)\n"
                               "endian: big\n"
                               "encoding: gzip\n"
                               "space origin: (-100,-120,-50)\n"
                               "\n";
    writeBytes(dir / "g.nrrd",
               concat(textBytes(header), deflateBytes(swappedBytesOf(values), true)));
    const RawImage raw = io::readImage(dir / "g.nrrd");
    EXPECT_EQ(raw.type, ScalarType::UInt16);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(raw.storedValue(i), values[i]);
    // LPS -> RAS negates the x and y rows, origin included.
    const double rows[3][4] = {{-1, 0, 0, 100}, {0, -1, 0, 120}, {0, 0, 2, -50}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
}

TEST(NrrdTest, DetachedHeaderWithSpacings)
{
    const auto dir = scratchDir("NrrdDetached");
    const std::vector<float> values{0.5f, -1.25f, 3.0f, 1e6f, 2.0f, 4.0f};
    writeText(dir / "d.nhdr", "NRRD0004\n"
                              "type: float\n"
                              "dimension: 3\n"
                              "sizes: 3 1 2\n"
                              "spacings: 0.5 0.75 2\n"
                              "encoding: raw\n"
                              "endian: little\n"
                              "data file: d.raw\n");
    writeBytes(dir / "d.raw", bytesOf(values));
    const RawImage raw = io::readImage(dir / "d.nhdr");
    EXPECT_EQ(raw.grid.dims, glm::ivec3(3, 1, 2));
    EXPECT_EQ(raw.geometrySource, "spacings");
    const double rows[3][4] = {{0.5, 0, 0, 0}, {0, 0.75, 0, 0}, {0, 0, 2, 0}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(raw.storedValue(i), values[i]);
}

TEST(NrrdTest, LeadingListAxisOfOneIsTolerated)
{
    const auto dir = scratchDir("NrrdListAxis");
    const std::string header = "NRRD0004\n"
                               "type: uchar\n"
                               "dimension: 4\n"
                               "space: RAS\n"
                               "sizes: 1 2 2 1\n"
                               "space directions: none (1,0,0) (0,1,0) (0,0,1)\n"
                               "kinds: list domain domain domain\n"
                               "encoding: raw\n"
                               "\n";
    writeBytes(dir / "l.nrrd", concat(textBytes(header), Bytes{9, 8, 7, 6}));
    const RawImage raw = io::readImage(dir / "l.nrrd");
    EXPECT_EQ(raw.grid.dims, glm::ivec3(2, 2, 1));
    EXPECT_EQ(raw.storedValue(3), 6.0);
}

TEST(NrrdTest, VectorImagesAreRefused)
{
    const auto dir = scratchDir("NrrdVector");
    const auto path = dir / "v.nrrd";
    const std::string header = "NRRD0004\n"
                               "type: uchar\n"
                               "dimension: 4\n"
                               "space: RAS\n"
                               "sizes: 3 2 2 1\n"
                               "space directions: none (1,0,0) (0,1,0) (0,0,1)\n"
                               "encoding: raw\n"
                               "\n";
    writeBytes(path, concat(textBytes(header), Bytes(12, 1)));
    expectError([&] { io::readImage(path); }, path.string(), "3D");
}

TEST(NrrdTest, UnsupportedEncodingAndTypeAreNamed)
{
    const auto dir = scratchDir("NrrdUnsupported");
    const auto bz = dir / "bz.nrrd";
    writeText(bz, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\nencoding: bzip2\n\nx");
    expectError([&] { io::readImage(bz); }, bz.string(), "encoding 'bzip2'");
    const auto ll = dir / "ll.nrrd";
    writeText(ll,
              "NRRD0004\ntype: long long\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n\n12345678");
    expectError([&] { io::readImage(ll); }, ll.string(), "type 'long long'");
    const auto missing = dir / "missing.nhdr";
    writeText(missing, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 1 1 1\ndata file: nope.raw\n");
    expectError([&] { io::readImage(missing); }, "nope.raw", "no such file");
}

} // namespace
} // namespace volclip::test
