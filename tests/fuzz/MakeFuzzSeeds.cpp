// Writes the seed corpora of the fuzzers at build time, so no test file is kept in the
// repository and none is copied from mricron-data:
//
//   MakeFuzzSeeds SEEDS_DIR PRESETS_DIR MRICRON_TEMPLATES_DIR PYDICOM_TEST_FILES
//                 DICOM3TOOLS_EXAMPLES
//
// gives SEEDS_DIR/<Fuzzer>/ for each fuzzer, every seed a few hundred bytes to a few KB:
// - images: small crops of the real volumes (ch2, aal) with their real geometry, written as
//   NIfTI (plain and gzip), NRRD and MetaImage; the real NIfTI header with its voxels cut off;
//   hand-made headers for the less common paths (big-endian, NIfTI-2, .hdr/.img pairs, Analyze,
//   4D, detached and compressed NRRD/MetaImage data, byte and line skips);
// - meshes: a cube and a tetrahedron written by io::writeMesh in the four formats, plus ASCII
//   STL and PLY by hand;
// - label tables: mricron-data's .txt names and .lut colours as shipped, and hand-made
//   FreeSurfer, Slicer, ITK-SNAP and text colour tables;
// - presets: the shipped presets/*.json and a few that use the keys those leave out;
// - DICOM: pydicom's test files (python3-pydicom) and dicom3tools' examples as installed, cut to
//   12 KB, MR_small's encodings without their meta information, and hand-made slices in each
//   encoding, RLE, and sequences before the image.
// Mesh and label table seeds end with the byte that picks their format (FuzzInput.h).
// Without mricron-data (or pydicom, dicom3tools) the real-file seeds are left out and the rest
// still written.

#include "FuzzInput.h"

#include "volclip/core/Error.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/NiftiWriter.h"
#include "volclip/io/RawImage.h"

#include <glm/glm.hpp>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

namespace {

using namespace volclip;

Bytes bytesOf(const std::string& text)
{
    return Bytes(text.begin(), text.end());
}

Bytes concat(Bytes a, const Bytes& b)
{
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

Bytes readFile(const fs::path& path)
{
    std::ifstream file(path, std::ios::binary);
    if (!file) throw Error(path.string() + ": cannot read");
    return Bytes(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

void writeFile(const fs::path& path, const Bytes& bytes)
{
    std::ofstream file(path, std::ios::binary);
    file.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    if (!file) throw Error(path.string() + ": cannot write");
}

/// gzip stream of `data` (as NRRD's "encoding: gzip" and MetaImage's CompressedData hold).
Bytes gzipBytes(const Bytes& data)
{
    z_stream stream{};
    if (deflateInit2(&stream, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
        throw Error("zlib: deflateInit2 failed");
    Bytes out(deflateBound(&stream, uLong(data.size())) + 32);
    stream.next_in = const_cast<Bytef*>(data.data());
    stream.avail_in = uInt(data.size());
    stream.next_out = out.data();
    stream.avail_out = uInt(out.size());
    const int status = deflate(&stream, Z_FINISH);
    deflateEnd(&stream);
    if (status != Z_STREAM_END) throw Error("zlib: deflate failed");
    out.resize(stream.total_out);
    return out;
}

/// The first `count` bytes of a gzip file, inflated.
Bytes gunzipPrefix(const fs::path& path, std::size_t count)
{
    gzFile file = gzopen(path.c_str(), "rb");
    if (!file) throw Error(path.string() + ": cannot open");
    Bytes out(count);
    const int got = gzread(file, out.data(), unsigned(count));
    gzclose(file);
    out.resize(got > 0 ? std::size_t(got) : 0);
    return out;
}

/// A binary header filled field by field, in either byte order.
class BinaryHeader {
public:
    BinaryHeader(std::size_t size, bool bigEndian) : bytes_(size, 0), bigEndian_(bigEndian) {}

    template <typename T>
    BinaryHeader& put(std::size_t offset, T value)
    {
        std::uint8_t raw[sizeof(T)];
        std::memcpy(raw, &value, sizeof(T));
        if (bigEndian_) std::reverse(raw, raw + sizeof(T));
        std::memcpy(bytes_.data() + offset, raw, sizeof(T));
        return *this;
    }
    BinaryHeader& text(std::size_t offset, const std::string& value)
    {
        std::memcpy(bytes_.data() + offset, value.data(), value.size());
        return *this;
    }
    const Bytes& bytes() const { return bytes_; }

private:
    Bytes bytes_;
    bool bigEndian_;
};

/// NIfTI-1 header, 3D (or 4D with `frames` > 1), unit voxels, no transform codes.
BinaryHeader nifti1Header(glm::ivec3 dims, int frames, std::int16_t datatype, std::int16_t bitpix,
                          const std::string& magic, float voxOffset, bool bigEndian)
{
    BinaryHeader h(352, bigEndian);
    h.put<std::int32_t>(0, 348);
    const std::int16_t dim[8] = {std::int16_t(frames > 1 ? 4 : 3),
                                 std::int16_t(dims.x),
                                 std::int16_t(dims.y),
                                 std::int16_t(dims.z),
                                 std::int16_t(frames),
                                 1,
                                 1,
                                 1};
    for (std::size_t i = 0; i < 8; ++i) h.put<std::int16_t>(40 + 2 * i, dim[i]);
    h.put<std::int16_t>(70, datatype);
    h.put<std::int16_t>(72, bitpix);
    for (std::size_t i = 0; i < 8; ++i) h.put<float>(76 + 4 * i, 1.0f);
    h.put<float>(108, voxOffset);
    h.put<float>(112, 1.0f);
    if (!magic.empty()) h.text(344, magic);
    return h;
}

/// Bytes 0, 1, 2, ... of `count` voxels: some structure for the conversions to look at.
Bytes ramp(std::size_t count)
{
    Bytes bytes(count);
    for (std::size_t i = 0; i < count; ++i) bytes[i] = std::uint8_t(i * 37 + 11);
    return bytes;
}

/// A `size` block from the middle of a real image, with the real image's geometry moved to it.
io::RawImage cropMiddle(const io::RawImage& image, glm::ivec3 size)
{
    io::RawImage crop;
    crop.format = image.format;
    crop.type = image.type;
    crop.slope = image.slope;
    crop.intercept = image.intercept;
    crop.grid.dims = glm::min(size, image.grid.dims);
    const glm::ivec3 start = (image.grid.dims - crop.grid.dims) / 2;
    glm::dmat4 shift(1.0);
    shift[3] = glm::dvec4(glm::dvec3(start), 1.0);
    crop.grid.worldFromVoxel = image.grid.worldFromVoxel * shift;
    const std::size_t element = io::scalarTypeSize(image.type);
    crop.bytes.resize(crop.grid.voxelCount() * element);
    std::size_t out = 0;
    for (int k = 0; k < crop.grid.dims.z; ++k)
        for (int j = 0; j < crop.grid.dims.y; ++j)
            for (int i = 0; i < crop.grid.dims.x; ++i) {
                const std::size_t in = image.grid.index(start.x + i, start.y + j, start.z + k);
                std::memcpy(crop.bytes.data() + out, image.bytes.data() + in * element, element);
                out += element;
            }
    return crop;
}

std::string vectorText(glm::dvec3 v)
{
    std::ostringstream text;
    text.precision(9);
    text << "(" << v.x << "," << v.y << "," << v.z << ")";
    return text.str();
}

std::string numbersText(glm::dvec3 v)
{
    std::ostringstream text;
    text.precision(9);
    text << v.x << " " << v.y << " " << v.z;
    return text.str();
}

const char* nrrdTypeName(io::ScalarType type)
{
    switch (type) {
    case io::ScalarType::UInt8: return "uchar";
    case io::ScalarType::Int8: return "signed char";
    case io::ScalarType::UInt16: return "ushort";
    case io::ScalarType::Int16: return "short";
    case io::ScalarType::UInt32: return "uint";
    case io::ScalarType::Int32: return "int";
    case io::ScalarType::Float32: return "float";
    case io::ScalarType::Float64: return "double";
    }
    return "uchar";
}

const char* metaTypeName(io::ScalarType type)
{
    switch (type) {
    case io::ScalarType::UInt8: return "MET_UCHAR";
    case io::ScalarType::Int8: return "MET_CHAR";
    case io::ScalarType::UInt16: return "MET_USHORT";
    case io::ScalarType::Int16: return "MET_SHORT";
    case io::ScalarType::UInt32: return "MET_UINT";
    case io::ScalarType::Int32: return "MET_INT";
    case io::ScalarType::Float32: return "MET_FLOAT";
    case io::ScalarType::Float64: return "MET_DOUBLE";
    }
    return "MET_UCHAR";
}

/// An attached NRRD of `image` in RAS space, its geometry as space directions.
Bytes nrrdOf(const io::RawImage& image, bool gzip)
{
    const glm::dmat4& m = image.grid.worldFromVoxel;
    std::ostringstream header;
    header << "NRRD0004\n# cropped from a real volume\ntype: " << nrrdTypeName(image.type)
           << "\ndimension: 3\nspace: right-anterior-superior\nsizes: " << image.grid.dims.x << " "
           << image.grid.dims.y << " " << image.grid.dims.z
           << "\nspace directions: " << vectorText(m[0]) << " " << vectorText(m[1]) << " "
           << vectorText(m[2])
           << "\nkinds: domain domain domain\nendian: little\nencoding: " << (gzip ? "gzip" : "raw")
           << "\nspace origin: " << vectorText(m[3]) << "\n\n";
    return concat(bytesOf(header.str()), gzip ? gzipBytes(image.bytes) : image.bytes);
}

/// A MetaImage (.mha) of `image`: LPS, spacing and unit direction columns as ITK writes them.
Bytes metaImageOf(const io::RawImage& image, bool compressed)
{
    const glm::dvec3 flip(-1.0, -1.0, 1.0); // RAS -> LPS
    const glm::dmat4& m = image.grid.worldFromVoxel;
    glm::dvec3 spacing;
    std::ostringstream matrix;
    matrix.precision(9);
    for (int axis = 0; axis < 3; ++axis) {
        const glm::dvec3 column = glm::dvec3(m[axis]) * flip;
        spacing[axis] = glm::length(column);
        const glm::dvec3 unit = column / spacing[axis];
        matrix << (axis ? " " : "") << unit.x << " " << unit.y << " " << unit.z;
    }
    const Bytes data = compressed ? gzipBytes(image.bytes) : image.bytes;
    std::ostringstream header;
    header << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
           << "CompressedData = " << (compressed ? "True" : "False") << "\n";
    if (compressed) header << "CompressedDataSize = " << data.size() << "\n";
    header << "TransformMatrix = " << matrix.str()
           << "\nOffset = " << numbersText(glm::dvec3(m[3]) * flip)
           << "\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\nElementSpacing = "
           << numbersText(spacing) << "\nDimSize = " << image.grid.dims.x << " "
           << image.grid.dims.y << " " << image.grid.dims.z
           << "\nElementType = " << metaTypeName(image.type) << "\nElementDataFile = LOCAL\n";
    return concat(bytesOf(header.str()), data);
}

class SeedWriter {
public:
    SeedWriter(const fs::path& root, const char* fuzzer) : folder_(root / fuzzer)
    {
        fs::remove_all(folder_);
        fs::create_directories(folder_);
    }

    void add(const std::string& name, const Bytes& bytes) { writeFile(folder_ / name, bytes); }
    void add(const std::string& name, const std::string& text) { add(name, bytesOf(text)); }
    /// A seed of a fuzzer whose inputs end with the byte that picks the format.
    void addVariant(const std::string& name, Bytes bytes, std::size_t variant)
    {
        bytes.push_back(std::uint8_t(variant));
        add(name, bytes);
    }
    const fs::path& folder() const { return folder_; }

private:
    fs::path folder_;
};

/// The real volumes cut down to seeds (empty when mricron-data is not installed).
std::vector<std::pair<std::string, io::RawImage>> realCrops(const fs::path& mricron)
{
    std::vector<std::pair<std::string, io::RawImage>> crops;
    for (const char* name : {"ch2", "aal"}) {
        const fs::path path = mricron / (std::string(name) + ".nii.gz");
        if (!fs::exists(path)) continue;
        crops.emplace_back(name, cropMiddle(io::readImage(path), {5, 6, 7}));
    }
    return crops;
}

void writeNiftiSeeds(const fs::path& root, const fs::path& mricron,
                     const std::vector<std::pair<std::string, io::RawImage>>& crops)
{
    SeedWriter seeds(root, "NiftiFuzzer");
    for (const auto& [name, crop] : crops) {
        io::writeNifti(crop, seeds.folder() / (name + "-crop.nii"));
        io::writeNifti(crop, seeds.folder() / (name + "-crop.nii.gz"));
    }
    const fs::path ch2 = mricron / "ch2.nii.gz";
    if (fs::exists(ch2)) {
        // The real header (sform, qform, 181x217x181) with its voxels cut off after a few rows.
        seeds.add("ch2-header-truncated.nii", gunzipPrefix(ch2, 352 + 400));
    }
    const glm::ivec3 small(3, 4, 2);
    seeds.add("int16-big-endian.nii",
              concat(nifti1Header(small, 1, 4, 16, std::string("n+1\0", 4), 352.0f, true).bytes(),
                     ramp(24 * 2)));
    seeds.add("float32-two-frames.nii",
              concat(nifti1Header(small, 2, 16, 32, std::string("n+1\0", 4), 352.0f, false).bytes(),
                     ramp(24 * 4 * 2)));
    // "ni1": the voxels are in input.img, which the harness fills with the same bytes.
    seeds.add("pair.hdr",
              nifti1Header(small, 1, 2, 8, std::string("ni1\0", 4), 0.0f, false).bytes());
    seeds.add("analyze.hdr", nifti1Header(small, 1, 512, 16, "", 0.0f, false).bytes());

    BinaryHeader nifti2(544, false);
    nifti2.put<std::int32_t>(0, 540).text(4, std::string("n+2\0\r\n\032\n", 8));
    nifti2.put<std::int16_t>(12, 64).put<std::int16_t>(14, 64);
    const std::int64_t dim[8] = {3, 2, 3, 2, 1, 1, 1, 1};
    for (std::size_t i = 0; i < 8; ++i) nifti2.put<std::int64_t>(16 + 8 * i, dim[i]);
    for (std::size_t i = 0; i < 8; ++i) nifti2.put<double>(104 + 8 * i, 1.5);
    nifti2.put<std::int64_t>(168, 544).put<double>(176, 2.0).put<double>(184, -3.0);
    nifti2.put<std::int32_t>(344, 1).put<double>(352, 0.5).put<double>(360, 0.5);
    seeds.add("nifti2-float64-qform.nii", concat(nifti2.bytes(), ramp(12 * 8)));
}

/// A FreeSurfer MGH header (big-endian, 284 bytes) of `dims` x `frames` voxels of MGH `type`,
/// with goodRASflag set and an oblique Mdc.
Bytes mghHeader(glm::ivec3 dims, int frames, std::int32_t type)
{
    Bytes h(284, 0);
    const auto put = [&](std::size_t at, auto value) {
        std::uint8_t raw[sizeof value];
        std::memcpy(raw, &value, sizeof value);
        for (std::size_t i = 0; i < sizeof value; ++i) h[at + i] = raw[sizeof value - 1 - i];
    };
    put(0, std::int32_t(1));
    for (int i = 0; i < 3; ++i) put(4 + 4 * std::size_t(i), std::int32_t(dims[i]));
    put(16, std::int32_t(frames));
    put(20, type);
    put(28, std::int16_t(1));
    const float geometry[15] = {1.0f, 1.2f, 0.9f, 0.94f, 0.34f, 0.0f,  -0.34f, 0.94f,
                                0.0f, 0.0f, 0.0f, 1.0f,  10.0f, -5.0f, 3.0f};
    for (std::size_t i = 0; i < 15; ++i) put(30 + 4 * i, geometry[i]);
    return h;
}

void writeMghSeeds(const fs::path& root,
                   const std::vector<std::pair<std::string, io::RawImage>>& crops)
{
    SeedWriter seeds(root, "MghFuzzer");
    for (const auto& [name, crop] : crops) {
        io::writeMgh(crop, seeds.folder() / (name + "-crop.mgz"));
        io::writeMgh(crop, seeds.folder() / (name + "-crop.mgh"));
    }
    const glm::ivec3 small(3, 4, 2);
    seeds.add("uchar.mgh", concat(mghHeader(small, 1, 0), ramp(24)));
    seeds.add("short-two-frames.mgh", concat(mghHeader(small, 2, 4), ramp(24 * 2 * 2)));
    seeds.add("int.mgz", gzipBytes(concat(mghHeader(small, 1, 1), ramp(24 * 4))));
    seeds.add("float-tags.mgz",
              gzipBytes(concat(concat(mghHeader(small, 1, 3), ramp(24 * 4)), ramp(40))));
    Bytes noRas = concat(mghHeader(small, 1, 0), ramp(24));
    noRas[28] = noRas[29] = 0;
    seeds.add("no-goodras.mgh", noRas);
}

void writeNrrdSeeds(const fs::path& root,
                    const std::vector<std::pair<std::string, io::RawImage>>& crops)
{
    SeedWriter seeds(root, "NrrdFuzzer");
    for (const auto& [name, crop] : crops) {
        seeds.add(name + "-crop.nrrd", nrrdOf(crop, false));
        seeds.add(name + "-crop-gzip.nrrd", nrrdOf(crop, true));
    }
    seeds.add("spacings-big-endian.nrrd",
              concat(bytesOf("NRRD0001\ntype: short\ndimension: 3\nsizes: 3 2 2\n"
                             "spacings: 0.5 1 2\nendian: big\nencoding: raw\n\n"),
                     ramp(24)));
    seeds.add("list-axis-lps.nrrd",
              concat(bytesOf("NRRD0005\ntype: float\ndimension: 4\nspace: left-posterior-superior\n"
                             "sizes: 1 2 2 2\nspace directions: none (1,0,0) (0,1,0) (0,0,1)\n"
                             "space origin: (10,-20,30)\nkinds: list domain domain domain\n"
                             "encoding: raw\nkey:=value\n\n"),
                     ramp(32)));
    // Detached: the voxels are the last 8 bytes of input.raw, which the harness fills with the
    // same bytes as the header.
    seeds.add("detached-byte-skip.nhdr",
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspace dimension: 3\n"
              "space directions: (2,0,0) (0,2,0) (0,0,2)\ndata file: input.raw\nbyte skip: -1\n");
    seeds.add("line-skip.nrrd",
              concat(bytesOf("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 1\nline skip: 1\n"
                             "byte skip: 2\n\nskipped line\n"),
                     ramp(6)));
}

void writeMetaImageSeeds(const fs::path& root,
                         const std::vector<std::pair<std::string, io::RawImage>>& crops)
{
    SeedWriter seeds(root, "MetaImageFuzzer");
    for (const auto& [name, crop] : crops) {
        seeds.add(name + "-crop.mha", metaImageOf(crop, false));
        seeds.add(name + "-crop-compressed.mha", metaImageOf(crop, true));
    }
    seeds.add("msb-short.mha",
              concat(bytesOf("NDims = 3\nDimSize = 2 3 2\nElementType = MET_SHORT\n"
                             "ElementSpacing = 0.9 0.9 1.2\nBinaryDataByteOrderMSB = True\n"
                             "ElementDataFile = LOCAL\n"),
                     ramp(24)));
    // Detached: the voxels are the last 16 bytes of input.raw (the same bytes as the header).
    seeds.add("detached-header-size.mhd",
              "ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_USHORT\n"
              "Offset = 1 2 3\nHeaderSize = -1\nElementDataFile = input.raw\n");
}

/// A FreeSurfer triangle surface: magic, "created by" line, big-endian counts, vertices and
/// faces, and, when `footer`, a volume-info footer with a c_ras.
Bytes freeSurferSurface(const io::Mesh& mesh, bool footer)
{
    Bytes bytes{0xFF, 0xFF, 0xFE};
    const auto text = [&](const std::string& t) { bytes.insert(bytes.end(), t.begin(), t.end()); };
    const auto int32 = [&](std::uint32_t v) {
        for (int shift = 24; shift >= 0; shift -= 8) bytes.push_back(std::uint8_t(v >> shift));
    };
    text("created by fuzz seeds\n\n");
    int32(std::uint32_t(mesh.positions.size()));
    int32(std::uint32_t(mesh.triangles.size()));
    for (const glm::vec3& p : mesh.positions)
        for (int k = 0; k < 3; ++k) int32(std::bit_cast<std::uint32_t>(p[k]));
    for (const glm::uvec3& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) int32(t[k]);
    if (footer) {
        int32(2);
        int32(0);
        int32(20);
        text("valid = 1  # volume info valid\nfilename = T1.mgz\nvolume = 256 256 256\n"
             "voxelsize = 1 1 1\nxras   = -1 0 0\nyras   = 0 0 -1\nzras   = 0 1 0\n"
             "cras   = 5 -10 8\n");
    }
    return bytes;
}

void writeSurfaceSeeds(const fs::path& root)
{
    SeedWriter seeds(root, "SurfaceFuzzer");
    io::Mesh tetrahedron;
    tetrahedron.positions = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
    tetrahedron.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
    seeds.add("tetrahedron-footer.pial", freeSurferSurface(tetrahedron, true));
    seeds.add("tetrahedron.white", freeSurferSurface(tetrahedron, false));
}

void writeMeshSeeds(const fs::path& root)
{
    SeedWriter seeds(root, "MeshFuzzer");
    io::Mesh cube;
    for (int i = 0; i < 8; ++i)
        cube.positions.emplace_back(float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1));
    // Two counter-clockwise triangles per face, seen from outside.
    const unsigned faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                  {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
        cube.triangles.emplace_back(f[0], f[1], f[2]);
        cube.triangles.emplace_back(f[0], f[2], f[3]);
    }
    io::Mesh tetrahedron;
    tetrahedron.positions = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {0, 0, 10}};
    tetrahedron.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};

    for (std::size_t variant = 0; variant < fuzz::kMeshFiles.size(); ++variant) {
        const std::string extension = fs::path(fuzz::kMeshFiles[variant]).extension().string();
        for (const auto& [name, mesh] : {std::pair{"cube", &cube}, {"tetrahedron", &tetrahedron}}) {
            const fs::path written = seeds.folder() / (std::string(name) + extension);
            io::writeMesh(*mesh, written);
            Bytes bytes = readFile(written);
            fs::remove(written);
            seeds.addVariant(std::string(name) + "-" + extension.substr(1), std::move(bytes),
                             variant);
        }
    }
    seeds.addVariant("ascii-stl",
                     bytesOf("solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                             "vertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n"),
                     0);
    seeds.addVariant("quads-obj",
                     bytesOf("# two quads\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                             "v 0 0 1\nv 1 0 1\nvn 0 0 1\nvt 0 0\n"
                             "f 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -3 -2\n"),
                     1);
    seeds.addVariant("ascii-ply",
                     bytesOf("ply\nformat ascii 1.0\ncomment seed\nelement vertex 3\n"
                             "property float x\nproperty float y\nproperty float z\n"
                             "element face 1\nproperty list uchar int vertex_indices\n"
                             "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                     2);
}

void writeLabelTableSeeds(const fs::path& root, const fs::path& mricron)
{
    SeedWriter seeds(root, "LabelTableFuzzer");
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(mricron, error)) {
        const std::string extension = entry.path().extension().string();
        const std::string name = entry.path().filename().string();
        if (extension == ".txt") seeds.addVariant(name, readFile(entry.path()), 0);
        if (extension == ".lut") seeds.addVariant(name, readFile(entry.path()), 1);
    }
    seeds.addVariant("freesurfer-lut.txt",
                     bytesOf("#No. Label Name:                R   G   B   A\n\n"
                             "0   Unknown                     0   0   0   0\n"
                             "17  Left-Hippocampus            220 216 20  0\n"
                             "53  Right-Hippocampus           220 216 20  0\n"),
                     0);
    seeds.addVariant("slicer.ctbl",
                     bytesOf("# Color table file\n1 tissue 128 174 128 255\r\n"
                             "2 bone 241 214 145 255\r\n"),
                     0);
    seeds.addVariant("itksnap.txt",
                     bytesOf("################################################\n"
                             "# ITK-SnAP Label Description File\n"
                             "    0     0    0    0        0  0  0    \"Clear Label\"\n"
                             "    1   255    0    0        1  1  1    \"Label 1\"\n"
                             "   37   102  205  170        0.5  1  0    \"Hippocampus L\"\n"),
                     0);
    seeds.addVariant("mricron-groups.txt",
                     bytesOf("1 Precentral_L 2001\n2 Precentral_R 2002\n"
                             "; comment\n// comment\n3 Frontal_Sup_L\n"),
                     0);
    seeds.addVariant("text-colours.lut", bytesOf("# id r g b\n1 255 0 0\n2 0 255 0\n3 0 0 255\n"),
                     1);
}

void writePresetSeeds(const fs::path& root, const fs::path& presets)
{
    SeedWriter seeds(root, "PresetFuzzer");
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(presets, error))
        if (entry.path().extension() == ".json")
            seeds.add(entry.path().filename().string(), readFile(entry.path()));
    seeds.add("points-planes.json", R"({
  "volclip_preset": 1,
  "transfer_function": {"points": [{"value": 10, "opacity": 0},
                                   {"value": 80, "colour": "#ffcc99", "opacity": 0.05},
                                   {"value": 200, "colour": [1, 0.5, 0.25], "opacity": 0.5}],
                        "mode": "composite"},
  "render": {"size": [320, 200], "step": 0.75, "shading": false, "background": [0.1, 0.2, 0.3]},
  "camera": {"azimuth": -45.5, "elevation": 10, "zoom": 2, "view_up": [0, 1, 0],
             "target": [1.5, -2, 3]},
  "clip": {"planes": [{"point": [0, 0, 0], "normal": [1, 0, 0]},
                      {"point": [10, 20, 30], "normal": [0, -1, 1]}]}
})");
    // "input.json" is the preset itself: the one file a clip mesh is sure to find beside it.
    seeds.add("shapes-styles-fade.json", R"({
  "volclip_preset": 1,
  "name": "seed",
  "volume": "ch2.nii.gz",
  "labels": "aal.nii.gz",
  "label_table": "aal.nii.txt",
  "transfer_function": {"preset": "mr-brain", "window": 120, "level": 60},
  "clip": {"technique": "voxel-distance", "mode": "probe",
           "objects": [{"shape": "sphere:0,0,0,40"},
                       {"shape": "box:-10,-10,-10,10,10,10", "operation": "difference"},
                       {"shape": "cylinder:0,0,0,5,z", "operation": "intersection",
                        "technique": "depth-pair"},
                       {"mesh": "input.json"}],
           "transform": {"translate": [1, 2, 3], "rotate": [0, 90, 0], "scale": 1.5},
           "surface_shading": false, "overlay": "wireframe", "overlay_opacity": 0.5,
           "resolution": 64, "peel_layers": 8, "decimate": 0.25},
  "tags": {"enabled": true, "labels": "1-10,37,38", "untagged": "hidden",
           "boundaries": "nearest", "unclipped": "37", "opacity": 2,
           "styles": [{"labels": "37,38", "colour": [1, 0, 0], "opacity": 3, "visible": true,
                       "clipped": false, "transfer_function": {"preset": "mip"}}]},
  "fade": {"labels": "37", "width_mm": 12, "context": 0.2, "resolution": 64}
})");
}

/// DICOM elements appended one by one (PS3.5 §7.1), explicit or implicit VR, either byte order:
/// the hand-made DICOM seeds.
class DicomElements {
public:
    DicomElements(bool explicitVr, bool bigEndian) : explicit_(explicitVr), big_(bigEndian) {}

    DicomElements& header(std::uint16_t group, std::uint16_t element, const std::string& vr,
                          std::uint32_t length)
    {
        number(group, 2);
        number(element, 2);
        if (group == 0xfffe || !explicit_) {
            number(length, 4);
            return *this;
        }
        bytes_.insert(bytes_.end(), vr.begin(), vr.end());
        if (std::string("OB OD OF OL OV OW SQ SV UC UN UR UT UV").find(vr) != std::string::npos) {
            number(0, 2);
            number(length, 4);
        } else {
            number(length, 2);
        }
        return *this;
    }
    DicomElements& value(std::uint16_t group, std::uint16_t element, const std::string& vr,
                         Bytes data)
    {
        if (data.size() % 2) data.push_back(vr == "UI" || vr == "OB" ? 0 : ' ');
        header(group, element, vr, std::uint32_t(data.size()));
        bytes_ = concat(bytes_, data);
        return *this;
    }
    DicomElements& text(std::uint16_t group, std::uint16_t element, const std::string& vr,
                        const std::string& data)
    {
        return value(group, element, vr, bytesOf(data));
    }
    DicomElements& us(std::uint16_t group, std::uint16_t element, std::uint16_t data)
    {
        Bytes raw = {std::uint8_t(data & 0xff), std::uint8_t(data >> 8)};
        if (big_) std::swap(raw[0], raw[1]);
        return value(group, element, "US", raw);
    }
    DicomElements& raw(const Bytes& data)
    {
        bytes_ = concat(bytes_, data);
        return *this;
    }
    /// The image elements of a Columns x Rows greyscale slice, before its pixel data.
    DicomElements& slice(int columns, int rows, int bits)
    {
        return text(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
            .text(0x0008, 0x0060, "CS", "MR")
            .text(0x0020, 0x000e, "UI", "1.2.826.0.1.3680043.9.7433.27.9")
            .text(0x0020, 0x0032, "DS", "0\\0\\0")
            .text(0x0020, 0x0037, "DS", "1\\0\\0\\0\\1\\0")
            .us(0x0028, 0x0002, 1)
            .text(0x0028, 0x0004, "CS", "MONOCHROME2")
            .us(0x0028, 0x0010, std::uint16_t(rows))
            .us(0x0028, 0x0011, std::uint16_t(columns))
            .text(0x0028, 0x0030, "DS", "1\\1")
            .us(0x0028, 0x0100, std::uint16_t(bits))
            .us(0x0028, 0x0101, std::uint16_t(bits))
            .us(0x0028, 0x0102, std::uint16_t(bits - 1))
            .us(0x0028, 0x0103, 0);
    }
    const Bytes& bytes() const { return bytes_; }

private:
    void number(std::uint32_t data, int size)
    {
        for (int i = 0; i < size; ++i)
            bytes_.push_back(std::uint8_t(data >> (8 * (big_ ? size - 1 - i : i))));
    }

    bool explicit_;
    bool big_;
    Bytes bytes_;
};

/// Preamble, "DICM", the meta information with transfer syntax `syntax` (PS3.10 §7.1).
Bytes dicomFile(const std::string& syntax, const Bytes& dataSet)
{
    DicomElements meta(true, false);
    meta.text(0x0002, 0x0010, "UI", syntax);
    Bytes file(128, 0);
    file = concat(file, bytesOf("DICM"));
    return concat(concat(file, meta.bytes()), dataSet);
}

/// A raw deflate stream (RFC 1951), as a deflated transfer syntax holds the data set.
Bytes rawDeflate(const Bytes& data)
{
    z_stream stream{};
    if (deflateInit2(&stream, 9, Z_DEFLATED, -15, 9, Z_DEFAULT_STRATEGY) != Z_OK)
        throw Error("zlib: deflateInit2 failed");
    Bytes out(deflateBound(&stream, uLong(data.size())) + 32);
    stream.next_in = const_cast<Bytef*>(data.data());
    stream.avail_in = uInt(data.size());
    stream.next_out = out.data();
    stream.avail_out = uInt(out.size());
    const int status = deflate(&stream, Z_FINISH);
    deflateEnd(&stream);
    if (status != Z_STREAM_END) throw Error("zlib: deflate failed");
    out.resize(stream.total_out);
    return out;
}

/// The data set of a file with preamble and meta information: what follows group 0002.
Bytes withoutMeta(const Bytes& file)
{
    std::size_t at = 132;
    while (at + 8 <= file.size() && file[at] == 0x02 && file[at + 1] == 0x00) {
        const std::string vr(file.begin() + std::ptrdiff_t(at + 4),
                             file.begin() + std::ptrdiff_t(at + 6));
        const bool longForm = vr == "OB" || vr == "UN" || vr == "SQ" || vr == "UT" || vr == "OW";
        const std::size_t length =
            longForm ? std::size_t(file[at + 8]) | std::size_t(file[at + 9]) << 8 |
                           std::size_t(file[at + 10]) << 16 | std::size_t(file[at + 11]) << 24
                     : std::size_t(file[at + 6]) | std::size_t(file[at + 7]) << 8;
        at += (longForm ? 12 : 8) + length;
    }
    return Bytes(file.begin() + std::ptrdiff_t(std::min(at, file.size())), file.end());
}

/// Largest DICOM seed (scripts/fuzz.sh's max_len for DicomFuzzer): longer files are cut, which
/// keeps their headers and makes their pixel data a truncated one.
constexpr std::size_t kMaxDicomSeed = 12288;

void writeDicomSeeds(const fs::path& root, const fs::path& pydicom, const fs::path& dicom3tools)
{
    SeedWriter seeds(root, "DicomFuzzer");
    const auto addCut = [&](const std::string& name, Bytes bytes) {
        if (bytes.size() > kMaxDicomSeed) bytes.resize(kMaxDicomSeed);
        seeds.add(name, bytes);
    };
    std::error_code error;
    // pydicom's test files (every transfer syntax it has: uncompressed in the three encodings,
    // deflated, RLE, JPEG, JPEG-LS, JPEG 2000), its DICOMDIRs, and dicom3tools' examples.
    for (const fs::path& folder : {pydicom, pydicom / "dicomdirtests", dicom3tools}) {
        fs::directory_iterator it(folder, error);
        for (; !error && it != fs::directory_iterator(); it.increment(error)) {
            const fs::path& file = it->path();
            const std::string name = file.filename().string();
            const bool dicom = file.extension() == ".dcm" || name.rfind("DICOMDIR", 0) == 0;
            if (!dicom || !it->is_regular_file(error)) continue;
            addCut(folder.filename().string() + "-" + name, readFile(file));
            // Without preamble and meta information: the encoding is guessed.
            if (name.rfind("MR_small", 0) == 0) addCut("bare-" + name, withoutMeta(readFile(file)));
        }
        error.clear();
    }
    // Hand-made: a 6x4 slice in each encoding, RLE in one and in two fragments, 8-bit big
    // endian in OW words, sequences of both lengths before the image.
    Bytes pixels;
    for (int i = 0; i < 24; ++i) {
        pixels.push_back(std::uint8_t(i * 37));
        pixels.push_back(std::uint8_t(i / 5));
    }
    const auto image = [&](bool explicitVr, bool big) {
        DicomElements ds(explicitVr, big);
        ds.slice(6, 4, 16);
        Bytes ordered = pixels;
        if (big)
            for (std::size_t i = 0; i + 1 < ordered.size(); i += 2)
                std::swap(ordered[i], ordered[i + 1]);
        ds.value(0x7fe0, 0x0010, "OW", ordered);
        return ds.bytes();
    };
    seeds.add("hand-explicit.dcm", dicomFile("1.2.840.10008.1.2.1", image(true, false)));
    seeds.add("hand-implicit.dcm", dicomFile("1.2.840.10008.1.2", image(false, false)));
    seeds.add("hand-big.dcm", dicomFile("1.2.840.10008.1.2.2", image(true, true)));
    seeds.add("hand-deflated.dcm",
              dicomFile("1.2.840.10008.1.2.1.99", rawDeflate(image(true, false))));
    seeds.add("hand-bare-implicit.dcm", image(false, false));
    seeds.add("hand-bare-big.dcm", image(true, true));
    // RLE (PS3.5 Annex G): two literal segments, most significant bytes first.
    Bytes high, low;
    for (std::size_t i = 0; i < pixels.size(); i += 2) {
        low.push_back(pixels[i]);
        high.push_back(pixels[i + 1]);
    }
    Bytes rle(64, 0);
    rle[0] = 2;
    rle[4] = 64;
    rle[8] = std::uint8_t(64 + 1 + high.size());
    rle.push_back(std::uint8_t(high.size() - 1));
    rle = concat(rle, high);
    rle.push_back(std::uint8_t(low.size() - 1));
    rle = concat(rle, low);
    if (rle.size() % 2) rle.push_back(0x80);
    for (int split : {0, 70}) {
        DicomElements ds(true, false);
        ds.slice(6, 4, 16).header(0x7fe0, 0x0010, "OB", 0xffffffffu).header(0xfffe, 0xe000, "", 0);
        if (split == 0) {
            ds.header(0xfffe, 0xe000, "", std::uint32_t(rle.size())).raw(rle);
        } else {
            ds.header(0xfffe, 0xe000, "", std::uint32_t(split))
                .raw(Bytes(rle.begin(), rle.begin() + split))
                .header(0xfffe, 0xe000, "", std::uint32_t(rle.size() - std::size_t(split)))
                .raw(Bytes(rle.begin() + split, rle.end()));
        }
        ds.header(0xfffe, 0xe0dd, "", 0);
        seeds.add("hand-rle-" + std::to_string(split) + ".dcm",
                  dicomFile("1.2.840.10008.1.2.5", ds.bytes()));
    }
    {
        DicomElements ds(true, true);
        ds.slice(6, 4, 8).value(0x7fe0, 0x0010, "OW", Bytes(pixels.begin(), pixels.begin() + 24));
        seeds.add("hand-big-8bit.dcm", dicomFile("1.2.840.10008.1.2.2", ds.bytes()));
    }
    {
        DicomElements ds(true, false);
        DicomElements un(false, false);
        un.header(0xfffe, 0xe000, "", 0xffffffffu)
            .text(0x0008, 0x0100, "", "X1")
            .header(0xfffe, 0xe00d, "", 0)
            .header(0xfffe, 0xe0dd, "", 0);
        ds.text(0x0008, 0x0016, "UI", "1.2.840.10008.5.1.4.1.1.4")
            .header(0x0008, 0x1140, "SQ", 0xffffffffu)
            .header(0xfffe, 0xe000, "", 0xffffffffu)
            .text(0x0008, 0x1150, "UI", "1.2.3")
            .header(0x0008, 0x1155, "SQ", 20)
            .header(0xfffe, 0xe000, "", 12)
            .text(0x0008, 0x0100, "SH", "CODE")
            .header(0xfffe, 0xe00d, "", 0)
            .header(0xfffe, 0xe0dd, "", 0)
            .header(0x0009, 0x1010, "UN", 0xffffffffu)
            .raw(un.bytes());
        DicomElements rest(true, false);
        rest.text(0x0020, 0x000e, "UI", "1.2.826.0.1.3680043.9.7433.27.9")
            .us(0x0028, 0x0002, 1)
            .text(0x0028, 0x0004, "CS", "MONOCHROME1")
            .us(0x0028, 0x0010, 4)
            .us(0x0028, 0x0011, 6)
            .us(0x0028, 0x0100, 16)
            .us(0x0028, 0x0101, 12)
            .us(0x0028, 0x0102, 11)
            .us(0x0028, 0x0103, 1)
            .value(0x7fe0, 0x0010, "OW", pixels);
        seeds.add("hand-sequences.dcm",
                  dicomFile("1.2.840.10008.1.2.1", concat(ds.bytes(), rest.bytes())));
    }
}

} // namespace

int main(int argc, char** argv)
{
    if (argc != 6) {
        std::fprintf(stderr,
                     "usage: %s SEEDS_DIR PRESETS_DIR MRICRON_TEMPLATES_DIR PYDICOM_TEST_FILES "
                     "DICOM3TOOLS_EXAMPLES\n",
                     argv[0]);
        return 2;
    }
    const fs::path root = argv[1];
    const fs::path presets = argv[2];
    const fs::path mricron = argv[3];
    const fs::path pydicom = argv[4];
    const fs::path dicom3tools = argv[5];
    try {
        const auto crops = realCrops(mricron);
        if (crops.empty())
            std::fprintf(stderr, "MakeFuzzSeeds: no mricron-data in %s: seeds without real files\n",
                         mricron.c_str());
        writeNiftiSeeds(root, mricron, crops);
        writeNrrdSeeds(root, crops);
        writeMetaImageSeeds(root, crops);
        writeMghSeeds(root, crops);
        writeMeshSeeds(root);
        writeSurfaceSeeds(root);
        writeLabelTableSeeds(root, mricron);
        writePresetSeeds(root, presets);
        writeDicomSeeds(root, pydicom, dicom3tools);
    } catch (const std::exception& error) {
        std::fprintf(stderr, "MakeFuzzSeeds: %s\n", error.what());
        return 1;
    }
    return 0;
}
