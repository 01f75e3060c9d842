// Cortical surfaces: FreeSurfer triangle surfaces and GIfTI, against nibabel (Debian
// python3-nibabel) as the independent reader and writer (tests/support/nibabel_surfaces.py):
// nibabel's own GIfTI test files, and a sphere it writes as a FreeSurfer surface with a
// volume-info footer and as GIfTI in each encoding.

#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/Error.h"
#include "volclip/io/Mesh.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <functional>
#include <regex>
#include <thread>
#include <cstdio>
#include <chrono>
#include <atomic>
#include <string>

namespace fs = std::filesystem;
using namespace volclip;
using test::Bytes;

namespace {

const fs::path kNibabelGifti = "/usr/lib/python3/dist-packages/nibabel/gifti/tests/data";
const glm::vec3 kCras{5.0f, -10.0f, 8.0f};

std::string script()
{
    return VOLCLIP_NIBABEL_SURFACES;
}

/// The test sphere in every form (nibabel_surfaces.py write), in a scratch folder.
fs::path writeSpheres(const std::string& name)
{
    const fs::path dir = test::scratchDir(name);
    const std::string command =
        "/usr/bin/python3 '" + script() + "' write '" + dir.string() + "' 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return dir;
}

/// What nibabel reads from `file` (its transform or footer c_ras applied).
io::Mesh nibabelRead(const fs::path& file, const fs::path& scratch)
{
    const fs::path out = scratch / (file.filename().string() + ".json");
    const std::string command = "/usr/bin/python3 '" + script() + "' dump '" + file.string() +
                                "' '" + out.string() + "' 2>&1";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    std::ifstream in(out);
    const nlohmann::json json = nlohmann::json::parse(in);
    io::Mesh mesh;
    for (const auto& v : json["vertices"])
        mesh.positions.emplace_back(v[0].get<float>(), v[1].get<float>(), v[2].get<float>());
    for (const auto& f : json["faces"])
        mesh.triangles.emplace_back(f[0].get<unsigned>(), f[1].get<unsigned>(),
                                    f[2].get<unsigned>());
    return mesh;
}

void expectSameMesh(const io::Mesh& actual, const io::Mesh& expected, float tolerance)
{
    ASSERT_EQ(actual.positions.size(), expected.positions.size());
    ASSERT_EQ(actual.triangles.size(), expected.triangles.size());
    float worst = 0.0f;
    for (std::size_t i = 0; i < actual.positions.size(); ++i)
        worst = std::max(worst, glm::length(actual.positions[i] - expected.positions[i]));
    EXPECT_LE(worst, tolerance);
    for (std::size_t i = 0; i < actual.triangles.size(); ++i)
        ASSERT_EQ(actual.triangles[i], expected.triangles[i]) << "triangle " << i;
}

void expectError(const std::function<void()>& action, const std::string& part1,
                 const std::string& part2 = {})
{
    try {
        action();
        ADD_FAILURE() << "no error; expected one mentioning " << part1 << " and " << part2;
    } catch (const Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(part1), std::string::npos) << message;
        EXPECT_NE(message.find(part2), std::string::npos) << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
}

std::string readText(const fs::path& path)
{
    const Bytes bytes = test::readBytes(path);
    return std::string(bytes.begin(), bytes.end());
}

} // namespace

TEST(SurfaceTest, NibabelGiftiTestFilesReadAsNibabelReadsThem)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path scratch = test::scratchDir("SurfaceNibabelFiles");
    VOLCLIP_REQUIRE_FILE(kNibabelGifti / "ascii.gii", "python3-nibabel");
    const io::Mesh mesh = io::readMesh(kNibabelGifti / "ascii.gii");
    expectSameMesh(mesh, nibabelRead(kNibabelGifti / "ascii.gii", scratch), 1e-4f);
    EXPECT_NE(mesh.space.find("scanner RAS"), std::string::npos) << mesh.space;
    // base64bin.gii (Encoding="GIFTI_ENCODING_B64BIN", Endian="GIFTI_ENDIAN_LITTLE": nibabel's
    // long names) has 10 points and 10 "triangles" whose numbers, as nibabel reads them too
    // (6402, 17923, ...), are not vertices of its 10: not a surface, so it is refused; that the
    // refusal names nibabel's first vertex number shows the Base64 decoded as nibabel decodes it.
    VOLCLIP_REQUIRE_FILE(kNibabelGifti / "base64bin.gii", "python3-nibabel");
    const io::Mesh expected = nibabelRead(kNibabelGifti / "base64bin.gii", scratch);
    ASSERT_FALSE(expected.triangles.empty());
    ASSERT_GE(expected.triangles[0][0], expected.positions.size());
    expectError([] { io::readMesh(kNibabelGifti / "base64bin.gii"); }, "base64bin.gii",
                "triangle 0: vertex " + std::to_string(expected.triangles[0][0]) +
                    " is not one of the " + std::to_string(expected.positions.size()) +
                    " vertices");
    // Data in a file of its own (ExternalFileBinary) is refused, naming the encoding.
    expectError([] { io::readMesh(kNibabelGifti / "external.gii"); }, "external.gii",
                "ExternalFileBinary");
    // A shape (curvature) file has no points: not a surface.
    expectError([] { io::readMesh(kNibabelGifti / "rh.shape.curv.gii"); }, "rh.shape.curv.gii",
                "no NIFTI_INTENT_POINTSET");
}

TEST(SurfaceTest, FreeSurferSurfaceMovesToScannerRasByItsFooter)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceFooter");
    ASSERT_TRUE(io::isMeshFile(dir / "lh.sphere")); // by its magic bytes, no extension
    const io::Mesh mesh = io::readMesh(dir / "lh.sphere");
    expectSameMesh(mesh, nibabelRead(dir / "lh.sphere", dir), 1e-4f);
    EXPECT_NE(mesh.space.find("volume-info footer"), std::string::npos) << mesh.space;
    EXPECT_TRUE(mesh.spaceWarning.empty());
    glm::vec3 centre(0.0f);
    for (const glm::vec3& p : mesh.positions) centre += p / float(mesh.positions.size());
    EXPECT_LT(glm::length(centre - kCras), 1e-3f);
    for (const glm::vec3& p : mesh.positions) EXPECT_NEAR(glm::length(p - kCras), 30.0f, 1e-3f);
    // The footer wins over a volume's c_ras.
    io::MeshReadOptions options;
    options.surfaceCentreRas = glm::dvec3(100.0, 0.0, 0.0);
    expectSameMesh(io::readMesh(dir / "lh.sphere", options), mesh, 0.0f);
}

TEST(SurfaceTest, FreeSurferSurfaceWithoutFooterTakesTheVolumesCras)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceNoFooter");
    const io::Mesh asIs = io::readMesh(dir / "nofooter.sphere");
    EXPECT_NE(asIs.spaceWarning.find("nofooter.sphere"), std::string::npos);
    EXPECT_NE(asIs.space.find("taken as scanner RAS"), std::string::npos) << asIs.space;
    expectSameMesh(asIs, nibabelRead(dir / "nofooter.sphere", dir), 1e-4f);

    // An MGH/MGZ volume's c_ras: the world position of voxel dims / 2.
    io::Grid grid;
    grid.dims = {256, 256, 200};
    grid.worldFromVoxel = glm::dmat4(glm::dvec4(-1, 0, 0, 0), glm::dvec4(0, 0, -1, 0),
                                     glm::dvec4(0, 1.2, 0, 0), glm::dvec4(133, 110, -128, 1));
    const glm::dvec3 cras = io::freeSurferCentreRas(grid);
    EXPECT_NEAR(cras.x, 133 - 128, 1e-9);
    EXPECT_NEAR(cras.y, 110 + 1.2 * 100, 1e-9);
    EXPECT_NEAR(cras.z, -128 - 128, 1e-9);
    EXPECT_TRUE(io::isFreeSurferVolumePath("subject/mri/T1.mgz"));
    EXPECT_TRUE(io::isFreeSurferVolumePath("brain.MGH"));
    // A gzipped .mgh is a FreeSurfer volume too (not just ".gz").
    EXPECT_TRUE(io::isFreeSurferVolumePath("subject/mri/orig.mgh.gz"));
    EXPECT_TRUE(io::isFreeSurferVolumePath("T1.MGH.GZ"));
    EXPECT_FALSE(io::isFreeSurferVolumePath("T1.gz"));
    EXPECT_FALSE(io::isFreeSurferVolumePath("brain.nii.gz"));

    io::MeshReadOptions options;
    options.surfaceCentreRas = cras;
    const io::Mesh placed = io::readMesh(dir / "nofooter.sphere", options);
    EXPECT_TRUE(placed.spaceWarning.empty());
    EXPECT_NE(placed.space.find("MGH/MGZ volume"), std::string::npos) << placed.space;
    for (std::size_t i = 0; i < placed.positions.size(); ++i)
        EXPECT_LT(glm::length(placed.positions[i] - asIs.positions[i] - glm::vec3(cras)), 1e-4f);
}

TEST(SurfaceTest, GiftiEncodingsByteOrdersAndTransformReadTheSameSphere)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceGifti");
    const io::Mesh reference = io::readMesh(dir / "lh.sphere");
    for (const char* name : {"sphere.b64gz.surf.gii", "sphere.ascii.surf.gii",
                             "sphere.b64big.surf.gii", "sphere.xform.surf.gii"}) {
        SCOPED_TRACE(name);
        const io::Mesh mesh = io::readMesh(dir / name);
        expectSameMesh(mesh, reference, 1e-4f);
        expectSameMesh(mesh, nibabelRead(dir / name, dir), 1e-4f);
        EXPECT_TRUE(io::isMeshFile(dir / name));
    }
    EXPECT_NE(readText(dir / "sphere.b64big.surf.gii").find("BigEndian"), std::string::npos);
    EXPECT_NE(io::readMesh(dir / "sphere.xform.surf.gii").space.find("applied"), std::string::npos);
}

TEST(SurfaceTest, BadFreeSurferSurfacesAreRefusedNamingTheFile)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceBadFreeSurfer");
    const Bytes good = test::readBytes(dir / "lh.sphere");
    const fs::path bad = dir / "lh.bad";

    test::writeBytes(bad, Bytes(good.begin(), good.begin() + 5000));
    expectError([&] { io::readMesh(bad); }, bad.string(), "truncated");

    // Counts far larger than the file: refused before anything is allocated.
    Bytes counts = good;
    const std::size_t at =
        std::size_t(std::find(good.begin() + 3, good.end(), '\n') - good.begin()) + 2;
    counts[at] = 0x7f;
    test::writeBytes(bad, counts);
    expectError([&] { io::readMesh(bad); }, bad.string(), "need");

    test::writeBytes(bad, Bytes{0xFF, 0xFF, 0xFE, 'x', '\n'});
    expectError([&] { io::readMesh(bad); }, bad.string(), "two newlines");

    // A face naming a vertex that is not there.
    Bytes face = good;
    const std::size_t firstFace = at + 8 + 642 * 12;
    face[firstFace] = 0x01;
    test::writeBytes(bad, face);
    expectError([&] { io::readMesh(bad); }, bad.string(), "is not one of the 642 vertices");

    // A volume-info footer whose lines are not the expected ones.
    std::string text = readText(dir / "lh.sphere");
    text.replace(text.find("voxelsize"), 9, "voxelsizz");
    test::writeText(bad, text);
    expectError([&] { io::readMesh(bad); }, bad.string(), "volume-info footer");
}

TEST(SurfaceTest, BadGiftiSurfacesAreRefusedNamingTheFile)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceBadGifti");
    const std::string gz = readText(dir / "sphere.b64gz.surf.gii");
    const std::string ascii = readText(dir / "sphere.ascii.surf.gii");
    const fs::path bad = dir / "bad.surf.gii";

    test::writeText(bad, gz.substr(0, gz.size() / 2));
    expectError([&] { io::readMesh(bad); }, bad.string(), "not a readable GIfTI file");

    // Compressed data declared as plain Base64.
    test::writeText(bad, std::regex_replace(gz, std::regex("GZipBase64Binary"), "Base64Binary"));
    expectError([&] { io::readMesh(bad); }, bad.string());

    // An encoding GIfTI does not have.
    test::writeText(bad, std::regex_replace(gz, std::regex("GZipBase64Binary"), "Base32"));
    expectError([&] { io::readMesh(bad); }, bad.string(), "GIfTI");

    // Counts that do not match the data: more rows than values, and fewer.
    test::writeText(bad, std::regex_replace(ascii, std::regex("Dim0=\"642\""), "Dim0=\"700\""));
    expectError([&] { io::readMesh(bad); }, bad.string());
    test::writeText(bad, std::regex_replace(ascii, std::regex("Dim0=\"1280\""), "Dim0=\"1000\""));
    expectError([&] { io::readMesh(bad); }, bad.string());

    // The same as GZipBase64Binary: the library only complains on stderr, the inflated size
    // is what refuses them.
    test::writeText(bad, std::regex_replace(gz, std::regex("Dim0=\"642\""), "Dim0=\"700\""));
    expectError([&] { io::readMesh(bad); }, bad.string(), "inflates to");
    test::writeText(bad, std::regex_replace(gz, std::regex("Dim0=\"1280\""), "Dim0=\"1000\""));
    expectError([&] { io::readMesh(bad); }, bad.string(), "inflates to");

    // Huge dimensions: refused from the header, before the library allocates them.
    test::writeText(bad, std::regex_replace(gz, std::regex("Dim0=\"642\""), "Dim0=\"2000000000\""));
    expectError([&] { io::readMesh(bad); }, bad.string(), "more than");
    test::writeText(bad, std::regex_replace(gz, std::regex("Dim0=\"642\""), "Dim0=\"100000000\""));
    expectError([&] { io::readMesh(bad); }, bad.string(), "bytes, the file has");
    // FLOAT64 points of 2^27 - 1 rows: 3.2 GB, past the int byte counts of the library,
    // refused by their declared size from a small file.
    test::writeText(
        bad,
        std::regex_replace(std::regex_replace(gz, std::regex("Dim0=\"642\""), "Dim0=\"134217727\""),
                           std::regex("NIFTI_TYPE_FLOAT32"), "NIFTI_TYPE_FLOAT64"));
    expectError([&] { io::readMesh(bad); }, bad.string(), "a GIfTI data array may have");

    // Points without triangles.
    const std::size_t second = gz.find("<DataArray", gz.find("</DataArray>"));
    std::string pointsOnly = gz;
    pointsOnly.erase(second, gz.find("</DataArray>", second) + 12 - second);
    pointsOnly = std::regex_replace(pointsOnly, std::regex("NumberOfDataArrays=\"2\""),
                                    "NumberOfDataArrays=\"1\"");
    test::writeText(bad, pointsOnly);
    expectError([&] { io::readMesh(bad); }, bad.string(), "no NIFTI_INTENT_TRIANGLE");

    test::writeText(bad, "<?xml version=\"1.0\"?>\n<GIFTI Version=\"1.0\"><DataArray");
    expectError([&] { io::readMesh(bad); }, bad.string(), "not a readable GIfTI file");
}

TEST(SurfaceTest, OtherThreadsStderrDoesNotRefuseAGiftiSurface)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceGiftiNoise");
    // What another thread writes to stderr while the library runs lands in the capture: it
    // words no error, and refuses nothing.
    std::atomic<bool> done{false};
    std::thread noise([&] {
        while (!done) {
            std::fputs("noise from another thread\n", stderr);
            std::this_thread::sleep_for(std::chrono::microseconds(200));
        }
    });
    for (int i = 0; i < 10; ++i) EXPECT_NO_THROW(io::readMesh(dir / "sphere.b64gz.surf.gii"));
    done = true;
    noise.join();
}
