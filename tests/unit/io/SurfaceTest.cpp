// Cortical surfaces: FreeSurfer triangle surfaces and GIfTI, against nibabel (Debian
// python3-nibabel) as the independent reader and writer (tests/support/nibabel_surfaces.py):
// nibabel's own GIfTI test files, and a sphere it writes as a FreeSurfer surface with a
// volume-info footer and as GIfTI in each encoding.

#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/ReadLimits.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <future>
#include <regex>
#include <string>
#include <thread>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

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

/// An ASCII GIfTI tetrahedron; `inGifti` goes inside <GIFTI> before the arrays, `onPoints`
/// into the POINTSET's start tag, `encoding` is the POINTSET's.
std::string giftiTetrahedron(const std::string& inGifti = "", const std::string& onPoints = "",
                             const std::string& encoding = "ASCII")
{
    const std::string attributes = "ArrayIndexingOrder=\"RowMajorOrder\" Dimensionality=\"2\" "
                                   "Dim0=\"4\" Dim1=\"3\" Endian=\"LittleEndian\"";
    return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<GIFTI Version=\"1.0\" "
           "NumberOfDataArrays=\"2\">\n" +
           inGifti +
           "<DataArray Intent=\"NIFTI_INTENT_POINTSET\" DataType=\"NIFTI_TYPE_FLOAT32\" "
           "Encoding=\"" +
           encoding + "\" " + attributes + " " + onPoints +
           "><Data>0 0 0 10 0 0 0 10 0 0 0 10</Data></DataArray>\n"
           "<DataArray Intent=\"NIFTI_INTENT_TRIANGLE\" DataType=\"NIFTI_TYPE_INT32\" "
           "Encoding=\"ASCII\" " +
           attributes + "><Data>0 2 1 0 1 3 0 3 2 1 2 3</Data></DataArray>\n</GIFTI>\n";
}

/// `what` repeated to `bytes` bytes.
std::string filler(std::size_t bytes, char what = 'x')
{
    return std::string(bytes, what);
}

/// nibabel's external.gii with its ExternalFileName (both arrays) replaced by `name`.
std::string externalGifti(const std::string& name)
{
    return std::regex_replace(readText(kNibabelGifti / "external.gii"),
                              std::regex("ExternalFileName=\"external.dat\""),
                              "ExternalFileName=\"" + name + "\"");
}

/// zlib stream of `bytes` zero bytes, made a megabyte at a time.
std::string deflatedZeros(std::uint64_t bytes)
{
    z_stream stream{};
    // Run-length matches: the 1032:1 of deflate's longest match, fast.
    EXPECT_EQ(deflateInit2(&stream, 9, Z_DEFLATED, 15, 9, Z_RLE), Z_OK);
    const std::vector<unsigned char> zeros(1 << 20, 0);
    std::vector<unsigned char> out(1 << 20);
    std::string deflated;
    for (std::uint64_t left = bytes;;) {
        const std::size_t now = std::size_t(std::min<std::uint64_t>(left, zeros.size()));
        left -= now;
        stream.next_in = const_cast<unsigned char*>(zeros.data());
        stream.avail_in = uInt(now);
        const int flush = left == 0 ? Z_FINISH : Z_NO_FLUSH;
        int status = Z_OK;
        do {
            stream.next_out = out.data();
            stream.avail_out = uInt(out.size());
            status = deflate(&stream, flush);
            deflated.append(reinterpret_cast<const char*>(out.data()),
                            out.size() - stream.avail_out);
        } while (stream.avail_out == 0);
        if (status == Z_STREAM_END) break;
    }
    deflateEnd(&stream);
    return deflated;
}

std::string base64(const std::string& bytes)
{
    static const char* alphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string text;
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        std::uint32_t v = std::uint32_t(std::uint8_t(bytes[i])) << 16;
        if (i + 1 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 1])) << 8;
        if (i + 2 < bytes.size()) v |= std::uint32_t(std::uint8_t(bytes[i + 2]));
        text += alphabet[v >> 18 & 63];
        text += alphabet[v >> 12 & 63];
        text += i + 1 < bytes.size() ? alphabet[v >> 6 & 63] : '=';
        text += i + 2 < bytes.size() ? alphabet[v & 63] : '=';
    }
    return text;
}

/// A GZipBase64Binary GIfTI of `vertices` zero points and `triangles` triangles (0, 0, 0),
/// their data consistent with the dimensions.
std::string zeroGzipGifti(std::uint64_t vertices, std::uint64_t triangles)
{
    const auto array = [](const char* intent, const char* type, std::uint64_t rows) {
        return std::string("<DataArray Intent=\"") + intent + "\" DataType=\"" + type +
               "\" ArrayIndexingOrder=\"RowMajorOrder\" Dimensionality=\"2\" Dim0=\"" +
               std::to_string(rows) +
               "\" Dim1=\"3\" Encoding=\"GZipBase64Binary\" Endian=\"LittleEndian\"><Data>" +
               base64(deflatedZeros(12 * rows)) + "</Data></DataArray>\n";
    };
    return "<?xml version=\"1.0\"?>\n<GIFTI Version=\"1.0\" NumberOfDataArrays=\"2\">\n" +
           array("NIFTI_INTENT_POINTSET", "NIFTI_TYPE_FLOAT32", vertices) +
           array("NIFTI_INTENT_TRIANGLE", "NIFTI_TYPE_INT32", triangles) + "</GIFTI>\n";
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
    // Data in a file of its own beside it (ExternalFileBinary, external.dat): read as nibabel
    // reads it, 8 vertices and 12 triangles.
    VOLCLIP_REQUIRE_FILE(kNibabelGifti / "external.gii", "python3-nibabel");
    const io::Mesh external = io::readMesh(kNibabelGifti / "external.gii");
    EXPECT_EQ(external.positions.size(), 8u);
    EXPECT_EQ(external.triangles.size(), 12u);
    expectSameMesh(external, nibabelRead(kNibabelGifti / "external.gii", scratch), 0.0f);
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

TEST(SurfaceTest, GiftiMarkupOverAMebibyteIsRefusedNamingTheFileAndWhat)
{
    const fs::path dir = test::scratchDir("SurfaceGiftiLongMarkup");
    const fs::path file = dir / "long.surf.gii";
    const std::size_t big = std::size_t(20) << 20;
    // 20 MB in an attribute value, a comment, metadata text (plain and CDATA), and a DataSpace:
    // each refused on one line that names the file, what and its size.
    test::writeText(file, giftiTetrahedron("", "Foo=\"" + filler(big) + "\""));
    expectError([&] { io::readMesh(file); }, file.string(),
                "the value of attribute 'Foo' of <DataArray> has 20971520 bytes");
    test::writeText(file, giftiTetrahedron("<!--" + filler(big) + "-->"));
    expectError([&] { io::readMesh(file); }, file.string(), "a comment of 20971527 bytes");
    test::writeText(file, giftiTetrahedron("<MetaData><MD><Name>n</Name><Value>" + filler(big) +
                                           "</Value></MD></MetaData>"));
    expectError([&] { io::readMesh(file); }, file.string(), "the text of <Value> has more than");
    test::writeText(file, giftiTetrahedron("<MetaData><MD><Name><![CDATA[" + filler(big) +
                                           "]]></Name></MD></MetaData>"));
    expectError([&] { io::readMesh(file); }, file.string(), "the text of <Name> has more than");
    // Just over 1 MiB, ending within one feed of the file: refused by its exact size.
    test::writeText(file, giftiTetrahedron("<!--" + filler((1 << 20) + 100) + "-->"));
    expectError([&] { io::readMesh(file); }, file.string(), "a comment of 1048683 bytes");
    test::writeText(file, giftiTetrahedron("", "Foo=\"" + filler((1 << 20) + 1) + "\""));
    expectError([&] { io::readMesh(file); }, file.string(), "has 1048577 bytes");
    // Just under it, they are read.
    test::writeText(file, giftiTetrahedron("<!--" + filler((1 << 20) - 100) + "-->",
                                           "Foo=\"" + filler((1 << 20) - 1000) + "\""));
    EXPECT_EQ(io::readMesh(file).triangles.size(), 4u);
    // Entity declarations (which could expand a small file into a large text) are refused.
    test::writeText(file, "<?xml version=\"1.0\"?>\n<!DOCTYPE GIFTI [<!ENTITY a \"aaaa\">]>\n" +
                              giftiTetrahedron().substr(giftiTetrahedron().find("<GIFTI")));
    expectError([&] { io::readMesh(file); }, file.string(), "declares the XML entity 'a'");
}

TEST(SurfaceTest, FileTextInGiftiAndFreeSurferMessagesIsEscapedOnOneLine)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceMessagesOneLine");
    const fs::path file = dir / "newline.surf.gii";
    // A newline and a tab in attributes (character references: XML turns literal ones into
    // blanks); expectError checks that the message has no newline.
    test::writeText(file, giftiTetrahedron("", "", "ASCII&#10;and more"));
    expectError([&] { io::readMesh(file); }, file.string(),
                "Encoding 'ASCII\\nand more' is not a GIfTI encoding");
    test::writeText(file, std::regex_replace(giftiTetrahedron(), std::regex("NIFTI_TYPE_FLOAT32"),
                                             "NIFTI&#9;FLOAT&#13;"));
    expectError([&] { io::readMesh(file); }, file.string(), "data type 'NIFTI\\tFLOAT\\r'");
    // A volume-info footer of binary garbage: at most 40 bytes of it, escaped.
    const std::string sphere = readText(dir / "lh.sphere");
    const std::size_t footer = sphere.find("valid");
    ASSERT_NE(footer, std::string::npos);
    std::string garbage;
    for (int i = 0; i < 60; ++i) garbage += char((i * 37 + 11) % 256);
    const fs::path bad = dir / "lh.garbage";
    test::writeText(bad, sphere.substr(0, footer) + garbage + "\n");
    try {
        io::readMesh(bad);
        ADD_FAILURE() << "no error";
    } catch (const Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find("volume-info footer: expected 'valid = ...', found '"),
                  std::string::npos)
            << message;
        for (const char c : message)
            EXPECT_TRUE(static_cast<unsigned char>(c) >= 0x20 && c != 0x7f)
                << "raw control byte " << int(c) << " in " << message;
        EXPECT_NE(message.find("..."), std::string::npos) << message; // cut at 40 bytes
        EXPECT_LT(message.size(), bad.string().size() + 60 + 4 * 40) << message;
    }
}

TEST(SurfaceTest, DeclaredSizesOverTheMemoryLimitAreRefusedBeforeInflating)
{
    const fs::path dir = test::scratchDir("SurfaceDeclaredSizes");
    // 20 million zero points and triangles, consistently: under a megabyte of GZipBase64Binary
    // that would decode to 480 MB of arrays and as much of mesh.
    const fs::path file = dir / "twenty-million.surf.gii";
    test::writeText(file, zeroGzipGifti(20000000, 20000000));
    EXPECT_LT(fs::file_size(file), std::uintmax_t(1) << 20);
    expectError([&] { io::readMesh(file); }, file.string(),
                "more than the limit of 1.0 GiB (raise it with --max-memory 2G");
    // Allowed more, it is read: the refusal was the limit's, not the file's.
    {
        io::ReadLimits more = io::readLimits();
        more.maxDecodedBytes = std::uint64_t(4) << 30;
        const io::ScopedReadLimits scoped(more);
        const io::Mesh mesh = io::readMesh(file);
        EXPECT_EQ(mesh.positions.size(), 20000000u);
        EXPECT_EQ(mesh.triangles.size(), 20000000u);
    }
    // Data that inflates past its declared size is not inflated further than that: a 10-row
    // array whose data is 240 MB of zeros.
    const std::string small = zeroGzipGifti(10, 10);
    const std::string points = zeroGzipGifti(20000000, 10);
    const fs::path past = dir / "past.surf.gii";
    test::writeText(past,
                    std::regex_replace(points, std::regex("Dim0=\"20000000\""), "Dim0=\"10\""));
    expectError([&] { io::readMesh(past); }, past.string(),
                "its GZipBase64Binary data inflates to more (inflating stopped there)");
    // A small surface under a lower limit, named as the limit names it.
    test::writeText(dir / "small.surf.gii", small);
    io::ReadLimits tight = io::readLimits();
    tight.maxDecodedBytes = 100;
    const io::ScopedReadLimits scoped(tight);
    expectError([&] { io::readMesh(dir / "small.surf.gii"); },
                "small.surf.gii: the surface (its vertex and triangle arrays) needs ",
                "decoded, more than the limit of 100 bytes");
}

TEST(SurfaceTest, FreeSurferSurfaceOverTheMemoryLimitIsRefused)
{
    VOLCLIP_REQUIRE_NIBABEL();
    const fs::path dir = writeSpheres("SurfaceFreeSurferLimit");
    io::ReadLimits tight = io::readLimits();
    tight.maxDecodedBytes = 20000;
    const io::ScopedReadLimits scoped(tight);
    // 642 vertices and 1280 triangles: 23 064 bytes of mesh.
    expectError([&] { io::readMesh(dir / "lh.sphere"); }, "lh.sphere",
                "needs 22.5 KiB decoded, more than the limit of 19.5 KiB");
}

TEST(SurfaceTest, ExternalGiftiDataInItsFolderIsReadAndOtherwiseRefused)
{
    VOLCLIP_REQUIRE_FILE(kNibabelGifti / "external.gii", "python3-nibabel");
    const fs::path dir = test::scratchDir("SurfaceGiftiExternal");
    const io::Mesh reference = io::readMesh(kNibabelGifti / "external.gii");
    // In a folder below the GIfTI's, and as its own copy: read the same.
    fs::create_directories(dir / "inside" / "data");
    fs::copy_file(kNibabelGifti / "external.dat", dir / "inside" / "data" / "external.dat");
    test::writeText(dir / "inside" / "below.gii", externalGifti("data/external.dat"));
    expectSameMesh(io::readMesh(dir / "inside" / "below.gii"), reference, 0.0f);
    // An offset past what the data file holds.
    test::writeText(dir / "inside" / "short.gii",
                    std::regex_replace(externalGifti("data/external.dat"),
                                       std::regex("ExternalFileOffset=\"96\""),
                                       "ExternalFileOffset=\"200\""));
    expectError([&] { io::readMesh(dir / "inside" / "short.gii"); }, "short.gii",
                "has 40 bytes after offset 200, the array needs 144");
    // Elsewhere: allowed only with allowOutsideData.
    fs::create_directories(dir / "outside");
    fs::copy_file(kNibabelGifti / "external.dat", dir / "outside" / "external.dat");
    test::writeText(dir / "inside" / "up.gii", externalGifti("../outside/external.dat"));
    expectError([&] { io::readMesh(dir / "inside" / "up.gii"); }, "up.gii", "lies outside");
    {
        io::ReadLimits allow = io::readLimits();
        allow.allowOutsideData = true;
        const io::ScopedReadLimits scoped(allow);
        expectSameMesh(io::readMesh(dir / "inside" / "up.gii"), reference, 0.0f);
    }
}

TEST(SurfaceTest, ExternalGiftiDataOutsideItsFolderIsRefusedWithoutBeingOpened)
{
    VOLCLIP_REQUIRE_FILE(kNibabelGifti / "external.gii", "python3-nibabel");
    const fs::path dir = test::scratchDir("SurfaceGiftiExternalFifo");
    fs::create_directories(dir / "inside");
    fs::create_directories(dir / "outside");
    // A FIFO: opening it for reading blocks until someone writes, so a read that returns
    // shows that it was never opened.
    const fs::path fifo = dir / "outside" / "data.fifo";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0) << std::strerror(errno);
    const fs::path insideFifo = dir / "inside" / "here.fifo";
    ASSERT_EQ(::mkfifo(insideFifo.c_str(), 0600), 0) << std::strerror(errno);
    fs::create_symlink(fifo, dir / "inside" / "link.dat");
    const auto refusedInTime = [&](const std::string& name, const std::string& why) {
        SCOPED_TRACE(name);
        const fs::path gifti = dir / "inside" / "fifo.gii";
        test::writeText(gifti, externalGifti(name));
        auto read = std::async(std::launch::async, [&] {
            try {
                io::readMesh(gifti);
                return std::string("read");
            } catch (const Error& error) {
                return std::string(error.what());
            }
        });
        if (read.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
            ADD_FAILURE() << "the read blocked: it opened the FIFO";
            // Unblock it: a writer that comes and goes ends the reader's open or read.
            for (const fs::path& f : {fifo, insideFifo}) {
                const int writer = ::open(f.c_str(), O_WRONLY | O_NONBLOCK);
                if (writer >= 0) ::close(writer);
            }
        }
        const std::string message = read.get();
        EXPECT_NE(message.find("fifo.gii"), std::string::npos) << message;
        EXPECT_NE(message.find(why), std::string::npos) << message;
    };
    refusedInTime(fifo.string(), "lies outside the header's folder (refused without opening it");
    refusedInTime("../outside/data.fifo", "lies outside the header's folder");
    refusedInTime("link.dat", "lies outside the header's folder");
    // Inside the folder, a FIFO is still not a data file.
    refusedInTime("here.fifo", "not a regular file");
}

TEST(SurfaceTest, FsaverageSizedGiftiLoadsInEachEncoding)
{
    VOLCLIP_REQUIRE_NIBABEL();
    // 163 842 vertices, 327 680 triangles (fsaverage's), written by nibabel in each encoding.
    const fs::path dir = test::scratchDir("SurfaceGiftiFsaverage");
    ASSERT_TRUE(test::runPython(dir, "import os\nos.chdir('" + dir.string() + "')\n" + R"(
import numpy as np, nibabel as nib
rng = np.random.default_rng(1)
v = rng.normal(size=(163842, 3)).astype(np.float32) * 50
f = rng.integers(0, 163842, size=(327680, 3)).astype(np.int32)
for enc in ('ASCII', 'GIFTI_ENCODING_B64BIN', 'GIFTI_ENCODING_B64GZ'):
    img = nib.gifti.GiftiImage(darrays=[
        nib.gifti.GiftiDataArray(v, intent='NIFTI_INTENT_POINTSET', encoding=enc),
        nib.gifti.GiftiDataArray(f, intent='NIFTI_INTENT_TRIANGLE', encoding=enc)])
    nib.save(img, enc + '.surf.gii')
)"));
    io::Mesh first;
    for (const char* encoding : {"ASCII", "GIFTI_ENCODING_B64BIN", "GIFTI_ENCODING_B64GZ"}) {
        SCOPED_TRACE(encoding);
        const auto start = std::chrono::steady_clock::now();
        const io::Mesh mesh = io::readMesh(dir / (std::string(encoding) + ".surf.gii"));
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf("%s: %.3f s\n", encoding, seconds);
        ASSERT_EQ(mesh.positions.size(), 163842u);
        ASSERT_EQ(mesh.triangles.size(), 327680u);
        if (first.positions.empty()) first = mesh;
        // ASCII keeps nibabel's 6 decimals.
        expectSameMesh(mesh, first, 1e-3f);
    }
}
