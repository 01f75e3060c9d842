#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/NiftiWriter.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/Volume.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>

namespace volclip::test {
namespace {

using io::RawImage;
using io::ScalarType;

glm::dmat4 obliqueTransform(bool reflected)
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(12.5, -20.0, 31.0));
    m = glm::rotate(m, glm::radians(30.0), glm::dvec3(0.0, 0.0, 1.0));
    m = glm::rotate(m, glm::radians(-20.0), glm::dvec3(1.0, 0.0, 0.0));
    m = glm::scale(m, glm::dvec3(reflected ? -1.5 : 1.5, 2.0, 2.5));
    return m;
}

RawImage int16Image(bool reflected)
{
    RawImage raw;
    raw.grid.dims = {5, 4, 3};
    raw.grid.worldFromVoxel = obliqueTransform(reflected);
    raw.type = ScalarType::Int16;
    std::vector<std::int16_t> values(raw.grid.voxelCount());
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::int16_t(int(i) * 37 - 900);
    raw.bytes = bytesOf(values);
    raw.slope = 2.0;
    raw.intercept = -3.5;
    return raw;
}

/// Zero the sform code of an uncompressed NIfTI-1 file written by us (so the qform is used).
void clearSformCode(const std::filesystem::path& path)
{
    Bytes bytes = readBytes(path);
    bytes[254] = bytes[255] = 0;
    writeBytes(path, bytes);
}

class NiftiRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(NiftiRoundTrip, KeepsDimsGeometryValuesAndScaling)
{
    const auto dir = scratchDir(GetParam() == ".nii" ? "NiftiRoundTripNii" : "NiftiRoundTripNiiGz");
    for (bool reflected : {false, true}) {
        const RawImage written = int16Image(reflected);
        const auto path = dir / ("image" + std::to_string(reflected) + GetParam());
        io::writeNifti(written, path);
        const RawImage read = io::readImage(path);
        EXPECT_EQ(read.format, io::ImageFormat::Nifti1);
        EXPECT_EQ(read.grid.dims, written.grid.dims);
        EXPECT_EQ(read.type, ScalarType::Int16);
        EXPECT_EQ(read.geometrySource, "sform");
        expectMatrixNear(read.grid.worldFromVoxel, written.grid.worldFromVoxel, 1e-5);
        EXPECT_EQ(read.bytes, written.bytes);
        EXPECT_DOUBLE_EQ(read.slope, 2.0);
        EXPECT_DOUBLE_EQ(read.intercept, -3.5);
        EXPECT_DOUBLE_EQ(read.value(3), 2.0 * (3 * 37 - 900) - 3.5);
        EXPECT_EQ(read.frames, 1);
    }
}

INSTANTIATE_TEST_SUITE_P(Extensions, NiftiRoundTrip, ::testing::Values(".nii", ".nii.gz"));

TEST(NiftiTest, WrittenQformMatchesSformIncludingReflection)
{
    const auto dir = scratchDir("NiftiQformWritten");
    for (bool reflected : {false, true}) {
        const RawImage written = int16Image(reflected);
        const auto path = dir / ("q" + std::to_string(reflected) + ".nii");
        io::writeNifti(written, path);
        clearSformCode(path);
        const RawImage read = io::readImage(path);
        EXPECT_EQ(read.geometrySource, "qform");
        expectMatrixNear(read.grid.worldFromVoxel, written.grid.worldFromVoxel, 1e-5);
    }
}

/// A 2x2x2 uint8 file with the given transform fields.
Bytes transformFile(int qformCode, int sformCode, float qfac)
{
    HeaderWriter h = nifti1Header(2, 2, 2, 2, false);
    h.put<float>(76, qfac).put<float>(80, 2.0f).put<float>(84, 3.0f).put<float>(88, 4.0f);
    h.put<std::int16_t>(252, std::int16_t(qformCode))
        .put<std::int16_t>(254, std::int16_t(sformCode));
    // 90 degrees about z: b = c = 0, d = sin(45 degrees).
    h.put<float>(264, float(std::sqrt(0.5)));
    h.put<float>(268, 5.0f).put<float>(272, 6.0f).put<float>(276, 7.0f);
    const float srow[12] = {0, 0, 1.5f, -10, 0, 2.5f, 0, -20, -3.5f, 0, 0, 30};
    for (std::size_t i = 0; i < 12; ++i) h.put<float>(280 + 4 * i, srow[i]);
    return concat(h.bytes(), Bytes{1, 2, 3, 4, 5, 6, 7, 8});
}

TEST(NiftiTest, QformUsedWhenSformCodeIsZero)
{
    const auto dir = scratchDir("NiftiQformOnly");
    writeBytes(dir / "q.nii", transformFile(1, 0, 1.0f));
    const RawImage raw = io::readImage(dir / "q.nii");
    EXPECT_EQ(raw.geometrySource, "qform");
    const double rows[3][4] = {{0, -3, 0, 5}, {2, 0, 0, 6}, {0, 0, 4, 7}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 1e-6);

    // qfac = pixdim[0] = -1 flips the third axis.
    writeBytes(dir / "qfac.nii", transformFile(2, 0, -1.0f));
    const double flipped[3][4] = {{0, -3, 0, 5}, {2, 0, 0, 6}, {0, 0, -4, 7}};
    expectMatrixNear(io::readImage(dir / "qfac.nii").grid.worldFromVoxel, rowsToMatrix(flipped),
                     1e-6);
}

TEST(NiftiTest, SformWinsWhenBothCodesAreSet)
{
    const auto dir = scratchDir("NiftiSformWins");
    writeBytes(dir / "s.nii", transformFile(1, 4, 1.0f));
    const RawImage raw = io::readImage(dir / "s.nii");
    EXPECT_EQ(raw.geometrySource, "sform");
    const double rows[3][4] = {{0, 0, 1.5, -10}, {0, 2.5, 0, -20}, {-3.5, 0, 0, 30}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 1e-6);
}

TEST(NiftiTest, PixdimUsedWithoutTransforms)
{
    const auto dir = scratchDir("NiftiPixdim");
    writeBytes(dir / "p.nii", transformFile(0, 0, 1.0f));
    const RawImage raw = io::readImage(dir / "p.nii");
    EXPECT_EQ(raw.geometrySource, "pixdim");
    const double rows[3][4] = {{2, 0, 0, 0}, {0, 3, 0, 0}, {0, 0, 4, 0}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    EXPECT_EQ(raw.storedValue(7), 8.0);
}

TEST(NiftiTest, BigEndianHeaderAndData)
{
    const auto dir = scratchDir("NiftiBigEndian");
    HeaderWriter h = nifti1Header(3, 2, 1, 4, true);
    h.put<float>(112, 0.5f).put<float>(116, 10.0f);
    h.put<std::int16_t>(254, 1);
    const float srow[12] = {2, 0, 0, 1, 0, 2, 0, 2, 0, 0, 2, 3};
    for (std::size_t i = 0; i < 12; ++i) h.put<float>(280 + 4 * i, srow[i]);
    const std::vector<std::int16_t> values{-300, -1, 0, 1, 255, 32000};
    writeBytes(dir / "be.nii", concat(h.bytes(), swappedBytesOf(values)));
    const RawImage raw = io::readImage(dir / "be.nii");
    EXPECT_EQ(raw.grid.dims, glm::ivec3(3, 2, 1));
    EXPECT_EQ(raw.type, ScalarType::Int16);
    for (std::size_t i = 0; i < values.size(); ++i) EXPECT_EQ(raw.storedValue(i), values[i]);
    EXPECT_DOUBLE_EQ(raw.value(0), -140.0);
    const double rows[3][4] = {{2, 0, 0, 1}, {0, 2, 0, 2}, {0, 0, 2, 3}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
}

Bytes nifti2File(bool bigEndian)
{
    HeaderWriter h(544, bigEndian);
    h.put<std::int32_t>(0, 540);
    h.text(4, std::string("n+2\0\r\n\x1a\n", 8));
    h.put<std::int16_t>(12, 16).put<std::int16_t>(14, 32);
    const std::int64_t dim[8] = {4, 2, 3, 2, 2, 1, 1, 1};
    for (std::size_t i = 0; i < 8; ++i) h.put<std::int64_t>(16 + 8 * i, dim[i]);
    for (std::size_t i = 0; i < 8; ++i) h.put<double>(104 + 8 * i, 1.0);
    h.put<std::int64_t>(168, 544);
    h.put<double>(176, 1.0);
    h.put<std::int32_t>(348, 2);
    const double srow[12] = {0.5, 0, 0, -1, 0, 0.75, 0, -2, 0, 0, 1.25, -3};
    for (std::size_t i = 0; i < 12; ++i) h.put<double>(400 + 8 * i, srow[i]);
    std::vector<float> values(24);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = float(i) * 0.25f - 1.0f;
    return concat(h.bytes(), bigEndian ? swappedBytesOf(values) : bytesOf(values));
}

TEST(NiftiTest, Nifti2BothByteOrdersFirstFrame)
{
    const auto dir = scratchDir("Nifti2");
    for (bool bigEndian : {false, true}) {
        const auto path = dir / (bigEndian ? "be.nii" : "le.nii");
        writeBytes(path, nifti2File(bigEndian));
        const RawImage raw = io::readImage(path);
        EXPECT_EQ(raw.format, io::ImageFormat::Nifti2);
        EXPECT_EQ(raw.grid.dims, glm::ivec3(2, 3, 2));
        EXPECT_EQ(raw.frames, 2);
        EXPECT_EQ(raw.type, ScalarType::Float32);
        ASSERT_EQ(raw.bytes.size(), 12u * 4u);
        EXPECT_FLOAT_EQ(float(raw.value(0)), -1.0f);
        EXPECT_FLOAT_EQ(float(raw.value(11)), 1.75f);
        const double rows[3][4] = {{0.5, 0, 0, -1}, {0, 0.75, 0, -2}, {0, 0, 1.25, -3}};
        expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    }
}

TEST(NiftiTest, AFrameOfA4DFileIsReadAsAskedAndAMissingFrameIsNamed)
{
    const auto dir = scratchDir("NiftiFrames");
    // Three frames of 2 x 2 x 1, frame f holding 100 f + voxel; plain, gzipped, and .hdr/.img.
    HeaderWriter h = nifti1Header(2, 2, 1, 512, false);
    h.put<std::int16_t>(40, 4).put<std::int16_t>(48, 3);
    std::vector<std::uint16_t> values;
    for (std::uint16_t f = 0; f < 3; ++f)
        for (std::uint16_t v = 0; v < 4; ++v) values.push_back(std::uint16_t(100 * f + v));
    const Bytes file = concat(h.bytes(), bytesOf(values));
    writeBytes(dir / "series.nii", file);
    writeBytes(dir / "series.nii.gz", deflateBytes(file, true));
    HeaderWriter pair = nifti1Header(2, 2, 1, 512, false);
    pair.put<std::int16_t>(40, 4).put<std::int16_t>(48, 3).put<float>(108, 0.0f).text(
        344, std::string("ni1\0", 4));
    Bytes header = pair.bytes();
    header.resize(348);
    writeBytes(dir / "pair.hdr", header);
    writeBytes(dir / "pair.img", bytesOf(values));
    for (const char* name : {"series.nii", "series.nii.gz", "pair.hdr"}) {
        SCOPED_TRACE(name);
        for (int frame = 0; frame < 3; ++frame) {
            const RawImage raw = io::readImage(dir / name, frame);
            EXPECT_EQ(raw.frames, 3);
            EXPECT_EQ(raw.frame, frame);
            ASSERT_EQ(raw.bytes.size(), 8u);
            EXPECT_EQ(raw.storedValue(0), 100.0 * frame);
            EXPECT_EQ(raw.storedValue(3), 100.0 * frame + 3);
        }
        expectError([&] { io::readImage(dir / name, 3); }, name,
                    "frame 3 asked for, the file has 3 frames (0 to 2)");
    }
    // A frame that the header promises but the file lacks: truncated, not garbage.
    writeBytes(
        dir / "short.nii",
        concat(h.bytes(), bytesOf(std::vector<std::uint16_t>(values.begin(), values.begin() + 6))));
    expectError([&] { io::readImage(dir / "short.nii", 2); }, "short.nii", "truncated");
}

TEST(NiftiTest, HeaderAndImagePair)
{
    const auto dir = scratchDir("NiftiPair");
    HeaderWriter h = nifti1Header(2, 2, 1, 512, false);
    h.put<float>(108, 0.0f).text(344, std::string("ni1\0", 4));
    Bytes header = h.bytes();
    header.resize(348);
    writeBytes(dir / "pair.hdr", header);
    writeBytes(dir / "pair.img", bytesOf(std::vector<std::uint16_t>{1, 600, 65535, 7}));
    const RawImage raw = io::readImage(dir / "pair.hdr");
    EXPECT_EQ(raw.type, ScalarType::UInt16);
    EXPECT_EQ(raw.storedValue(2), 65535.0);
    EXPECT_EQ(raw.storedValue(3), 7.0);
}

// The mricron-data files, with the values their headers really hold.

TEST(NiftiTest, Colin27Geometry)
{
    VOLCLIP_REQUIRE_MRICRON(path, "ch2.nii.gz");
    const io::Volume volume = io::readVolume(path);
    EXPECT_EQ(volume.grid.dims, glm::ivec3(181, 217, 181));
    // sform_code 4 (MNI), srow = identity with offset (-90, -125, -71); qform_code 0.
    const double rows[3][4] = {{1, 0, 0, -90}, {0, 1, 0, -125}, {0, 0, 1, -71}};
    expectMatrixNear(volume.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    EXPECT_EQ(volume.sourceType, ScalarType::UInt8);
    EXPECT_EQ(volume.minValue, 0.0);
    EXPECT_EQ(volume.maxValue, 254.0);
    EXPECT_EQ(io::readImage(path).geometrySource, "sform");
}

TEST(NiftiTest, AalGeometryAndLabels)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const io::LabelMap map = io::readLabelMap(path);
    EXPECT_EQ(map.grid.dims, glm::ivec3(181, 217, 181));
    const double rows[3][4] = {{1, 0, 0, -90}, {0, 1, 0, -125}, {0, 0, 1, -71}};
    expectMatrixNear(map.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    const auto labels = map.distinctLabels();
    ASSERT_EQ(labels.size(), 116u);
    EXPECT_EQ(labels.front(), 1);
    EXPECT_EQ(labels.back(), 116);
}

TEST(NiftiTest, HarvardOxfordIsFlippedInX)
{
    VOLCLIP_REQUIRE_MRICRON(path, "HarvardOxford-cort-maxprob-thr0-1mm.nii.gz");
    const RawImage raw = io::readImage(path);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(182, 218, 182));
    EXPECT_EQ(raw.geometrySource, "sform");
    // Its qform (code 2) disagrees in the offset; the sform (code 2) is used.
    const double rows[3][4] = {{-1, 0, 0, 90}, {0, 1, 0, -126}, {0, 0, 1, -72}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    EXPECT_EQ(io::labelMapFromRaw(raw, path.string()).distinctLabels().size(), 48u);
}

TEST(NiftiTest, JhuWhiteMatterIsNotFlipped)
{
    VOLCLIP_REQUIRE_MRICRON(path, "JHU-WhiteMatter-labels-1mm.nii.gz");
    const RawImage raw = io::readImage(path);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(182, 218, 182));
    // Unlike HarvardOxford, this file's sform has +1 in x (pixdim[0] = -1 only affects qform).
    const double rows[3][4] = {{1, 0, 0, -91}, {0, 1, 0, -126}, {0, 0, 1, -72}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    const auto labels = io::labelMapFromRaw(raw, path.string()).distinctLabels();
    EXPECT_EQ(labels.size(), 48u);
    EXPECT_EQ(labels.back(), 48);
}

TEST(NiftiTest, Inia19NeuroMapsHasManyLabels)
{
    VOLCLIP_REQUIRE_MRICRON(path, "inia19-NeuroMaps.nii.gz");
    const RawImage raw = io::readImage(path);
    EXPECT_EQ(raw.type, ScalarType::Int16);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(168, 206, 128));
    const double rows[3][4] = {{0.5, 0, 0, -42}, {0, 0.5, 0, -57.5}, {0, 0, 0.5, -30}};
    expectMatrixNear(raw.grid.worldFromVoxel, rowsToMatrix(rows), 0.0);
    const auto labels = io::labelMapFromRaw(raw, path.string()).distinctLabels();
    EXPECT_EQ(labels.size(), 724u);
    EXPECT_EQ(labels.back(), 1605);
}

TEST(NiftiTest, EveryMricronTemplateReads)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    int count = 0;
    for (const auto& entry : std::filesystem::directory_iterator(ch2.parent_path())) {
        const std::string name = entry.path().filename().string();
        if (name.size() < 7 || name.substr(name.size() - 7) != ".nii.gz") continue;
        SCOPED_TRACE(name);
        const RawImage raw = io::readImage(entry.path());
        EXPECT_EQ(raw.bytes.size(), raw.grid.voxelCount() * io::scalarTypeSize(raw.type));
        EXPECT_GT(std::abs(glm::determinant(glm::dmat3(raw.grid.worldFromVoxel))), 0.0);
        EXPECT_NO_THROW(io::volumeFromRaw(raw, name));
        ++count;
    }
    EXPECT_GE(count, 10);
}

} // namespace
} // namespace volclip::test
