// FreeSurfer MGH/MGZ volumes: nibabel's own test file, files nibabel writes during the run
// (ch2 and aal with an oblique Mdc, anisotropic voxels and a non-trivial c_ras), what volclip
// writes read back by nibabel, hand-made headers (no goodRASflag, bad input), and the
// FreeSurferColorLUT rule of label tables.

#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/RawImage.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

namespace fs = std::filesystem;

namespace volclip::test {
namespace {

using io::RawImage;
using io::ScalarType;

const fs::path kNibabelTestMgz = "/usr/lib/python3/dist-packages/nibabel/tests/data/test.mgz";

/// What nibabel reads of an image, as the dump script below writes it: the shape, the affine
/// (row-major 4x4) and every value (x fastest, then frames).
struct NibabelView {
    std::vector<int> shape;
    glm::dmat4 affine{1.0};
    std::vector<double> values;
};

/// Python that writes what nibabel reads of `image` to `out`.
std::string dumpScript(const fs::path& image, const fs::path& out)
{
    return "import nibabel as nib, numpy as np\n"
           "img = nib.load('" +
           image.string() +
           "')\n"
           "data = np.asanyarray(img.dataobj)\n"
           "with open('" +
           out.string() +
           "', 'w') as f:\n"
           "    f.write(' '.join(str(s) for s in data.shape) + '\\n')\n"
           "    f.write(' '.join(repr(float(v)) for v in img.affine.ravel()) + '\\n')\n"
           "    f.write(' '.join(repr(float(v)) for v in data.ravel(order='F')) + '\\n')\n";
}

NibabelView readDump(const fs::path& path)
{
    std::ifstream in(path);
    NibabelView view;
    std::string line;
    std::getline(in, line);
    std::istringstream shape(line);
    for (int s; shape >> s;) view.shape.push_back(s);
    std::getline(in, line);
    std::istringstream affine(line);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) affine >> view.affine[c][r];
    std::getline(in, line);
    std::istringstream values(line);
    for (double v; values >> v;) view.values.push_back(v);
    return view;
}

std::optional<NibabelView> nibabelView(const fs::path& dir, const fs::path& image)
{
    const fs::path out = dir / "nibabel-dump.txt";
    if (!runPython(dir, dumpScript(image, out))) return std::nullopt;
    return readDump(out);
}

void expectAffineNear(const glm::dmat4& actual, const glm::dmat4& expected, double tolerance)
{
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_NEAR(actual[c][r], expected[c][r], tolerance) << "row " << r << " column " << c;
}

TEST(MghTest, NibabelsTestFileReadsAsNibabelReadsIt)
{
    VOLCLIP_REQUIRE_FILE(kNibabelTestMgz, "python3-nibabel");
    VOLCLIP_REQUIRE_NIBABEL();
    const auto dir = scratchDir("MghNibabelTestFile");
    const auto view = nibabelView(dir, kNibabelTestMgz);
    ASSERT_TRUE(view);
    ASSERT_EQ(view->shape.size(), 4u);
    const int frames = view->shape[3];
    ASSERT_EQ(frames, 2);
    std::size_t at = 0;
    for (int frame = 0; frame < frames; ++frame) {
        const RawImage raw = io::readImage(kNibabelTestMgz, frame);
        EXPECT_EQ(raw.format, io::ImageFormat::Mgh);
        EXPECT_EQ(raw.type, ScalarType::Float32);
        EXPECT_EQ(raw.frames, frames);
        EXPECT_EQ(raw.grid.dims, glm::ivec3(view->shape[0], view->shape[1], view->shape[2]));
        expectAffineNear(raw.grid.worldFromVoxel, view->affine, 1e-4);
        for (std::size_t i = 0; i < raw.grid.voxelCount(); ++i, ++at) {
            ASSERT_LT(at, view->values.size());
            EXPECT_EQ(raw.value(i), view->values[at]) << "frame " << frame << " voxel " << i;
        }
    }
    EXPECT_EQ(at, view->values.size());
    expectError([] { (void)io::readImage(kNibabelTestMgz, 2); }, "test.mgz",
                "frame 2 asked for, the file has 2 frames (0 to 1)");
}

/// Python writing `<name>.mgz` and `<name>.nii.gz` of the mricron file `source`: the same voxels
/// (as int16 for ch2's uint8, to cover MGH short) under an oblique affine: 20 degrees about
/// (1, 2, 3), voxels 1 x 1.2 x 0.9 mm, and a c_ras far from 0. The affine goes to `<name>.txt`.
std::string obliqueScript(const fs::path& source, const fs::path& dir, const std::string& name,
                          const std::string& dtype)
{
    return "import nibabel as nib, numpy as np\n"
           "src = nib.load('" +
           source.string() +
           "')\n"
           "data = np.asanyarray(src.dataobj).astype(np." +
           dtype +
           ")\n"
           "axis = np.array([1.0, 2.0, 3.0]); axis /= np.linalg.norm(axis)\n"
           "t = np.radians(20.0)\n"
           "k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], "
           "0]])\n"
           "rot = np.eye(3) + np.sin(t) * k + (1 - np.cos(t)) * k.dot(k)\n"
           "affine = np.eye(4)\n"
           "affine[:3, :3] = rot.dot(np.diag([1.0, 1.2, 0.9]))\n"
           "affine[:3, 3] = [-71.5, -120.25, -60.0]\n"
           "nib.save(nib.MGHImage(data, affine), '" +
           (dir / (name + ".mgz")).string() +
           "')\n"
           "nib.save(nib.Nifti1Image(data, affine), '" +
           (dir / (name + ".nii.gz")).string() +
           "')\n"
           "img = nib.load('" +
           (dir / (name + ".mgz")).string() +
           "')\n"
           "open('" +
           (dir / (name + ".txt")).string() +
           "', 'w').write(' '.join(repr(float(v)) for v in img.affine.ravel()) + '\\n')\n";
}

glm::dmat4 readAffine(const fs::path& path)
{
    std::ifstream in(path);
    glm::dmat4 m(1.0);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) in >> m[c][r];
    return m;
}

TEST(MghTest, ObliqueCh2AndAalWrittenByNibabelMatchTheirNiftiTwins)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_NIBABEL();
    const auto dir = scratchDir("MghObliqueNibabel");
    for (const auto& [source, name, dtype, type] :
         {std::tuple{ch2, "ch2", "int16", ScalarType::Int16},
          std::tuple{aal, "aal", "uint8", ScalarType::UInt8}}) {
        SCOPED_TRACE(name);
        ASSERT_TRUE(runPython(dir, obliqueScript(source, dir, name, dtype)));
        const RawImage mgz = io::readImage(dir / (std::string(name) + ".mgz"));
        const RawImage nifti = io::readImage(dir / (std::string(name) + ".nii.gz"));
        EXPECT_EQ(mgz.type, type);
        EXPECT_EQ(mgz.grid.dims, nifti.grid.dims);
        expectAffineNear(mgz.grid.worldFromVoxel, readAffine(dir / (std::string(name) + ".txt")),
                         1e-4);
        expectAffineNear(mgz.grid.worldFromVoxel, nifti.grid.worldFromVoxel, 1e-4);
        // The c_ras is not 0: the volume's centre is away from the origin.
        EXPECT_GT(glm::length(mgz.grid.centreWorld()), 20.0);
        EXPECT_EQ(mgz.bytes, nifti.bytes);
    }
}

glm::dmat4 obliqueOrthogonal()
{
    glm::dmat4 m = glm::translate(glm::dmat4(1.0), glm::dvec3(12.5, -20.0, 31.0));
    m = glm::rotate(m, glm::radians(30.0), glm::dvec3(0.0, 0.0, 1.0));
    m = glm::rotate(m, glm::radians(-20.0), glm::dvec3(1.0, 0.0, 0.0));
    return glm::scale(m, glm::dvec3(-1.5, 2.0, 2.5));
}

template <typename T>
RawImage rampImage(ScalarType type, glm::ivec3 dims, double step, double offset)
{
    RawImage raw;
    raw.grid.dims = dims;
    raw.grid.worldFromVoxel = obliqueOrthogonal();
    raw.type = type;
    std::vector<T> values(raw.grid.voxelCount());
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = T(double(i) * step + offset);
    raw.bytes = bytesOf(values);
    return raw;
}

TEST(MghTest, WrittenFilesReadBackInVolclipAndNibabel)
{
    const auto dir = scratchDir("MghWriteRoundTrip");
    const bool nibabel = haveNibabel();
    const std::vector<RawImage> images = {
        rampImage<std::uint8_t>(ScalarType::UInt8, {5, 4, 3}, 3.0, 1.0),
        rampImage<std::int16_t>(ScalarType::Int16, {7, 3, 4}, 37.0, -900.0),
        rampImage<std::int32_t>(ScalarType::Int32, {3, 5, 2}, 100001.0, -70000.0),
        rampImage<float>(ScalarType::Float32, {4, 4, 4}, 0.25, -3.5),
        rampImage<std::uint16_t>(ScalarType::UInt16, {6, 2, 3}, 2000.0, 5.0)};
    int n = 0;
    for (const RawImage& written : images) {
        for (const char* extension : {".mgz", ".mgh", ".mgh.gz"}) {
            const fs::path path = dir / ("image" + std::to_string(n) + extension);
            SCOPED_TRACE(path.filename().string());
            io::writeImage(written, path);
            const RawImage read = io::readImage(path);
            EXPECT_EQ(read.format, io::ImageFormat::Mgh);
            EXPECT_EQ(read.grid.dims, written.grid.dims);
            expectAffineNear(read.grid.worldFromVoxel, written.grid.worldFromVoxel, 1e-4);
            ASSERT_EQ(read.grid.voxelCount(), written.grid.voxelCount());
            for (std::size_t i = 0; i < written.grid.voxelCount(); ++i)
                ASSERT_EQ(read.value(i), written.value(i)) << i;
            // uint16 has no MGH type: widened to int.
            EXPECT_EQ(read.type,
                      written.type == ScalarType::UInt16 ? ScalarType::Int32 : written.type);
            if (!nibabel || std::string(extension) == ".mgh.gz") continue;
            const auto view = nibabelView(dir, path);
            ASSERT_TRUE(view);
            EXPECT_EQ(view->shape, (std::vector<int>{written.grid.dims.x, written.grid.dims.y,
                                                     written.grid.dims.z}));
            expectAffineNear(view->affine, written.grid.worldFromVoxel, 1e-4);
            ASSERT_EQ(view->values.size(), written.grid.voxelCount());
            for (std::size_t i = 0; i < written.grid.voxelCount(); ++i)
                ASSERT_EQ(view->values[i], written.value(i)) << i;
        }
        ++n;
    }
    VOLCLIP_REQUIRE_NIBABEL();
}

TEST(MghTest, ScaledImagesAreWrittenAsFloatValues)
{
    const auto dir = scratchDir("MghWriteScaled");
    RawImage image = rampImage<std::int16_t>(ScalarType::Int16, {3, 3, 3}, 5.0, -20.0);
    image.slope = 0.5;
    image.intercept = 7.0;
    io::writeImage(image, dir / "scaled.mgz");
    const RawImage read = io::readImage(dir / "scaled.mgz");
    EXPECT_EQ(read.type, ScalarType::Float32);
    for (std::size_t i = 0; i < image.grid.voxelCount(); ++i)
        EXPECT_EQ(read.value(i), image.value(i)) << i;
}

TEST(MghTest, ShearedGridsAreRefused)
{
    const auto dir = scratchDir("MghWriteSheared");
    RawImage image = rampImage<std::uint8_t>(ScalarType::UInt8, {3, 3, 3}, 1.0, 0.0);
    image.grid.worldFromVoxel = glm::dmat4(1.0);
    image.grid.worldFromVoxel[1][0] = 0.5; // y steps also move along x
    expectError([&] { io::writeImage(image, dir / "sheared.mgz"); }, "sheared.mgz", "sheared");
    EXPECT_FALSE(fs::exists(dir / "sheared.mgz"));
    EXPECT_TRUE(fs::is_empty(dir));
}

/// A big-endian MGH header (284 bytes) with goodRASflag set: voxels `delta`, direction cosines
/// `mdc` (x_r x_a x_s y_r ...), centre `cras`.
Bytes mghHeader(std::array<std::int32_t, 4> dims, std::int32_t type, std::int16_t goodRas = 1,
                std::array<float, 3> delta = {1.0f, 1.2f, 0.9f},
                std::array<float, 9> mdc = {-1, 0, 0, 0, 0, -1, 0, 1, 0},
                std::array<float, 3> cras = {10.0f, -5.0f, 3.0f})
{
    Bytes h(284, 0);
    const auto put = [&](std::size_t at, auto value) {
        std::uint8_t raw[sizeof value];
        std::memcpy(raw, &value, sizeof value);
        for (std::size_t i = 0; i < sizeof value; ++i) h[at + i] = raw[sizeof value - 1 - i];
    };
    put(0, std::int32_t(1));
    for (std::size_t i = 0; i < 4; ++i) put(4 + 4 * i, dims[i]);
    put(20, type);
    put(28, goodRas);
    for (std::size_t i = 0; i < 3; ++i) put(30 + 4 * i, delta[i]);
    for (std::size_t i = 0; i < 9; ++i) put(42 + 4 * i, mdc[i]);
    for (std::size_t i = 0; i < 3; ++i) put(78 + 4 * i, cras[i]);
    return h;
}

TEST(MghTest, GeometryFollowsFreeSurfersVox2Ras)
{
    const auto dir = scratchDir("MghGeometry");
    // LIA, anisotropic: voxel (i, j, k) at Mdc * diag(delta) * ((i, j, k) - dims / 2) + c_ras.
    writeBytes(dir / "lia.mgh", concat(mghHeader({4, 6, 8, 1}, 0), Bytes(4 * 6 * 8, 7)));
    const RawImage lia = io::readImage(dir / "lia.mgh");
    const glm::dvec3 centre(lia.grid.worldFromVoxel * glm::dvec4(2.0, 3.0, 4.0, 1.0));
    EXPECT_NEAR(glm::length(centre - glm::dvec3(10.0, -5.0, 3.0)), 0.0, 1e-5);
    EXPECT_NEAR(lia.grid.worldFromVoxel[0][0], -1.0, 1e-6);
    EXPECT_NEAR(lia.grid.worldFromVoxel[1][2], -1.2, 1e-6);
    EXPECT_NEAR(lia.grid.worldFromVoxel[2][1], 0.9, 1e-6);
    EXPECT_EQ(lia.value(0), 7.0);
    // Without goodRASflag: FreeSurfer's default, 1 mm LIA about the origin, whatever the fields
    // hold.
    writeBytes(dir / "default.mgh", concat(mghHeader({4, 6, 8, 1}, 0, 0, {9, 9, 9},
                                                     {1, 0, 0, 0, 1, 0, 0, 0, 1}, {50, 50, 50}),
                                           Bytes(4 * 6 * 8, 1)));
    const RawImage fallback = io::readImage(dir / "default.mgh");
    glm::dmat4 expected(0.0);
    expected[0] = {-1, 0, 0, 0};
    expected[1] = {0, 0, -1, 0};
    expected[2] = {0, 1, 0, 0};
    expected[3] = {2, -4, 3, 1};
    expectAffineNear(fallback.grid.worldFromVoxel, expected, 1e-9);
    // Trailing tags are ignored; short data and several frames are read per frame.
    std::vector<std::int16_t> frames(2 * 24);
    for (std::size_t i = 0; i < frames.size(); ++i) frames[i] = std::int16_t(i * 3);
    Bytes data = bytesOf(frames);
    for (std::size_t i = 0; i < data.size(); i += 2) std::swap(data[i], data[i + 1]);
    writeBytes(
        dir / "frames.mgz",
        deflateBytes(concat(concat(mghHeader({2, 3, 4, 2}, 4), data), Bytes(60, 'x')), true));
    const RawImage second = io::readImage(dir / "frames.mgz", 1);
    EXPECT_EQ(second.frames, 2);
    EXPECT_EQ(second.type, ScalarType::Int16);
    EXPECT_EQ(second.value(0), 72.0);
    EXPECT_EQ(second.value(23), 141.0);
}

TEST(MghTest, BadHeadersAndDataAreRefusedNamingTheFile)
{
    const auto dir = scratchDir("MghBadInput");
    const auto refuse = [&](const std::string& name, const Bytes& bytes,
                            const std::string& problem) {
        SCOPED_TRACE(name);
        writeBytes(dir / name, bytes);
        expectError([&] { (void)io::readImage(dir / name); }, name, problem);
    };
    const Bytes good = concat(mghHeader({4, 4, 4, 1}, 3), Bytes(4 * 64, 0));
    refuse("empty.mgh", {}, "too short");
    refuse("version.mgh", concat(Bytes{0, 0, 0, 2}, Bytes(300, 0)), "version 2, expected 1");
    refuse("header.mgh", Bytes(good.begin(), good.begin() + 100), "truncated");
    refuse("header.mgz", deflateBytes(Bytes(good.begin(), good.begin() + 100), true), "truncated");
    refuse("data.mgh", Bytes(good.begin(), good.end() - 1), "truncated");
    refuse("data.mgz", deflateBytes(Bytes(good.begin(), good.end() - 10), true), "truncated");
    refuse("type.mgh", concat(mghHeader({4, 4, 4, 1}, 6), Bytes(4 * 64, 0)),
           "unsupported MGH data type 6 (tensor");
    refuse("zero.mgh", mghHeader({4, 0, 4, 1}, 0), "each must be positive");
    refuse("huge.mgz", deflateBytes(mghHeader({100000, 100000, 100000, 1}, 0), true), "too large");
    // Under the voxel cap, but far more than the compressed stream can hold.
    refuse("big.mgz", deflateBytes(mghHeader({1024, 1024, 1024, 1}, 3), true),
           "more than the compressed file can hold");
    refuse("frames.mgh", mghHeader({4, 4, 4, 0}, 0), "invalid number of frames 0");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    refuse("nan.mgh",
           concat(mghHeader({4, 4, 4, 1}, 0, 1, {1, 1, 1}, {nan, 0, 0, 0, 1, 0, 0, 0, 1}),
                  Bytes(64, 0)),
           "non-finite geometry");
    refuse("spacing.mgh", concat(mghHeader({4, 4, 4, 1}, 0, 1, {1, 0, 1}), Bytes(64, 0)),
           "each must be positive");
    refuse(
        "singular.mgh",
        concat(mghHeader({4, 4, 4, 1}, 0, 1, {1, 1, 1}, {1, 0, 0, 1, 0, 0, 0, 0, 1}), Bytes(64, 0)),
        "singular direction cosines");
    writeBytes(dir / "one.mgh", concat(mghHeader({4, 4, 4, 1}, 0), Bytes(64, 0)));
    expectError([&] { (void)io::readImage(dir / "one.mgh", 1); }, "one.mgh",
                "frame 1 asked for, the file has 1 frame");
}

/// Sets FREESURFER_HOME for the life of the object, then restores it.
class FreeSurferHome {
public:
    explicit FreeSurferHome(const std::optional<fs::path>& home)
    {
        if (const char* old = std::getenv("FREESURFER_HOME")) old_ = old;
        if (home)
            ::setenv("FREESURFER_HOME", home->c_str(), 1);
        else
            ::unsetenv("FREESURFER_HOME");
    }
    ~FreeSurferHome()
    {
        if (old_)
            ::setenv("FREESURFER_HOME", old_->c_str(), 1);
        else
            ::unsetenv("FREESURFER_HOME");
    }

private:
    std::optional<std::string> old_;
};

TEST(MghTest, FreeSurferLabelMapsUseFreeSurferColorLut)
{
    const auto dir = scratchDir("MghColorLut");
    const fs::path home = dir / "freesurfer";
    fs::create_directories(home);
    // A few lines in FreeSurfer's own layout (written here: no FreeSurfer file is copied).
    writeText(home / "FreeSurferColorLUT.txt",
              "#$Id: a test table in FreeSurferColorLUT.txt's format $\n\n"
              "#No. Label Name:                            R   G   B   A\n\n"
              "0   Unknown                                 0   0   0   0\n"
              "17  Left-Hippocampus                        220 216 20  0\n"
              "53  Right-Hippocampus                       220 216 20  0\n"
              "1035 ctx-lh-insula                          255 192 32  0\n");
    RawImage labels = rampImage<std::uint8_t>(ScalarType::UInt8, {4, 4, 4}, 0.0, 17.0);
    io::writeImage(labels, dir / "aseg.mgz");
    io::writeImage(labels, dir / "aseg.nii.gz");
    {
        const FreeSurferHome set(home);
        const auto table = io::findLabelTableBeside(dir / "aseg.mgz");
        ASSERT_TRUE(table);
        ASSERT_EQ(table->entries.count(17), 1u);
        EXPECT_EQ(table->entries.at(17).name, "Left-Hippocampus");
        EXPECT_EQ(table->entries.at(17).colour, glm::u8vec3(220, 216, 20));
        EXPECT_EQ(table->entries.at(1035).name, "ctx-lh-insula");
        // Only FreeSurfer's own files: a NIfTI label map does not take it.
        EXPECT_FALSE(io::findLabelTableBeside(dir / "aseg.nii.gz"));
        // A table beside the label map wins.
        writeText(dir / "aseg.txt", "17 Hippocampus_L\n");
        const auto beside = io::findLabelTableBeside(dir / "aseg.mgz");
        ASSERT_TRUE(beside);
        EXPECT_EQ(beside->entries.at(17).name, "Hippocampus_L");
        fs::remove(dir / "aseg.txt");
    }
    {
        const FreeSurferHome unset(std::nullopt);
        EXPECT_FALSE(io::findLabelTableBeside(dir / "aseg.mgz"));
    }
    {
        const FreeSurferHome elsewhere(dir / "no-such-folder");
        EXPECT_FALSE(io::findLabelTableBeside(dir / "aseg.mgz"));
    }
}

} // namespace
} // namespace volclip::test
