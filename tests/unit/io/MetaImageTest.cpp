#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/RawImage.h"

#include <gtest/gtest.h>

namespace volclip::test {
namespace {

using io::RawImage;
using io::ScalarType;

TEST(MetaImageTest, LocalDataInLpsBecomesRas)
{
    const auto dir = scratchDir("MetaLocal");
    const std::vector<std::int16_t> values{-3, -2, -1, 0, 1, 2, 3, 1000, -1000, 5, 6, 7};
    const std::string header = "ObjectType = Image\n"
                               "NDims = 3\n"
                               "BinaryData = True\n"
                               "BinaryDataByteOrderMSB = False\n"
                               "CompressedData = False\n"
                               "TransformMatrix = 1 0 0 0 1 0 0 0 1\n"
                               "Offset = 10 20 30\n"
                               "CenterOfRotation = 0 0 0\n"
                               "AnatomicalOrientation = RAI\n"
                               "ElementSpacing = 1 2 3\n"
                               "DimSize = 3 2 2\n"
                               "ElementType = MET_SHORT\n"
                               "ElementDataFile = LOCAL\n";
    writeBytes(dir / "a.mha", concat(textBytes(header), bytesOf(values)));
    const RawImage raw = io::readImage(dir / "a.mha");
    EXPECT_EQ(raw.format, io::ImageFormat::MetaImage);
    EXPECT_EQ(raw.type, ScalarType::Int16);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(3, 2, 2));
    const double rows[3][4] = {{-1, 0, 0, -10}, {0, -2, 0, -20}, {0, 0, 3, 30}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(raw.storedValue(i), values[i]);
}

TEST(MetaImageTest, SeparateRawFileBigEndianWithRotation)
{
    const auto dir = scratchDir("MetaSeparate");
    const std::vector<float> values{1.5f, -2.5f, 3.25f, 4.0f};
    // Axis 0 points along +y, axis 1 along -x (LPS), as ITK lists directions axis by axis.
    writeText(dir / "b.mhd", "ObjectType = Image\n"
                             "NDims = 3\n"
                             "BinaryDataByteOrderMSB = True\n"
                             "TransformMatrix = 0 1 0 -1 0 0 0 0 1\n"
                             "Position = 1 2 3\n"
                             "ElementSpacing = 0.5 2 4\n"
                             "DimSize = 2 2 1\n"
                             "ElementType = MET_FLOAT\n"
                             "ElementDataFile = b.raw\n");
    writeBytes(dir / "b.raw", swappedBytesOf(values));
    const RawImage raw = io::readImage(dir / "b.mhd");
    EXPECT_EQ(raw.geometrySource, "TransformMatrix");
    // LPS columns (0,0.5,0) (-2,0,0) (0,0,4), origin (1,2,3); RAS negates rows x and y.
    const double rows[3][4] = {{0, 2, 0, -1}, {-0.5, 0, 0, -2}, {0, 0, 4, 3}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(raw.storedValue(i), values[i]);
}

TEST(MetaImageTest, CompressedLocalData)
{
    const auto dir = scratchDir("MetaCompressed");
    Bytes values(60);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::uint8_t(i * 4);
    const Bytes packed = deflateBytes(values, false);
    const std::string header = "ObjectType = Image\n"
                               "NDims = 3\n"
                               "CompressedData = True\n"
                               "CompressedDataSize = " +
                               std::to_string(packed.size()) +
                               "\n"
                               "DimSize = 5 4 3\n"
                               "ElementType = MET_UCHAR\n"
                               "ElementDataFile = LOCAL\n";
    writeBytes(dir / "c.mha", concat(textBytes(header), packed));
    const RawImage raw = io::readImage(dir / "c.mha");
    EXPECT_EQ(raw.type, ScalarType::UInt8);
    EXPECT_EQ(raw.bytes, values);
    EXPECT_EQ(raw.geometrySource, "ElementSpacing");
    const double rows[3][4] = {{-1, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 1, 0}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
}

TEST(MetaImageTest, BadHeadersAreNamed)
{
    const auto dir = scratchDir("MetaBad");
    const auto longType = dir / "long.mha";
    writeText(longType, "NDims = 3\nDimSize = 1 1 1\nElementType = MET_LONG_LONG\n"
                        "ElementDataFile = LOCAL\n12345678");
    expectError([&] { io::readImage(longType); }, longType.string(), "ElementType 'MET_LONG_LONG'");
    const auto twoD = dir / "two.mha";
    writeText(twoD,
              "NDims = 2\nDimSize = 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nx");
    expectError([&] { io::readImage(twoD); }, twoD.string(), "3D");
    const auto shortData = dir / "short.mhd";
    writeText(shortData, "NDims = 3\nDimSize = 10 10 10\nElementType = MET_USHORT\n"
                         "ElementDataFile = short.raw\n");
    writeBytes(dir / "short.raw", Bytes(100, 0));
    expectError([&] { io::readImage(shortData); }, "short.raw", "expected 2000 bytes");
}

} // namespace
} // namespace volclip::test
