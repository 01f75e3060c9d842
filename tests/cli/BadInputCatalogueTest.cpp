// The catalogue of bad input (docs/robustness.md), each case through the real binary: a clear
// message naming the file and the problem, exit code 2, no crash, and nothing written. Cases the
// program can still show (a 4D file, a volume too long for a 3D texture) render with a warning
// instead.

#include "BadInputCatalogue.h"
#include "DicomWriter.h"
#include "TestData.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <vector>

namespace fs = std::filesystem;
namespace test = volclip::test;

using namespace volclip::test::catalogue;
using volclip::test::CliRun;
using volclip::test::runVolclip;

TEST_F(BadInputCatalogueTest, TruncatedGzippedVolume)
{
    writeNifti(dir_ / "full.nii", {16, 16, 16}, 4, 16, ball());
    ASSERT_EQ(std::system(("gzip -f '" + (dir_ / "full.nii").string() + "'").c_str()), 0);
    std::ifstream in(dir_ / "full.nii.gz", std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir_ / "cut.nii.gz", std::ios::binary)
        .write(bytes.data(), long(bytes.size() / 2));
    expectRefused("render --volume cut.nii.gz --output out.png", "cut.nii.gz", "truncated");
}

/// A FreeSurfer MGH header (big-endian, 284 bytes, goodRASflag set, 1 mm LIA) of `dims` voxels
/// of MGH `type`.
std::vector<char> mghHeader(std::vector<std::int32_t> dims, std::int32_t type)
{
    std::vector<char> h(284, 0);
    const auto put = [&](std::size_t at, auto value) {
        char raw[sizeof value];
        std::memcpy(raw, &value, sizeof value);
        for (std::size_t i = 0; i < sizeof value; ++i) h[at + i] = raw[sizeof value - 1 - i];
    };
    put(0, std::int32_t(1));
    for (std::size_t i = 0; i < 3; ++i) put(4 + 4 * i, dims[i]);
    put(16, std::int32_t(1));
    put(20, type);
    put(28, std::int16_t(1));
    const float geometry[12] = {1, 1, 1, -1, 0, 0, 0, 0, -1, 0, 1, 0};
    for (std::size_t i = 0; i < 12; ++i) put(30 + 4 * i, geometry[i]);
    return h;
}

TEST_F(BadInputCatalogueTest, BadMghVolumes)
{
    const auto write = [&](const std::string& name, std::vector<char> bytes) {
        std::ofstream(dir_ / name, std::ios::binary).write(bytes.data(), long(bytes.size()));
    };
    std::vector<char> full = mghHeader({16, 16, 16}, 4);
    std::vector<char> voxels = ball();
    for (std::size_t i = 0; i < voxels.size(); i += 2) std::swap(voxels[i], voxels[i + 1]);
    full.insert(full.end(), voxels.begin(), voxels.end());
    write("full.mgh", full);
    ASSERT_EQ(std::system(("gzip -f '" + (dir_ / "full.mgh").string() + "'").c_str()), 0);
    std::ifstream in(dir_ / "full.mgh.gz", std::ios::binary);
    const std::string gzipped((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir_ / "cut.mgz", std::ios::binary)
        .write(gzipped.data(), long(gzipped.size() / 2));
    expectRefused("render --volume cut.mgz --output out.png", "cut.mgz", "truncated");
    write("short.mgh", std::vector<char>(full.begin(), full.begin() + 200));
    expectRefused("render --volume short.mgh --output out.png", "short.mgh",
                  "truncated: expected 284 bytes of MGH header");
    std::vector<char> tensor = mghHeader({16, 16, 16}, 6);
    tensor.resize(284 + 16 * 16 * 16 * 4);
    write("tensor.mgh", tensor);
    expectRefused("render --volume tensor.mgh --output out.png", "tensor.mgh",
                  "unsupported MGH data type 6");
    // 100000^3 voxels: refused from the header, before anything is allocated.
    write("vast.mgh", mghHeader({100000, 100000, 100000}, 0));
    expectRefused("render --volume vast.mgh --output out.png", "vast.mgh", "too large");
    expectRefused("info vast.mgh", "vast.mgh", "too large");
}

TEST_F(BadInputCatalogueTest, DimensionsNeedingMoreMemoryThanThereIs)
{
    // 32767^3 int16 voxels (70 TB): refused from the header, before anything is allocated.
    writeNifti(dir_ / "vast.nii", {32767, 32767, 32767}, 4, 16, {});
    expectRefused("render --volume vast.nii --output out.png", "vast.nii", "too large");
    // Under the voxel cap, but 8 GiB of float64 with the process allowed 1 GiB (ulimit -d):
    // a sparse file, so the size is real and the check is the memory one (the decoded-size
    // limit raised past it).
    writeNifti(dir_ / "big.nii", {1024, 1024, 1024}, 64, 64, {});
    fs::resize_file(dir_ / "big.nii", 352 + 1024ull * 1024ull * 1024ull * 8ull);
    expectRefused("render --volume big.nii --output out.png", "big.nii",
                  "more than the 1.0 GiB of memory",
                  "VOLCLIP_MAX_MEMORY=100G sh -c 'ulimit -d 1048576 && exec \"$0\" \"$@\"'");
    fs::remove(dir_ / "big.nii");
}

TEST_F(BadInputCatalogueTest, NanAndInfIntensities)
{
    for (const float bad :
         {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        std::vector<float> values(16 * 16 * 16, 100.0f);
        values[1234] = bad;
        writeNifti(dir_ / "float.nii", {16, 16, 16}, 16, 32, bytesOf(values));
        expectRefused("render --volume float.nii --output out.png", "float.nii", "NaN or Inf");
    }
}

TEST_F(BadInputCatalogueTest, ZeroOrNegativeSpacing)
{
    for (const float spacing : {0.0f, -1.0f}) {
        writeNifti(dir_ / "flat.nii", {16, 16, 16}, 4, 16, ball(), {1.0f, spacing, 1.0f});
        expectRefused("render --volume flat.nii --output out.png", "flat.nii",
                      "each must be positive");
    }
}

TEST_F(BadInputCatalogueTest, FourDimensionalVolumes)
{
    writeNifti(dir_ / "series.nii", {16, 16, 16, 3}, 4, 16, ball(16, 3));
    expectShownWithWarning("render --volume series.nii", "series.nii",
                           "has 3 frames (4D); showing frame 0");
    // A frame asked for: no warning; one the file lacks: refused.
    const CliRun run = runVolclip(dir_, "render --volume series.nii --frame 2 --output out.png");
    EXPECT_EQ(run.exitCode, 0) << run.err;
    EXPECT_EQ(run.err, "");
    fs::remove(dir_ / "out.png");
    expectRefused("render --volume series.nii --frame 3 --output out.png", "series.nii",
                  "frame 3 asked for, the file has 3 frames (0 to 2)");
}

TEST_F(BadInputCatalogueTest, LabelMapOutsideTheVolume)
{
    // The label map's sform puts it a metre away from the volume.
    writeNifti(dir_ / "far.nii", {16, 16, 16}, 4, 16, ball());
    {
        std::fstream file(dir_ / "far.nii", std::ios::in | std::ios::out | std::ios::binary);
        std::vector<char> h(352);
        file.read(h.data(), 352);
        put16(h, 254, 1); // sform_code
        const float rows[12] = {1, 0, 0, 1000, 0, 1, 0, 1000, 0, 0, 1, 1000};
        std::memcpy(&h[280], rows, sizeof rows);
        file.seekp(0);
        file.write(h.data(), 352);
    }
    expectRefused("render --volume head.nii --labels far.nii --clip-labels 1 --output out.png",
                  "far.nii", "does not overlap the volume's");
}

TEST_F(BadInputCatalogueTest, LabelTableWithDuplicateIds)
{
    writeNifti(dir_ / "labels.nii", {16, 16, 16}, 4, 16, ball());
    std::ofstream(dir_ / "table.txt") << "1 Left\n2 Right\n1 Again\n";
    expectRefused("render --volume head.nii --labels labels.nii --label-table table.txt --tags on "
                  "--output out.png",
                  "table.txt", "label 1 is listed twice");
}

TEST_F(BadInputCatalogueTest, MeshWithHolesAndEmptyMesh)
{
    std::ofstream(dir_ / "open.obj")
        << "v 0 0 0\nv 10 0 0\nv 0 10 0\nv 0 0 10\nf 1 3 2\nf 1 2 4\nf 1 4 3\n";
    expectRefused("render --volume head.nii --clip-mesh open.obj --output out.png", "open.obj",
                  "not closed");
    std::ofstream(dir_ / "empty.obj") << "";
    expectRefused("render --volume head.nii --clip-mesh empty.obj --output out.png", "empty.obj",
                  "no triangles");
}

namespace {

/// A FreeSurfer triangle surface (big-endian, no volume-info footer) of `corners` (x, y, z
/// each) and `faces` (three corners each).
std::string freeSurferSurface(const std::vector<float>& corners,
                              const std::vector<std::uint32_t>& faces)
{
    std::string bytes = "\xff\xff\xfe"
                        "created by test\n\n";
    bytes.reserve(bytes.size() + 8 + 4 * (corners.size() + faces.size()));
    const auto int32 = [&](std::uint32_t v) {
        for (int shift = 24; shift >= 0; shift -= 8) bytes.push_back(char(v >> shift));
    };
    int32(std::uint32_t(corners.size() / 3));
    int32(std::uint32_t(faces.size() / 3));
    for (float c : corners) {
        std::uint32_t bits;
        std::memcpy(&bits, &c, 4);
        int32(bits);
    }
    for (std::uint32_t index : faces) int32(index);
    return bytes;
}

const std::vector<float> kTetrahedronCorners = {0, 0, 0, 10, 0, 0, 0, 10, 0, 0, 0, 10};

/// A FreeSurfer triangle surface of a tetrahedron.
std::string freeSurferTetrahedron()
{
    return freeSurferSurface(kTetrahedronCorners, {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3});
}

/// An ASCII GIfTI tetrahedron; `pointRows` and `encoding` as its POINTSET array claims.
std::string giftiTetrahedron(const std::string& pointRows = "4",
                             const std::string& encoding = "ASCII")
{
    const std::string attributes = "ArrayIndexingOrder=\"RowMajorOrder\" Dimensionality=\"2\" "
                                   "Dim1=\"3\" Endian=\"LittleEndian\" ExternalFileName=\"\" "
                                   "ExternalFileOffset=\"\"";
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<GIFTI Version=\"1.0\" "
           "NumberOfDataArrays=\"2\">\n<DataArray Intent=\"NIFTI_INTENT_POINTSET\" "
           "DataType=\"NIFTI_TYPE_FLOAT32\" Encoding=\"" +
           encoding + "\" Dim0=\"" + pointRows + "\" " + attributes +
           "><Data>0 0 0 10 0 0 0 10 0 0 0 10</Data></DataArray>\n"
           "<DataArray Intent=\"NIFTI_INTENT_TRIANGLE\" DataType=\"NIFTI_TYPE_INT32\" "
           "Encoding=\"ASCII\" Dim0=\"4\" " +
           attributes + "><Data>0 2 1 0 1 3 0 3 2 1 2 3</Data></DataArray>\n</GIFTI>\n";
}

} // namespace

TEST_F(BadInputCatalogueTest, BadSurfaces)
{
    const std::string good = freeSurferTetrahedron();
    std::ofstream(dir_ / "lh.cut", std::ios::binary) << good.substr(0, good.size() - 7);
    expectRefused("render --volume head.nii --clip-mesh lh.cut --output out.png", "lh.cut",
                  "truncated");
    std::string counts = good;
    counts[std::string("\xff\xff\xfe"
                       "created by test\n\n")
               .size()] = '\x7f';
    std::ofstream(dir_ / "lh.counts", std::ios::binary) << counts;
    expectRefused("info lh.counts", "lh.counts", "bytes, the file has");

    const std::string gifti = giftiTetrahedron();
    std::ofstream(dir_ / "cut.surf.gii") << gifti.substr(0, gifti.size() / 2);
    expectRefused("info cut.surf.gii", "cut.surf.gii", "not a readable GIfTI file");
    std::ofstream(dir_ / "encoding.surf.gii") << giftiTetrahedron("4", "Base32");
    expectRefused("render --volume head.nii --clip-mesh encoding.surf.gii --output out.png",
                  "encoding.surf.gii", "GIfTI");
    std::ofstream(dir_ / "counts.surf.gii") << giftiTetrahedron("7");
    expectRefused("info counts.surf.gii", "counts.surf.gii", "GIfTI");
    std::ofstream(dir_ / "huge.surf.gii") << giftiTetrahedron("2000000000");
    expectRefused("voxelize --mesh huge.surf.gii --like head.nii --output field.nii",
                  "huge.surf.gii", "rows, more than");
    std::ofstream(dir_ / "big.surf.gii") << giftiTetrahedron("1000000");
    expectRefused("info big.surf.gii", "big.surf.gii", "bytes, the file has");
    // The good ones are read.
    std::ofstream(dir_ / "lh.good", std::ios::binary) << good;
    std::ofstream(dir_ / "good.surf.gii") << gifti;
    const CliRun run = runVolclip(dir_, "info lh.good good.surf.gii");
    EXPECT_EQ(run.exitCode, 0) << run.err;
    EXPECT_NE(run.out.find("closed      yes"), std::string::npos) << run.out;
}

TEST_F(BadInputCatalogueTest, HostileSurfaces)
{
    // 20 MB in an attribute, a comment or metadata text of a GIfTI: refused on one line from
    // its first megabyte, whichever command reads it.
    const std::string big(std::size_t(20) << 20, 'x');
    std::string attribute = giftiTetrahedron();
    attribute.insert(attribute.find("<DataArray ") + 11, "Foo=\"" + big + "\" ");
    std::ofstream(dir_ / "attribute.surf.gii") << attribute;
    expectRefused("info attribute.surf.gii", "attribute.surf.gii",
                  "the value of attribute 'Foo' of <DataArray> has 20971520 bytes");
    expectRefused("voxelize --mesh attribute.surf.gii --like head.nii --output field.nii",
                  "attribute.surf.gii", "at most 1 MiB");
    std::string comment = giftiTetrahedron();
    comment.insert(comment.find("<DataArray "), "<!--" + big + "-->");
    std::ofstream(dir_ / "comment.surf.gii") << comment;
    expectRefused("info --json comment.surf.gii", "comment.surf.gii",
                  "a comment of 20971527 bytes");
    std::string value = giftiTetrahedron();
    value.insert(value.find("<DataArray "),
                 "<MetaData><MD><Name>n</Name><Value>" + big + "</Value></MD></MetaData>");
    std::ofstream(dir_ / "value.surf.gii") << value;
    expectRefused("info value.surf.gii", "value.surf.gii", "the text of <Value>");
    // A newline in an attribute (a character reference survives XML's blanking of newlines):
    // escaped, so the message stays one line.
    std::ofstream(dir_ / "newline.surf.gii") << giftiTetrahedron("4", "ASCII&#10;x");
    expectRefused("info newline.surf.gii", "newline.surf.gii",
                  "Encoding 'ASCII\\nx' is not a GIfTI encoding");
    // A volume-info footer of binary garbage: shown escaped and cut.
    std::string garbage = freeSurferTetrahedron();
    garbage += std::string("\0\0\0\x14", 4);
    for (int i = 0; i < 60; ++i) garbage += char((i * 37 + 11) % 256);
    std::ofstream(dir_ / "lh.garbage", std::ios::binary) << garbage << '\n';
    expectRefused("info lh.garbage", "lh.garbage", "volume-info footer: expected 'valid = ...'");
    const CliRun footer = runVolclip(dir_, "info lh.garbage");
    for (const char c : footer.err)
        EXPECT_TRUE(c == '\n' || (static_cast<unsigned char>(c) >= 0x20 && c != 0x7f))
            << "raw byte " << int(c) << " in " << footer.err;
    // An open surface without a footer: the refusal alone, no warning about its space first.
    std::ofstream(dir_ / "lh.open", std::ios::binary)
        << freeSurferSurface(kTetrahedronCorners, {0, 2, 1, 0, 1, 3, 0, 3, 2});
    expectRefused("voxelize --mesh lh.open --like head.nii --output field.nii", "lh.open",
                  "mesh is not closed");
}

TEST_F(BadInputCatalogueTest, SurfaceTooDenseToCheckForSelfIntersections)
{
    // 300 000 triangles of 10 mm stacked 0.0001 mm apart: described, with its crossings "not
    // checked" rather than the minutes a pair-by-pair check would take.
    std::vector<float> corners;
    std::vector<std::uint32_t> faces;
    for (std::uint32_t i = 0; i < 300000; ++i) {
        const float z = 1e-4f * float(i);
        corners.insert(corners.end(), {0, 0, z, 10, 0, z, 0, 10, z});
        faces.insert(faces.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    }
    std::ofstream(dir_ / "lh.stacked", std::ios::binary) << freeSurferSurface(corners, faces);
    const CliRun text = runVolclip(dir_, "info lh.stacked");
    EXPECT_EQ(text.exitCode, 0) << text.err;
    EXPECT_NE(text.out.find("crossings   self-intersections: not checked (too dense: "),
              std::string::npos)
        << text.out;
    const CliRun json = runVolclip(dir_, "info --json lh.stacked");
    EXPECT_EQ(json.exitCode, 0) << json.err;
    EXPECT_NE(json.out.find("\"self_intersections\":null"), std::string::npos) << json.out;
    EXPECT_NE(json.out.find("\"self_intersections_checked\":false"), std::string::npos) << json.out;
    EXPECT_NE(json.out.find("\"self_intersections_not_checked\":\"too dense: "), std::string::npos)
        << json.out;
    // A surface that can be checked keeps its count under the same key.
    std::ofstream(dir_ / "lh.good", std::ios::binary) << freeSurferTetrahedron();
    const CliRun good = runVolclip(dir_, "info --json lh.good");
    EXPECT_NE(good.out.find("\"self_intersections\":0"), std::string::npos) << good.out;
    EXPECT_NE(good.out.find("\"self_intersections_checked\":true"), std::string::npos) << good.out;
}

TEST_F(BadInputCatalogueTest, PresetPointingToMissingFiles)
{
    std::ofstream(dir_ / "scene.json") << R"({"volclip_preset": 1, "volume": "gone.nii.gz"})";
    expectRefused("render --preset scene.json --output out.png", "gone.nii.gz",
                  "volume: gone.nii.gz not found");
    std::ofstream(dir_ / "scene.json")
        << R"({"volclip_preset": 1, "volume": "head.nii", "labels": "gone.nii"})";
    expectRefused("render --preset scene.json --output out.png", "gone.nii",
                  "labels: gone.nii not found");
}

TEST_F(BadInputCatalogueTest, OutputPathsThatCannotBeWritten)
{
    expectRefused("render --volume head.nii --output missing/out.png", "missing", "does not exist");
    std::ofstream(dir_ / "plain.txt") << "a file, not a folder\n";
    expectRefused("render --volume head.nii --output plain.txt/out.png", "plain.txt",
                  "not a folder");
    expectRefused("render --volume head.nii --output /proc/out.png", "/proc/out.png",
                  "cannot write");
}

TEST_F(BadInputCatalogueTest, VolumeLongerThanA3DTexture)
{
    // 3000 voxels along x: past GL_MAX_3D_TEXTURE_SIZE of llvmpipe (and of the GL 4.5 minimum).
    std::vector<std::int16_t> values(3000 * 8 * 8);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = std::int16_t(100 + i % 3000 / 10);
    writeNifti(dir_ / "long.nii", {3000, 8, 8}, 4, 16, bytesOf(values));
    expectShownWithWarning("render --volume long.nii --zoom 8", "long.nii",
                           "downsampled to 1500x8x8");
}

TEST_F(BadInputCatalogueTest, NoOpenGlContext)
{
    // No EGL vendor library (as on a machine without Mesa's EGL): the message says what to install.
    expectRefused("render --volume head.nii --output out.png", "OpenGL", "apt-get install",
                  "__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent.json");
}

TEST_F(BadInputCatalogueTest, DicomThatIsNotOneGreyscaleVolume)
{
    // Two files of one series with different image sizes.
    test::DicomSeriesSpec spec;
    spec.dims = {8, 8, 2};
    spec.worldFromVoxel[2] = glm::dvec4(0, 0, 2, 0);
    spec.stored.assign(128, 500);
    fs::create_directories(dir_ / "mixed");
    test::writeDicomSeries(dir_ / "mixed", spec, "a");
    test::DicomSeriesSpec wider = spec;
    wider.dims = {9, 8, 1};
    wider.stored.assign(72, 500);
    wider.worldFromVoxel[3] = glm::dvec4(0, 0, 4, 1);
    test::writeDicomSeries(dir_ / "mixed", wider, "b");
    expectRefused("render --volume mixed --output out.png", "b000.dcm",
                  "image size 9x8 differs from a000.dcm's");
    // A slice cut short.
    fs::create_directories(dir_ / "cut");
    const auto files = test::writeDicomSeries(dir_ / "cut", spec);
    fs::resize_file(files[1], fs::file_size(files[1]) - 40);
    expectRefused("render --volume cut --output out.png", "slice001.dcm", "truncated");
    // A folder without DICOM files.
    fs::create_directories(dir_ / "notes");
    std::ofstream(dir_ / "notes" / "readme.txt") << "no images";
    expectRefused("render --volume notes --output out.png", "notes",
                  "a directory without DICOM files");
    // A colour image (pydicom's test data).
    const fs::path rgb =
        "/usr/lib/python3/dist-packages/pydicom/data/test_files/SC_rgb_small_odd.dcm";
    VOLCLIP_REQUIRE_FILE(rgb, "python3-pydicom");
    fs::copy_file(rgb, dir_ / "rgb.dcm");
    expectRefused("render --volume rgb.dcm --output out.png", "rgb.dcm", "colour image");
    expectRefused("info rgb.dcm", "rgb.dcm", "only greyscale (MONOCHROME1/2) is supported");
}

// DICOM files whose headers or compressed pixel data are damaged (issue 27): one line naming the
// file, exit code 2, no signal (GDCM's parser aborted on the first; its codecs' own words went
// raw to the terminal on the others, and now only inside the one line).
TEST_F(BadInputCatalogueTest, DamagedDicomHeadersAndPixelData)
{
    const fs::path pydicom = "/usr/lib/python3/dist-packages/pydicom/data/test_files";
    VOLCLIP_REQUIRE_FILE(pydicom / "ExplVR_LitEndNoMeta.dcm", "python3-pydicom");
    const auto edited = [&](const std::string& source, const std::string& name,
                            const std::string& marker, std::size_t offset,
                            const std::string& bytes) {
        std::ifstream in(pydicom / source, std::ios::binary);
        std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const std::size_t at = marker.empty() ? 0 : file.find(marker, 132);
        ASSERT_NE(at, std::string::npos) << source;
        file.replace(at + offset, bytes.size(), bytes);
        std::ofstream(dir_ / name, std::ios::binary) << file;
    };
    // The first element's length made 0xfff0, in a file without preamble and meta information.
    edited("ExplVR_LitEndNoMeta.dcm", "x.dcm", "", 6, "\xf0\xff");
    expectRefused("info x.dcm", "x.dcm", "damaged DICOM: element (0008,0005) says 65520 bytes");
    expectRefused("render --volume x.dcm --output out.png", "x.dcm", "damaged DICOM");
    // JPEG 2000 without its COD marker segment (its marker made 0xff99): OpenJPEG's reason.
    edited("MR_small_jp2klossless.dcm", "j2k.dcm", "\xff\x52", 1, "\x99");
    expectRefused("info j2k.dcm", "j2k.dcm", "j2k.dcm: cannot decode the JPEG 2000 pixel data (");
    // A JPEG scan header whose length says 2: libjpeg's reason.
    edited("JPGExtended.dcm", "jpeg.dcm", "\xff\xda", 2, std::string("\x00\x02", 2));
    expectRefused("info jpeg.dcm", "jpeg.dcm", "jpeg.dcm: cannot decode the JPEG pixel data (");
    // A JPEG-LS codestream whose size disagrees with the header's: refused before CharLS runs.
    edited("MR_small_jpeg_ls_lossless.dcm", "jls.dcm", "\xff\xf7", 8, "\x41");
    expectRefused("info jls.dcm", "jls.dcm",
                  "the JPEG-LS pixel data is 65x64, the header says 64x64");
}

/// `file` (written by writeNifti) placed by an sform at `offsetMm` along each axis, 1 mm voxels.
void moveBySform(const fs::path& file, float offsetMm)
{
    std::fstream out(file, std::ios::binary | std::ios::in | std::ios::out);
    const std::int16_t scannerAnatomical = 1;
    out.seekp(254);
    out.write(reinterpret_cast<const char*>(&scannerAnatomical), 2);
    for (int row = 0; row < 3; ++row) {
        float srow[4] = {0.0f, 0.0f, 0.0f, offsetMm};
        srow[row] = 1.0f;
        out.seekp(280 + 16 * row);
        out.write(reinterpret_cast<const char*>(srow), sizeof srow);
    }
}

TEST_F(BadInputCatalogueTest, OverlaysThatCannotBeShown)
{
    // The head's ball as an overlay, and as one a metre away; a 4D one; one of NaN alone.
    writeNifti(dir_ / "overlay.nii", {16, 16, 16}, 4, 16, ball());
    writeNifti(dir_ / "far.nii", {16, 16, 16}, 4, 16, ball());
    moveBySform(dir_ / "far.nii", 1000.0f);
    writeNifti(dir_ / "series.nii", {16, 16, 16, 2}, 4, 16, ball(16, 2));
    writeNifti(dir_ / "nan.nii", {16, 16, 16}, 16, 32,
               bytesOf(std::vector<float>(16 * 16 * 16, std::numeric_limits<float>::quiet_NaN())));
    std::ofstream(dir_ / "short.lut", std::ios::binary) << std::string(700, '\x20');
    std::ofstream(dir_ / "flat.csv") << "1,#ff0000\n1,#00ff00\n";
    const std::string render = "render --volume head.nii --size 32x32 --output out.png "
                               "--save-preset saved.json ";
    const std::string overlay = render + "--overlay overlay.nii ";

    expectRefused(render + "--overlay far.nii", "--overlay: far.nii",
                  "the overlay's grid (world box 999.5");
    expectRefused(render + "--overlay series.nii", "--overlay-frame: series.nii",
                  "has 2 frames: give its frame (0 to 1)");
    expectRefused(render + "--overlay series.nii --overlay-frame 2", "--overlay-frame: series.nii",
                  "frame 2 asked for, the file has 2 frames");
    expectRefused(render + "--overlay nan.nii", "--overlay: nan.nii", "has no value at all");
    expectRefused(overlay + "--overlay-threshold 5,3", "--overlay-threshold: overlay.nii",
                  "the low threshold 5 is above the high one 3");
    expectRefused(overlay + "--overlay-threshold nan", "--overlay-threshold: overlay.nii",
                  "the low threshold nan is outside 0 .. 1e30");
    expectRefused(overlay + "--overlay-threshold 1,nan", "--overlay-threshold",
                  "the high threshold nan");
    expectRefused(overlay + "--overlay-threshold 1,2,3", "--overlay-threshold 1,2,3",
                  "expected LOW, LOW,HIGH or ,HIGH");
    expectRefused(overlay + "--overlay-colours fire", "--overlay-colours",
                  "\"fire\" is neither a built-in colour map (hot, cool, viridis, red-yellow, "
                  "blue-green, grey) nor a colour table file");
    expectRefused(overlay + "--overlay-negative-colours short.lut",
                  "--overlay-negative-colours: short.lut", "this one has 700 bytes");
    expectRefused(overlay + "--overlay-colours flat.csv", "--overlay-colours: flat.csv",
                  "at least two distinct values");
    expectRefused(overlay + "--overlay-opacity 1.5", "--overlay-opacity: overlay.nii",
                  "1.5 is outside 0 .. 1");
    expectRefused(overlay + "--overlay-frame -1", "--overlay-frame: overlay.nii",
                  "frame -1 asked for");
    expectRefused(overlay + "--overlay overlay.nii --overlay-opacity 0.1 --overlay-opacity 0.2 "
                            "--overlay-opacity 0.3",
                  "--overlay-opacity", "given 3 times for 2 overlays");
    expectRefused(render + "--overlay-style on-top", "--overlay-style", "needs --overlay");
    expectRefused(render + "--overlay-unclipped", "--overlay-unclipped", "needs --overlay");
    expectRefused(overlay + "--overlay overlay.nii --overlay overlay.nii --overlay overlay.nii "
                            "--overlay overlay.nii",
                  "--overlay", "5 overlays: at most 4");
    expectRefused(render + "--overlay absent.nii", "absent.nii", "no such file");
}
