#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/NiftiWriter.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/ReadLimits.h"
#include "volclip/io/Volume.h"

#include <gtest/gtest.h>

#include <sys/resource.h>

#include <limits>

namespace volclip::test {
namespace {

namespace fs = std::filesystem;
using io::RawImage;
using io::ScalarType;

RawImage cube(int n, ScalarType type)
{
    RawImage raw;
    raw.grid.dims = glm::ivec3(n);
    raw.type = type;
    raw.bytes.resize(raw.grid.voxelCount() * io::scalarTypeSize(type));
    for (std::size_t i = 0; i < raw.bytes.size(); ++i) raw.bytes[i] = std::uint8_t((i * 131) >> 3);
    return raw;
}

TEST(BadInputTest, TruncatedGzipFileSaysTruncated)
{
    const auto dir = scratchDir("BadTruncatedGz");
    io::writeNifti(cube(40, ScalarType::Int16), dir / "whole.nii.gz");
    Bytes bytes = readBytes(dir / "whole.nii.gz");
    bytes.resize(bytes.size() / 2);
    const auto path = dir / "half.nii.gz";
    writeBytes(path, bytes);
    expectError([&] { io::readImage(path); }, path.string(), "truncated");
}

TEST(BadInputTest, TruncatedRealFile)
{
    VOLCLIP_REQUIRE_MRICRON(real, "ch2.nii.gz");
    const auto dir = scratchDir("BadTruncatedReal");
    Bytes bytes = readBytes(real);
    bytes.resize(bytes.size() / 2);
    const auto path = dir / "ch2-half.nii.gz";
    writeBytes(path, bytes);
    expectError([&] { io::readVolume(path); }, path.string(), "truncated: expected 7109137 bytes");
}

TEST(BadInputTest, TruncatedPlainFileSaysHowMuch)
{
    const auto dir = scratchDir("BadTruncatedPlain");
    const auto path = dir / "short.nii";
    writeBytes(path, concat(nifti1Header(10, 10, 10, 2, false).bytes(), Bytes(1000, 7)));
    EXPECT_EQ(io::readImage(path).bytes, Bytes(1000, 7));
    writeBytes(path, concat(nifti1Header(10, 10, 20, 2, false).bytes(), Bytes(1000, 7)));
    expectError([&] { io::readImage(path); }, path.string(),
                "expected 2000 bytes of voxel data, got 1000");
}

TEST(BadInputTest, GarbageIsNotAnImage)
{
    const auto dir = scratchDir("BadGarbage");
    Bytes garbage(5000);
    for (std::size_t i = 0; i < garbage.size(); ++i) garbage[i] = std::uint8_t(i * 7919 >> 5);
    for (const char* name : {"g.nii", "g.hdr", "g.nrrd", "g.mha"}) {
        writeBytes(dir / name, garbage);
        expectError([&] { io::readImage(dir / name); }, (dir / name).string(), "not a");
    }
    // Valid gzip magic, corrupt deflate data.
    Bytes fakeGzip{0x1f, 0x8b, 8, 0, 0, 0, 0, 0, 0, 3};
    fakeGzip.insert(fakeGzip.end(), garbage.begin(), garbage.end());
    writeBytes(dir / "z.nii.gz", fakeGzip);
    expectError([&] { io::readImage(dir / "z.nii.gz"); }, "z.nii.gz", "corrupt");
    writeBytes(dir / "empty.nii", {});
    expectError([&] { io::readImage(dir / "empty.nii"); }, "empty.nii", "not a NIfTI");
}

TEST(BadInputTest, UnknownExtensionMissingFileAndDirectory)
{
    const auto dir = scratchDir("BadPaths");
    writeText(dir / "image.foo", "x");
    expectError([&] { io::readImage(dir / "image.foo"); }, "image.foo", "supported: .nii");
    expectError([&] { io::readImage(dir / "absent.nii.gz"); }, "absent.nii.gz", "no such file");
    fs::create_directories(dir / "folder.nii");
    expectError([&] { io::readImage(dir / "folder.nii"); }, "folder.nii", "directory");
}

TEST(BadInputTest, AbsurdDimensionsAreRefusedBeforeAllocating)
{
    const auto dir = scratchDir("BadDims");
    const auto huge = dir / "huge.nii";
    writeBytes(huge, concat(nifti1Header(32767, 32767, 32767, 64, false).bytes(), Bytes(16, 0)));
    expectError([&] { io::readImage(huge); }, huge.string(), "too large");
    // Allowed voxel count, but far more data than a small gzip file can inflate to.
    const auto lying = dir / "lying.nii.gz";
    writeBytes(
        lying,
        deflateBytes(concat(nifti1Header(1000, 1000, 1000, 2, false).bytes(), Bytes(64, 0)), true));
    expectError([&] { io::readImage(lying); }, lying.string(), "truncated or corrupt");
    const auto negative = dir / "negative.nii";
    writeBytes(negative, concat(nifti1Header(4, -4, 4, 2, false).bytes(), Bytes(64, 0)));
    expectError([&] { io::readImage(negative); }, negative.string(), "invalid dimensions");
    const auto nrrd = dir / "huge.nrrd";
    writeText(nrrd, "NRRD0004\ntype: double\ndimension: 3\nsizes: 4000000000 4000000000 "
                    "4000000000\nencoding: raw\n\n");
    expectError([&] { io::readImage(nrrd); }, nrrd.string(), "too large");
}

TEST(BadInputTest, DataLargerThanTheMemoryAllowedIsRefusedBeforeAllocating)
{
#if defined(__SANITIZE_ADDRESS__)
    GTEST_SKIP() << "AddressSanitizer's own allocations do not run under a lowered RLIMIT_DATA";
#else
    // A file as large as its header says, with more voxel data than the process may have:
    // sparse, so it takes no disk. Allocating would succeed (Linux overcommits) and the process
    // be killed while reading; it must be refused first. The memory the process may have is
    // lowered to 1 GiB (ulimit -d) for the read; the machine's physical memory counts alike.
    const auto dir = scratchDir("BadMemory");
    const auto path = dir / "vast.nii";
    writeBytes(path, nifti1Header(1024, 1024, 256, 64, false).bytes()); // float64: 2 GiB
    std::filesystem::resize_file(path, 352 + 1024ull * 1024ull * 256ull * 8ull);
    rlimit before{};
    ASSERT_EQ(getrlimit(RLIMIT_DATA, &before), 0);
    rlimit lowered = before;
    lowered.rlim_cur = std::min<rlim_t>(before.rlim_max, rlim_t(1) << 30);
    ASSERT_EQ(setrlimit(RLIMIT_DATA, &lowered), 0);
    std::string message;
    try {
        // Past the decoded-size limit too: raised, so that the machine's limit is what refuses.
        io::ReadLimits limits;
        limits.maxDecodedBytes = std::uint64_t(1) << 40;
        const io::ScopedReadLimits raised(limits);
        io::readImage(path);
    } catch (const volclip::Error& e) {
        message = e.what();
    }
    setrlimit(RLIMIT_DATA, &before);
    std::filesystem::remove(path);
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("needs 2.0 GiB, more than the 1.0 GiB of memory this process may use"),
              std::string::npos)
        << message;
#endif
}

TEST(BadInputTest, UnsupportedDatatypeIsNamed)
{
    const auto dir = scratchDir("BadDatatype");
    const auto path = dir / "rgb.nii";
    writeBytes(path, concat(nifti1Header(2, 2, 2, 128, false).bytes(), Bytes(24, 0)));
    expectError([&] { io::readImage(path); }, path.string(), "unsupported datatype 128 (rgb24)");
}

TEST(BadInputTest, ZeroPixdimWithoutTransformIsRefused)
{
    const auto dir = scratchDir("BadPixdim");
    const auto path = dir / "zero.nii";
    HeaderWriter h = nifti1Header(2, 2, 2, 2, false);
    h.put<float>(84, 0.0f);
    writeBytes(path, concat(h.bytes(), Bytes(8, 0)));
    expectError([&] { io::readImage(path); }, path.string(), "pixdim");
}

TEST(BadInputTest, NanVolumeAndBadLabelFilesNameTheFile)
{
    const auto dir = scratchDir("BadValues");
    RawImage floats;
    floats.grid.dims = {2, 2, 1};
    floats.type = ScalarType::Float32;
    floats.bytes = bytesOf(std::vector<float>{1.0f, std::numeric_limits<float>::quiet_NaN(), 2, 3});
    io::writeNifti(floats, dir / "nan.nii.gz");
    expectError([&] { io::readVolume(dir / "nan.nii.gz"); }, (dir / "nan.nii.gz").string(), "NaN");

    floats.bytes = bytesOf(std::vector<float>{1.0f, 2.0f, 2.5f, 3.0f});
    io::writeNifti(floats, dir / "half.nii");
    expectError([&] { io::readLabelMap(dir / "half.nii"); }, (dir / "half.nii").string(),
                "non-integral");

    RawImage shorts;
    shorts.grid.dims = {2, 1, 1};
    shorts.type = ScalarType::Int16;
    shorts.bytes = bytesOf(std::vector<std::int16_t>{4, -3});
    io::writeNifti(shorts, dir / "negative.nii");
    expectError([&] { io::readLabelMap(dir / "negative.nii"); }, (dir / "negative.nii").string(),
                "negative label value -3");
}

// Malformed PLY that OpenMesh's PLY reader mishandles (the mesh fuzzer's cases): an element
// line that would loop forever growing memory, a property before any element, a header without
// end_header, and counts from the file that must not be reserved or looped over as given.
TEST(BadInputTest, MalformedPlyIsRefused)
{
    const auto dir = scratchDir("BadPly");
    const auto expectRefused = [&](const std::string& name, const Bytes& bytes,
                                   const std::string& mention) {
        writeBytes(dir / name, bytes);
        expectError([&] { io::readMesh(dir / name); }, (dir / name).string(), mention);
    };
    const std::string vertices = "element vertex 3\nproperty float x\nproperty float y\n"
                                 "property float z\n";
    const std::string faces = "element face 1\nproperty list uchar int vertex_indices\n";
    const std::string data = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    expectRefused("count.ply",
                  textBytes("ply\nformat ascii 1.0\n" + vertices +
                            "element fa ec\nproperty list uchar int vertex_indices\n"
                            "end_header\n" +
                            data),
                  "expected 'element NAME COUNT'");
    expectRefused("orphan.ply",
                  textBytes("ply\nformat binary_little_endian 1.0\nproperty float x\n" + vertices +
                            faces + "end_header\n"),
                  "a property before any element");
    expectRefused("endless.ply", textBytes("ply\nformat ascii 1.0\n" + vertices), "no end_header");
    expectRefused("vertices.ply",
                  textBytes("ply\nformat ascii 1.0\nelement vertex 4000000000\n"
                            "property float x\nproperty float y\nproperty float z\n" +
                            faces + "end_header\n" + data),
                  "claims 4000000000 entries");
    // A binary face whose int count says 2^31 - 1 corners.
    Bytes list = textBytes("ply\nformat binary_little_endian 1.0\n" + vertices +
                           "element face 1\nproperty list int int vertex_indices\nend_header\n");
    list = concat(list, bytesOf(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0}));
    list = concat(list, bytesOf(std::vector<std::int32_t>{0x7fffffff, 0, 1, 2}));
    expectRefused("corners.ply", list, "claims 2147483647 values");
    expectRefused("range.ply",
                  textBytes("ply\nformat ascii 1.0\n" + vertices + faces +
                            "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
                  "vertex 7 is not one of the 3 vertices");
    expectRefused(
        "truncated.ply",
        textBytes("ply\nformat ascii 1.0\n" + vertices + faces + "end_header\n0 0 0\n1 0 0\n0 1\n"),
        "truncated");
}

// The same for OFF, which OpenMesh's OFF reader mishandles: a vertex count reserved as given, a
// face loop that runs its count past the end of the file, and a face's corner count believed.
TEST(BadInputTest, MalformedOffIsRefused)
{
    const auto dir = scratchDir("BadOff");
    const auto expectRefused = [&](const std::string& name, const std::string& text,
                                   const std::string& mention) {
        writeText(dir / name, text);
        expectError([&] { io::readMesh(dir / name); }, (dir / name).string(), mention);
    };
    const std::string triangle = "0 0 0\n1 0 0\n0 1 0\n";
    expectRefused("vertices.off", "OFF\n4000000000 1 0\n0 0 0\n", "more than the file can hold");
    expectRefused("faces.off", "OFF\n3 3 0\n" + triangle + "3 0 1 2\n", "truncated: 1 of 3 faces");
    expectRefused("corners.off", "OFF\n3 1 0\n" + triangle + "4000000000 0 1 2\n",
                  "fewer corners than its count");
    expectRefused("range.off", "OFF\n3 1 0\n" + triangle + "3 0 1 3\n",
                  "vertex 3 is not one of the 3 vertices");
    expectRefused("binary.off", "OFF BINARY\n", "binary OFF is not supported");
    expectRefused("huge.off", "OFF\n3 1 0\n0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n",
                  "finite x, y and z");
}

// A face corner without a vertex number ("/1"), on which OpenMesh's OBJ reader fails an
// assertion (a mesh fuzzer case): refused, not aborted.
TEST(BadInputTest, MalformedObjIsRefused)
{
    const auto dir = scratchDir("BadObj");
    const auto expectRefused = [&](const std::string& name, const std::string& face,
                                   const std::string& mention) {
        writeText(dir / name, "v 0 0 0\nv 1 0 0\nv 0 1 0\n" + face + "\n");
        expectError([&] { io::readMesh(dir / name); }, (dir / name).string(), mention);
    };
    expectRefused("slash.obj", "f /1 2 3", "'/1' is not a face corner");
    expectRefused("zero.obj", "f 0 1 2", "'0' is not a face corner");
    expectRefused("range.obj", "f 1 2 9", "vertex 8 is not one of the 3 vertices");
    expectRefused("back.obj", "f -1 -2 -4", "is not one of the 3 vertices");
}

TEST(BadInputTest, InputFilesAreNotModified)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const auto before = fs::last_write_time(path);
    const auto size = fs::file_size(path);
    io::readLabelMap(path);
    EXPECT_EQ(fs::last_write_time(path), before);
    EXPECT_EQ(fs::file_size(path), size);
}

} // namespace
} // namespace volclip::test
