#include "DicomElements.h"
#include "DicomWriter.h"
#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/Volume.h"

#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmReader.h>
#include <gdcmTransferSyntax.h>
#include <gdcmWriter.h>

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;
using test::expectError;
using test::expectMatrixNear;

namespace {

const fs::path kPydicomFiles = "/usr/lib/python3/dist-packages/pydicom/data/test_files";
const fs::path kDicom3toolsExample = "/usr/share/doc/dicom3tools/examples/0051.dcm";

// pydicom's test files, and dicom3tools' example, which lies under /usr/share/doc: slim images
// drop that folder (dpkg's path-exclude), so its test names the file when it is missing.
#define VOLCLIP_REQUIRE_PYDICOM_FILE(path) VOLCLIP_REQUIRE_FILE(path, "python3-pydicom")

/// An oblique RAS grid: rotated 20 degrees about (1, 2, 3), anisotropic voxels, off-centre.
glm::dmat4 obliqueWorldFromVoxel()
{
    const glm::dmat4 rotation =
        glm::rotate(glm::dmat4(1.0), glm::radians(20.0), glm::normalize(glm::dvec3(1.0, 2.0, 3.0)));
    glm::dmat4 m = rotation * glm::scale(glm::dmat4(1.0), glm::dvec3(0.9, 1.1, 1.5));
    m[3] = glm::dvec4(-90.5, 12.25, -40.0, 1.0);
    return m;
}

/// 20 slices of Colin27 (from its k = 80), stored as ch2 - 100 so that some are negative; file
/// order and instance numbers shuffled.
test::DicomSeriesSpec colinSeries(const fs::path& ch2)
{
    const io::RawImage colin = io::readImage(ch2);
    test::DicomSeriesSpec spec;
    spec.dims = glm::ivec3(colin.grid.dims.x, colin.grid.dims.y, 20);
    spec.worldFromVoxel = obliqueWorldFromVoxel();
    for (int k = 0; k < spec.dims.z; ++k)
        for (int j = 0; j < spec.dims.y; ++j)
            for (int i = 0; i < spec.dims.x; ++i)
                spec.stored.push_back(
                    std::int16_t(colin.storedValue(colin.grid.index(i, j, 80 + k)) - 100));
    for (int k = 0; k < spec.dims.z; ++k) spec.fileOfSlice.push_back((k * 7 + 3) % spec.dims.z);
    spec.slopes = {0.5};
    spec.intercepts = {-20.25};
    return spec;
}

/// LPS (DICOM) → RAS (volclip's world): x and y negated.
glm::dmat4 rasFromLps(const glm::dmat4& lps)
{
    glm::dmat4 ras = lps;
    for (int c = 0; c < 4; ++c) {
        ras[c][0] = -lps[c][0];
        ras[c][1] = -lps[c][1];
    }
    return ras;
}

} // namespace

TEST(DicomTest, ObliqueShuffledSeriesFromColin27ReadsBackWithItsGeometryAndValues)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("dicom-colin");
    const test::DicomSeriesSpec spec = colinSeries(ch2);
    test::writeDicomSeries(dir, spec);

    const io::RawImage raw = io::readImage(dir);
    EXPECT_EQ(raw.format, io::ImageFormat::Dicom);
    EXPECT_STREQ(io::imageFormatName(raw.format), "DICOM");
    EXPECT_EQ(raw.geometrySource, "ImagePositionPatient/ImageOrientationPatient");
    ASSERT_EQ(raw.grid.dims, spec.dims);
    expectMatrixNear(raw.grid.worldFromVoxel, spec.worldFromVoxel, 1e-4);
    // One rescale for all slices: the stored type kept, the rescale beside it.
    EXPECT_EQ(raw.type, io::ScalarType::Int16);
    EXPECT_DOUBLE_EQ(raw.slope, 0.5);
    EXPECT_DOUBLE_EQ(raw.intercept, -20.25);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < spec.stored.size(); ++i)
        if (raw.value(i) != 0.5 * spec.stored[i] - 20.25) ++mismatches;
    EXPECT_EQ(mismatches, 0u);
    ASSERT_TRUE(raw.series);
    EXPECT_EQ(raw.series->uid, spec.seriesUid);
    EXPECT_EQ(raw.series->description, "test series");
    EXPECT_EQ(raw.series->modality, "MR");
    EXPECT_EQ(raw.series->slices, 20);
    // The volume the renderers get keeps the values exactly (16-bit range).
    const io::Volume volume = io::volumeFromRaw(raw, dir.string());
    EXPECT_DOUBLE_EQ(volume.minValue,
                     0.5 * *std::min_element(spec.stored.begin(), spec.stored.end()) - 20.25);
}

TEST(DicomTest, SlicesWithTheirOwnRescaleBecomeFloatValues)
{
    const fs::path dir = test::scratchDir("dicom-rescale");
    test::DicomSeriesSpec spec;
    spec.dims = {5, 4, 3};
    spec.worldFromVoxel = glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.0, 2.0));
    for (int v = 0; v < 60; ++v) spec.stored.push_back(std::int16_t(v * 37 % 201 - 100));
    spec.slopes = {1.0, 2.5, 0.125};
    spec.intercepts = {-1024.0, 10.0, 0.5};
    spec.fileOfSlice = {2, 0, 1};
    test::writeDicomSeries(dir, spec);
    const io::RawImage raw = io::readImage(dir);
    ASSERT_EQ(raw.type, io::ScalarType::Float32);
    EXPECT_EQ(raw.slope, 1.0);
    EXPECT_EQ(raw.intercept, 0.0);
    for (std::size_t i = 0; i < 60; ++i) {
        const std::size_t k = i / 20;
        EXPECT_EQ(raw.value(i), float(spec.slopes[k] * spec.stored[i] + spec.intercepts[k])) << i;
    }
}

TEST(DicomTest, AxialSliceOfPydicomGivesTheRasMatrixOfItsPositionAndOrientation)
{
    const fs::path file = kPydicomFiles / "MR_small.dcm";
    VOLCLIP_REQUIRE_PYDICOM_FILE(file);
    const io::RawImage raw = io::readImage(file);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(64, 64, 1));
    EXPECT_EQ(raw.type, io::ScalarType::Int16);
    // The file's tags (as pydicom 2.3.1 prints them): ImagePositionPatient -83.9063\-91.2\6.6406,
    // ImageOrientationPatient 1\0\0\0\1\0, PixelSpacing 0.3125\0.3125, SliceThickness 0.8 and
    // no SpacingBetweenSlices. LPS x (right to left) and y (anterior to posterior) are RAS -x, -y.
    const glm::dmat4 expected(glm::dvec4(-0.3125, 0, 0, 0), glm::dvec4(0, -0.3125, 0, 0),
                              glm::dvec4(0, 0, 0.8, 0), glm::dvec4(83.9063, 91.2, 6.6406, 1));
    expectMatrixNear(raw.grid.worldFromVoxel, expected, 1e-9);
    ASSERT_TRUE(raw.series);
    EXPECT_EQ(raw.series->modality, "MR");
    EXPECT_EQ(raw.series->uid, "1.3.6.1.4.1.5962.1.3.4.1.20040826185059.5457");
}

TEST(DicomTest, ObliqueDicom3toolsExampleGivesTheRasMatrixOfItsTags)
{
    VOLCLIP_REQUIRE_FILE(kDicom3toolsExample,
                         "dicom3tools; /usr/share/doc may be stripped on slim images");
    const io::RawImage raw = io::readImage(kDicom3toolsExample);
    EXPECT_EQ(raw.grid.dims, glm::ivec3(360, 360, 1));
    EXPECT_EQ(raw.type, io::ScalarType::UInt16);
    // Its tags (pydicom 2.3.1): IOP 0.99802672842398\0\-0.0627905195976\0\1\0,
    // IPP -542.51349294978\-570.50847434998\-16.443114076738, PixelSpacing 3\3,
    // SpacingBetweenSlices 6.0000000136504 (used for the one slice's depth over SliceThickness 5).
    const glm::dvec3 row(0.99802672842398, 0, -0.0627905195976), column(0, 1, 0);
    const glm::dvec3 normal = glm::cross(row, column);
    const glm::dmat4 lps(glm::dvec4(3.0 * row, 0), glm::dvec4(3.0 * column, 0),
                         glm::dvec4(6.0000000136504 * normal, 0),
                         glm::dvec4(-542.51349294978, -570.50847434998, -16.443114076738, 1));
    expectMatrixNear(raw.grid.worldFromVoxel, rasFromLps(lps), 1e-6);
    ASSERT_TRUE(raw.series);
    EXPECT_EQ(raw.series->description, "pasl_2d");
}

TEST(DicomTest, CtSmallIsInHounsfieldUnitsFromItsOwnRescale)
{
    const fs::path file = kPydicomFiles / "CT_small.dcm";
    VOLCLIP_REQUIRE_PYDICOM_FILE(file);
    // The oracle, read independently of volclip's reader: the rescale strings and the raw
    // (uncompressed, little-endian, 16-bit signed) pixel data element.
    gdcm::Reader reader;
    reader.SetFileName(file.c_str());
    ASSERT_TRUE(reader.Read());
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    const auto text = [&](std::uint16_t g, std::uint16_t e) {
        const gdcm::ByteValue* v = ds.GetDataElement(gdcm::Tag(g, e)).GetByteValue();
        return v ? std::string(v->GetPointer(), v->GetLength()) : std::string();
    };
    const double slope = std::stod(text(0x0028, 0x1053));
    const double intercept = std::stod(text(0x0028, 0x1052));
    const gdcm::ByteValue* pixels = ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010)).GetByteValue();
    ASSERT_NE(pixels, nullptr);
    ASSERT_EQ(pixels->GetLength(), 128u * 128u * 2u);

    const io::RawImage raw = io::readImage(file);
    ASSERT_EQ(raw.grid.dims, glm::ivec3(128, 128, 1));
    EXPECT_EQ(raw.series->modality, "CT");
    EXPECT_EQ(raw.slope, slope);
    EXPECT_EQ(raw.intercept, intercept);
    EXPECT_NE(intercept, 0.0) << "a CT file with a rescale, so HU are not the stored values";
    double lowest = 1e300;
    int lowestStored = 1 << 30;
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < 128 * 128; ++i) {
        std::int16_t stored;
        std::memcpy(&stored, pixels->GetPointer() + 2 * i, 2);
        if (raw.value(i) != slope * stored + intercept) ++mismatches;
        lowest = std::min(lowest, raw.value(i));
        lowestStored = std::min(lowestStored, int(stored));
    }
    EXPECT_EQ(mismatches, 0u);
    // Tissue lighter than water (air, fat) lies below 0 HU; the stored values alone would not.
    EXPECT_LT(lowest, 0.0);
    EXPECT_GE(lowestStored, 0);
}

class DicomEncodingTest : public ::testing::TestWithParam<const char*> {};

TEST_P(DicomEncodingTest, DecodesToTheSamePixelsAsTheUncompressedFile)
{
    const fs::path reference = kPydicomFiles / "MR_small.dcm";
    const fs::path file = kPydicomFiles / GetParam();
    VOLCLIP_REQUIRE_PYDICOM_FILE(file);
    const io::RawImage expected = io::readImage(reference);
    const io::RawImage raw = io::readImage(file);
    ASSERT_EQ(raw.grid.dims, expected.grid.dims);
    EXPECT_EQ(raw.type, expected.type);
    expectMatrixNear(raw.grid.worldFromVoxel, expected.grid.worldFromVoxel, 1e-9);
    EXPECT_TRUE(raw.bytes == expected.bytes);
}

// RLE, JPEG-LS, JPEG 2000 (lossless), big-endian, implicit VR, deflated-free variants of MR_small.
INSTANTIATE_TEST_SUITE_P(PydicomMrSmall, DicomEncodingTest,
                         ::testing::Values("MR_small_RLE.dcm", "MR_small_jpeg_ls_lossless.dcm",
                                           "MR_small_jp2klossless.dcm", "MR_small_bigendian.dcm",
                                           "MR_small_implicit.dcm"),
                         [](const auto& param) {
                             std::string name = param.param;
                             name = name.substr(9, name.size() - 13);
                             name.erase(std::remove_if(name.begin(), name.end(),
                                                       [](char c) { return !std::isalnum(c); }),
                                        name.end());
                             return name;
                         });

TEST(DicomTest, AFolderWithTwoSeriesIsRefusedListingThemAndEachCanBeChosen)
{
    const fs::path dir = test::scratchDir("dicom-two-series");
    test::DicomSeriesSpec t1;
    t1.dims = {4, 3, 2};
    t1.stored.assign(24, 7);
    t1.seriesNumber = 2;
    t1.description = "t1 axial";
    test::DicomSeriesSpec t2 = t1;
    t2.seriesUid = "1.2.826.0.1.3680043.9.7433.1.2";
    t2.seriesNumber = 5;
    t2.description = "t2 axial";
    t2.dims = {4, 3, 3};
    t2.stored.assign(36, 9);
    test::writeDicomSeries(dir, t1, "a");
    test::writeDicomSeries(dir, t2, "b");

    const auto list = io::listDicomSeries(dir);
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0].number, 1);
    EXPECT_EQ(list[0].uid, t1.seriesUid);
    EXPECT_EQ(list[0].slices, 2);
    EXPECT_EQ(list[1].uid, t2.seriesUid);
    EXPECT_EQ(list[1].seriesNumber, 5);
    EXPECT_EQ(io::describeSeries(list[1]), "2: " + t2.seriesUid + " \"t2 axial\" (MR, 3 slices)");

    expectError([&] { io::readImage(dir); }, "2 DICOM series here, choose one with --series",
                "1: " + t1.seriesUid + " \"t1 axial\" (MR, 2 slices); 2: " + t2.seriesUid);
    EXPECT_EQ(io::readImage(dir, {0, "1"}).grid.dims.z, 2);
    EXPECT_EQ(io::readImage(dir, {0, "2"}).grid.dims.z, 3);
    EXPECT_EQ(io::readImage(dir, {0, t2.seriesUid}).storedValue(0), 9.0);
    EXPECT_EQ(io::readImage(dir, {0, t1.seriesUid}).storedValue(0), 7.0);
    expectError(
        [&] {
            io::readImage(dir, {0, "3"});
        },
        "series 3 asked for, there are 2", t1.seriesUid);
    expectError(
        [&] {
            io::readImage(dir, {0, "1.2.3"});
        },
        "no series with UID 1.2.3", t2.seriesUid);
}

TEST(DicomTest, AFileWithTheMarkerButNoExtensionIsDicom)
{
    const fs::path source = kPydicomFiles / "MR_small.dcm";
    VOLCLIP_REQUIRE_PYDICOM_FILE(source);
    const fs::path dir = test::scratchDir("dicom-no-extension");
    fs::copy_file(source, dir / "IM0001");
    test::writeText(dir / "notes.txt", "not an image");
    EXPECT_TRUE(io::isDicomPath(dir / "IM0001"));
    EXPECT_FALSE(io::isDicomPath(dir / "notes.txt"));
    EXPECT_EQ(io::readImage(dir / "IM0001").bytes, io::readImage(source).bytes);
    // In a folder, too; the text file beside it is not looked at.
    EXPECT_EQ(io::readImage(dir).grid.dims, glm::ivec3(64, 64, 1));
    expectError(
        [&] {
            io::readImage(source, {0, "2"});
        },
        "series 2 asked for, there is 1", "MR_small.dcm");
    expectError(
        [&] {
            io::readImage(dir / "notes.txt", {0, "1"});
        },
        "notes.txt", "not a DICOM folder or file");
}

namespace {

test::DicomSeriesSpec smallSeries(int slices)
{
    test::DicomSeriesSpec spec;
    spec.dims = {6, 5, slices};
    spec.worldFromVoxel = glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 1.0, 2.0));
    spec.stored.assign(std::size_t(30 * slices), 100);
    return spec;
}

} // namespace

TEST(DicomTest, SeriesThatAreNotOneVolumeAreRefusedNamingTheFile)
{
    const fs::path root = test::scratchDir("dicom-bad-series");
    {
        const fs::path dir = root / "mixed-size";
        fs::create_directories(dir);
        test::writeDicomSeries(dir, smallSeries(2), "a");
        test::DicomSeriesSpec other = smallSeries(1);
        other.dims = {7, 5, 1};
        other.stored.assign(35, 1);
        other.worldFromVoxel[3] = glm::dvec4(0, 0, 10, 1);
        test::writeDicomSeries(dir, other, "b");
        expectError([&] { io::readImage(dir); }, "b000.dcm",
                    "image size 7x5 differs from a000.dcm's");
    }
    {
        const fs::path dir = root / "duplicate";
        fs::create_directories(dir);
        test::writeDicomSeries(dir, smallSeries(2), "a");
        test::DicomSeriesSpec again = smallSeries(1);
        again.fileOfSlice = {5};
        test::writeDicomSeries(dir, again, "a");
        expectError([&] { io::readImage(dir); }, "at the same position as", "duplicate slice");
    }
    {
        const fs::path dir = root / "gap";
        fs::create_directories(dir);
        const auto files = test::writeDicomSeries(dir, smallSeries(5));
        fs::remove(files[2]);
        expectError([&] { io::readImage(dir); },
                    "slices are not evenly spaced: 4 mm between slice001.dcm and slice003.dcm",
                    "2 mm between most");
    }
    {
        const fs::path dir = root / "orientation";
        fs::create_directories(dir);
        test::writeDicomSeries(dir, smallSeries(2), "a");
        test::DicomSeriesSpec tilted = smallSeries(1);
        tilted.worldFromVoxel = glm::rotate(glm::dmat4(1.0), 0.1, glm::dvec3(0, 0, 1));
        tilted.worldFromVoxel[3] = glm::dvec4(0, 0, 4, 1);
        test::writeDicomSeries(dir, tilted, "b");
        expectError([&] { io::readImage(dir); }, "b000.dcm", "ImageOrientationPatient differs");
    }
    {
        const fs::path dir = root / "truncated";
        fs::create_directories(dir);
        const auto files = test::writeDicomSeries(dir, smallSeries(3));
        const test::Bytes bytes = test::readBytes(files[1]);
        test::writeBytes(files[1], test::Bytes(bytes.begin(), bytes.end() - 21));
        expectError([&] { io::readImage(dir); }, "slice001.dcm", "truncated");
    }
    {
        const fs::path dir = root / "empty";
        fs::create_directories(dir);
        test::writeText(dir / "readme.txt", "no images here");
        expectError([&] { io::readImage(dir); }, "empty: a directory without DICOM files",
                    "1 other files");
    }
}

TEST(DicomTest, UnsupportedFilesAreRefusedNamingTheFileAndWhy)
{
    VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / "SC_rgb_small_odd.dcm");
    expectError([&] { io::readImage(kPydicomFiles / "SC_rgb_small_odd.dcm"); },
                "SC_rgb_small_odd.dcm",
                "colour image (PhotometricInterpretation RGB, 3 samples per pixel)");
    expectError([&] { io::readImage(kPydicomFiles / "SC_rgb_rle_2frame.dcm"); },
                "SC_rgb_rle_2frame.dcm",
                "multi-frame image (2 frames in one file) is not supported");
    // GDCM's image reader aborts on the single-frame RT Dose files: refused before it reads.
    expectError([&] { io::readImage(kPydicomFiles / "rtdose_1frame.dcm"); }, "rtdose_1frame.dcm",
                "RT Dose");
    expectError([&] { io::readImage(kPydicomFiles / "MR_truncated.dcm"); }, "MR_truncated.dcm",
                "truncated");
    // A DICOM file that is no image.
    expectError([&] { io::readImage(kPydicomFiles / "rtplan.dcm"); }, "rtplan.dcm",
                "without pixel data");
}

namespace {

/// One slice written with GDCM itself (not tests/support/DicomWriter), 5 columns x 3 rows of
/// unsigned 16-bit values: value(x, y) = 10 * y + x, except (x=4, y=0) = 1234.
struct HandBuiltSlice {
    std::string photometric = "MONOCHROME2";
    int bitsStored = 16;
    std::string rowsBytes = std::string("\x03\x00", 2); // Rows = 3, little-endian US
};

std::string us(std::uint16_t value)
{
    return std::string{char(value & 0xff), char(value >> 8)};
}

fs::path writeHandBuilt(const fs::path& path, const HandBuiltSlice& slice)
{
    gdcm::Writer writer;
    gdcm::File& file = writer.GetFile();
    file.GetHeader().SetDataSetTransferSyntax(gdcm::TransferSyntax::ExplicitVRLittleEndian);
    gdcm::DataSet& ds = file.GetDataSet();
    test::putDicomElement(ds, 0x0008, 0x0016, gdcm::VR::UI, "1.2.840.10008.5.1.4.1.1.4");
    test::putDicomElement(ds, 0x0008, 0x0018, gdcm::VR::UI, "1.2.826.0.1.3680043.9.7433.3.1");
    test::putDicomElement(ds, 0x0008, 0x0060, gdcm::VR::CS, "MR");
    test::putDicomElement(ds, 0x0020, 0x000e, gdcm::VR::UI, "1.2.826.0.1.3680043.9.7433.3");
    test::putDicomElement(ds, 0x0018, 0x0050, gdcm::VR::DS, "3");
    test::putDicomElement(ds, 0x0020, 0x0032, gdcm::VR::DS, "10\\-20\\30");
    test::putDicomElement(ds, 0x0020, 0x0037, gdcm::VR::DS, "0.6\\0.8\\0\\-0.48\\0.36\\-0.8");
    test::putDicomElement(ds, 0x0028, 0x0030, gdcm::VR::DS, "2\\0.5");
    test::putDicomElement(ds, 0x0028, 0x0002, gdcm::VR::US, us(1));
    test::putDicomElement(ds, 0x0028, 0x0004, gdcm::VR::CS, slice.photometric);
    test::putDicomElement(ds, 0x0028, 0x0010, gdcm::VR::US, slice.rowsBytes);
    test::putDicomElement(ds, 0x0028, 0x0011, gdcm::VR::US, us(5));
    test::putDicomElement(ds, 0x0028, 0x0100, gdcm::VR::US, us(16));
    test::putDicomElement(ds, 0x0028, 0x0101, gdcm::VR::US, us(std::uint16_t(slice.bitsStored)));
    test::putDicomElement(ds, 0x0028, 0x0102, gdcm::VR::US,
                          us(std::uint16_t(slice.bitsStored - 1)));
    test::putDicomElement(ds, 0x0028, 0x0103, gdcm::VR::US, us(0));
    std::string pixels;
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x)
            pixels += us(x == 4 && y == 0 ? 1234 : std::uint16_t(10 * y + x));
    gdcm::DataElement data(gdcm::Tag(0x7fe0, 0x0010));
    data.SetVR(gdcm::VR::OW);
    data.SetByteValue(pixels.data(), std::uint32_t(pixels.size()));
    ds.Replace(data);
    writer.SetFileName(path.c_str());
    EXPECT_TRUE(writer.Write()) << path;
    return path;
}

} // namespace

TEST(DicomTest, NonSquareJpeg2000OfPydicomHasColumnsAlongXAndRowsAlongY)
{
    // Rows 1024, Columns 256 (pydicom: d.Rows, d.Columns), PixelSpacing 2.26\2.26.
    VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / "JPEG2000.dcm");
    const io::RawImage image = io::readImage(kPydicomFiles / "JPEG2000.dcm");
    EXPECT_EQ(image.grid.dims, glm::ivec3(256, 1024, 1));
    EXPECT_NEAR(image.grid.spacingMm().x, 2.26, 1e-9);
    EXPECT_NEAR(image.grid.spacingMm().y, 2.26, 1e-9);
}

TEST(DicomTest, HandBuiltObliqueNonSquareSliceHasTheStandardsGeometryAndMemoryOrder)
{
    const fs::path dir = test::scratchDir("dicom-hand-built");
    const io::RawImage image = io::readImage(writeHandBuilt(dir / "slice.dcm", {}));
    ASSERT_EQ(image.grid.dims, glm::ivec3(5, 3, 1));
    // From PS3.3 C.7.6.2.1.1, typed out: LPS column 0 = row cosine (0.6, 0.8, 0) x 0.5 (the
    // spacing between columns, PixelSpacing's second value); column 1 = column cosine
    // (-0.48, 0.36, -0.8) x 2 (between rows, the first); column 2 = row x column cosine
    // (-0.64, 0.48, 0.6) x SliceThickness 3; origin = IPP (10, -20, 30). RAS = diag(-1, -1, 1) LPS.
    const glm::dmat4 expected(glm::dvec4(-0.3, -0.4, 0.0, 0.0), glm::dvec4(0.96, -0.72, -1.6, 0.0),
                              glm::dvec4(1.92, -1.44, 1.8, 0.0),
                              glm::dvec4(-10.0, 20.0, 30.0, 1.0));
    expectMatrixNear(image.grid.worldFromVoxel, expected, 1e-9);
    // Column x = 4 of row y = 0 is voxel 4 (x fastest); (x = 2, y = 1) is 12.
    EXPECT_EQ(image.value(4), 1234.0);
    EXPECT_EQ(image.value(std::size_t(2 + 1 * 5)), 12.0);
    EXPECT_EQ(image.value(std::size_t(0 + 2 * 5)), 20.0);
}

TEST(DicomTest, Monochrome1IsInvertedWithinBitsStored)
{
    const fs::path dir = test::scratchDir("dicom-monochrome1");
    HandBuiltSlice slice;
    slice.photometric = "MONOCHROME1";
    slice.bitsStored = 12;
    const io::RawImage image = io::readImage(writeHandBuilt(dir / "slice.dcm", slice));
    EXPECT_EQ(image.value(4), 4095.0 - 1234.0);
    EXPECT_EQ(image.value(std::size_t(2 + 1 * 5)), 4095.0 - 12.0);
}

TEST(DicomTest, MalformedUnsignedShortsAndNegativeFramesAreRefused)
{
    const fs::path dir = test::scratchDir("dicom-bad-us");
    HandBuiltSlice slice;
    slice.rowsBytes = us(3) + us(3); // two values where Rows has one
    const fs::path file = writeHandBuilt(dir / "rows.dcm", slice);
    expectError([&] { io::readImage(file); }, "rows.dcm", "has no valid Rows (0028,0010)");
    const fs::path good = writeHandBuilt(dir / "good.dcm", {});
    expectError([&] { io::readImage(good, io::ImageReadOptions{-1, {}}); }, "good.dcm", "frame -1");
}

// Element lengths that run past the end of the file are refused before GDCM reads the file (it
// asserts on some damaged files and allocates what a damaged length says); a file named as
// another format is read as that format even with the DICM marker.
TEST(DicomTest, DamagedLengthsAreRefusedAndOtherFormatsKeepTheirReader)
{
    VOLCLIP_REQUIRE_PYDICOM_FILE(kPydicomFiles / "MR_small.dcm");
    const fs::path dir = test::scratchDir("dicom-damaged");
    std::ifstream in(kPydicomFiles / "MR_small.dcm", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 400u);
    // Cut inside the data set, well before the pixel data.
    std::ofstream(dir / "cut.dcm", std::ios::binary).write(bytes.data(), 400);
    expectError([&] { io::readImage(dir / "cut.dcm"); }, "cut.dcm", "damaged DICOM");
    // The first data set element's 2-byte length (explicit VR little endian) made huge.
    std::string huge = bytes;
    std::size_t at = 132;
    while (at + 8 <= huge.size() && huge[at] == 0x02 && huge[at + 1] == 0x00) {
        const std::string vr = huge.substr(at + 4, 2);
        const bool longForm = vr == "OB" || vr == "UN" || vr == "SQ" || vr == "UT" || vr == "OW";
        const std::size_t length = longForm ? std::size_t(std::uint8_t(huge[at + 8])) |
                                                  std::size_t(std::uint8_t(huge[at + 9])) << 8
                                            : std::size_t(std::uint8_t(huge[at + 6])) |
                                                  std::size_t(std::uint8_t(huge[at + 7])) << 8;
        at += (longForm ? 12 : 8) + length;
    }
    ASSERT_LT(at + 8, huge.size());
    huge[at + 6] = char(0xff);
    huge[at + 7] = char(0x7f);
    std::ofstream(dir / "huge.dcm", std::ios::binary) << huge;
    expectError([&] { io::readImage(dir / "huge.dcm"); }, "huge.dcm",
                "bytes, the file (truncated?) has");
    // The DICM marker in a .mha: a MetaImage error, not a DICOM one.
    std::ofstream(dir / "marker.mha", std::ios::binary) << bytes;
    try {
        io::readImage(dir / "marker.mha");
        ADD_FAILURE() << "marker.mha was read";
    } catch (const volclip::Error& e) {
        EXPECT_EQ(std::string(e.what()).find("DICOM"), std::string::npos) << e.what();
    }
}
