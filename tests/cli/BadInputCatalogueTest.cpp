// The catalogue of bad input (docs/robustness.md), each case through the real binary: a clear
// message naming the file and the problem, exit code 2, no crash, and nothing written. Cases the
// program can still show (a 4D file, a volume too long for a 3D texture) render with a warning
// instead.

#include "CliRun.h"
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

namespace {

using test::CliRun;
using test::runVolclip;

std::set<std::string> filesIn(const fs::path& folder)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
}

void put16(std::vector<char>& h, std::size_t at, std::int16_t v)
{
    std::memcpy(&h[at], &v, 2);
}
void putFloat(std::vector<char>& h, std::size_t at, float v)
{
    std::memcpy(&h[at], &v, 4);
}

/// A single-file NIfTI-1 (little endian, pixdim geometry) of `dims` (up to 4) voxels of
/// `datatype`, then `data` (which may be shorter or longer than the header says).
void writeNifti(const fs::path& path, std::vector<int> dims, std::int16_t datatype,
                std::int16_t bitpix, const std::vector<char>& data,
                std::vector<float> spacing = {1, 1, 1})
{
    std::vector<char> h(352, 0);
    const std::int32_t size = 348;
    std::memcpy(&h[0], &size, 4);
    put16(h, 40, std::int16_t(dims.size()));
    for (std::size_t i = 0; i < 7; ++i)
        put16(h, 42 + 2 * i, std::int16_t(i < dims.size() ? dims[i] : 1));
    put16(h, 70, datatype);
    put16(h, 72, bitpix);
    putFloat(h, 76, 1.0f);
    for (std::size_t i = 0; i < 3; ++i) putFloat(h, 80 + 4 * i, spacing[i]);
    putFloat(h, 108, 352.0f);
    putFloat(h, 112, 1.0f);
    std::memcpy(&h[344], "n+1\0", 4);
    std::ofstream out(path, std::ios::binary);
    out.write(h.data(), long(h.size()));
    out.write(data.data(), long(data.size()));
}

template <typename T>
std::vector<char> bytesOf(const std::vector<T>& values)
{
    std::vector<char> bytes(values.size() * sizeof(T));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
}

/// A 16^3 int16 head-like blob: 0 outside a ball, 800 inside.
std::vector<char> ball(int n = 16, int frames = 1)
{
    std::vector<std::int16_t> values;
    for (int f = 0; f < frames; ++f)
        for (int z = 0; z < n; ++z)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const double r = std::hypot(x - n / 2.0, y - n / 2.0, z - n / 2.0);
                    values.push_back(std::int16_t(r < n / 3.0 ? 800 + 50 * f : 0));
                }
    return bytesOf(values);
}

class BadInputCatalogueTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = test::scratchDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
        writeNifti(dir_ / "head.nii", {16, 16, 16}, 4, 16, ball());
    }

    /// Exit code 2, one line on stderr naming `file` and `problem`, and no file added to the
    /// folder (no output, no temporary left behind); inputs unchanged.
    void expectRefused(const std::string& arguments, const std::string& file,
                       const std::string& problem, const std::string& prefix = "")
    {
        SCOPED_TRACE(arguments);
        const std::set<std::string> before = filesIn(dir_);
        const CliRun run = runVolclip(dir_, arguments, prefix);
        EXPECT_EQ(run.exitCode, 2) << run.err;
        EXPECT_NE(run.err.find(file), std::string::npos) << run.err;
        EXPECT_NE(run.err.find(problem), std::string::npos) << run.err;
        EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
        EXPECT_EQ(filesIn(dir_), before);
    }

    /// Exit code 0, a warning naming `file` and `problem`, and the picture written.
    void expectShownWithWarning(const std::string& arguments, const std::string& file,
                                const std::string& problem)
    {
        SCOPED_TRACE(arguments);
        fs::remove(dir_ / "out.png");
        const CliRun run = runVolclip(dir_, arguments + " --output out.png");
        EXPECT_EQ(run.exitCode, 0) << run.err;
        EXPECT_NE(run.err.find("warning: " + file), std::string::npos) << run.err;
        EXPECT_NE(run.err.find(problem), std::string::npos) << run.err;
        EXPECT_TRUE(fs::exists(dir_ / "out.png"));
        fs::remove(dir_ / "out.png");
    }

    fs::path dir_;
};

} // namespace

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

/// A FreeSurfer triangle surface of a tetrahedron (big-endian).
std::string freeSurferTetrahedron()
{
    std::string bytes = "\xff\xff\xfe"
                        "created by test\n\n";
    const auto int32 = [&](std::uint32_t v) {
        for (int shift = 24; shift >= 0; shift -= 8) bytes.push_back(char(v >> shift));
    };
    int32(4);
    int32(4);
    const float corners[4][3] = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
    for (const auto& corner : corners)
        for (float c : corner) {
            std::uint32_t bits;
            std::memcpy(&bits, &c, 4);
            int32(bits);
        }
    for (std::uint32_t index : {0u, 2u, 1u, 0u, 1u, 3u, 0u, 3u, 2u, 1u, 2u, 3u}) int32(index);
    return bytes;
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
