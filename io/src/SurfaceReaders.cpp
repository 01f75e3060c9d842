// FreeSurfer's binary triangle surfaces, read here: the counts checked against the file and
// the memory limit before anything is allocated. GIfTI surfaces are GiftiReader.cpp's.

#include "MeshReaders.h"

#include "ReaderSupport.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

std::uint32_t bigEndian32(const std::uint8_t* p)
{
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
           std::uint32_t(p[3]);
}

float bigEndianFloat(const std::uint8_t* p)
{
    const std::uint32_t bits = bigEndian32(p);
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

std::string vectorText(const glm::dvec3& v)
{
    std::string text = "(";
    text += numberText(v.x) + ", " + numberText(v.y) + ", " + numberText(v.z);
    return text + ")";
}

/// The volume-info footer after the faces (nibabel's _read_volume_info): the tag 20 (or 2, 0,
/// 20), then the lines "valid = 1", "filename = ...", "volume = W H D", "voxelsize = ...",
/// "xras = ...", "yras = ...", "zras = ...", "cras = X Y Z"; what follows is other tags.
/// The c_ras when the footer is there and valid.
std::optional<glm::dvec3> readVolumeInfo(const fs::path& path, const std::uint8_t* begin,
                                         const std::uint8_t* end)
{
    std::size_t left = std::size_t(end - begin);
    if (left < 4) return std::nullopt;
    const std::uint8_t* p = begin;
    if (bigEndian32(p) == 20) {
        p += 4;
    } else if (left >= 12 && bigEndian32(p) == 2 && bigEndian32(p + 4) == 0 &&
               bigEndian32(p + 8) == 20) {
        p += 12;
    } else {
        return std::nullopt; // another tag (a command line, ...): no volume info
    }
    static constexpr std::array<std::string_view, 8> kKeys = {
        "valid", "filename", "volume", "voxelsize", "xras", "yras", "zras", "cras"};
    bool valid = false;
    glm::dvec3 cras{0.0};
    for (std::string_view key : kKeys) {
        const std::uint8_t* lineEnd = std::find(p, end, std::uint8_t('\n'));
        if (lineEnd == end && key != "cras")
            fail(path, "volume-info footer: truncated before its '" + std::string(key) + "' line");
        const std::string line(reinterpret_cast<const char*>(p), std::size_t(lineEnd - p));
        p = lineEnd == end ? end : lineEnd + 1;
        const std::size_t equals = line.find('=');
        if (equals == std::string::npos || trim(line.substr(0, equals)) != key ||
            line.find('=', equals + 1) != std::string::npos)
            fail(path, "volume-info footer: expected '" + std::string(key) + " = ...', found " +
                           quotedText(trim(line)));
        const std::string value = trim(line.substr(equals + 1));
        if (key == "valid") valid = !value.empty() && value[0] == '1';
        if (key == "cras") {
            const std::vector<double> numbers =
                parseNumbers(path, "volume-info footer cras", value);
            if (numbers.size() != 3 || !std::isfinite(numbers[0]) || !std::isfinite(numbers[1]) ||
                !std::isfinite(numbers[2]))
                fail(path, "volume-info footer: cras is not three finite numbers");
            cras = {numbers[0], numbers[1], numbers[2]};
        }
    }
    if (!valid) return std::nullopt;
    return cras;
}

void placeFreeSurfer(const fs::path& path, Mesh& mesh, const std::optional<glm::dvec3>& footer,
                     const std::optional<glm::dvec3>& fromVolume)
{
    const std::optional<glm::dvec3> cras = footer ? footer : fromVolume;
    if (!cras) {
        mesh.space = "tkregister RAS, taken as scanner RAS (no c_ras: no volume-info footer "
                     "and no MGH/MGZ volume)";
        mesh.spaceWarning = path.string() +
                            ": FreeSurfer surface without a c_ras (no volume-info footer, no "
                            ".mgh/.mgz volume): its tkregister RAS is taken as scanner RAS";
        return;
    }
    mesh.space = "scanner RAS (tkregister RAS + c_ras " + vectorText(*cras) + " of " +
                 (footer ? "the volume-info footer" : "the MGH/MGZ volume") + ")";
    const glm::vec3 shift(*cras);
    for (glm::vec3& p : mesh.positions) p += shift;
}

} // namespace

bool hasFreeSurferSurfaceMagic(const fs::path& path)
{
    std::FILE* file = std::fopen(path.string().c_str(), "rb");
    if (!file) return false;
    std::uint8_t magic[3] = {0, 0, 0};
    const std::size_t got = std::fread(magic, 1, 3, file);
    std::fclose(file);
    return got == 3 && magic[0] == 0xFF && magic[1] == 0xFF && magic[2] == 0xFE;
}

Mesh readFreeSurferSurface(const fs::path& path, const std::optional<glm::dvec3>& centreRas)
{
    const WholeFile file(path);
    return readFreeSurferSurface(path, file.data(), file.size(), centreRas);
}

Mesh readFreeSurferSurface(const fs::path& path, const std::uint8_t* data, std::size_t size,
                           const std::optional<glm::dvec3>& centreRas)
{
    const std::uint8_t* const end = data + size;
    if (size < 3 || data[0] != 0xFF || data[1] != 0xFF || data[2] != 0xFE)
        fail(path, "not a FreeSurfer triangle surface (no magic bytes FF FF FE)");
    // "created by ...\n\n", read as nibabel does: a line, then the next line.
    const std::uint8_t* p = std::find(data + 3, end, std::uint8_t('\n'));
    if (p != end) p = std::find(p + 1, end, std::uint8_t('\n'));
    if (p == end) fail(path, "truncated: the 'created by' line does not end in two newlines");
    ++p;
    if (end - p < 8) fail(path, "truncated: no vertex and face counts");
    const std::int32_t vertices = std::int32_t(bigEndian32(p));
    const std::int32_t faces = std::int32_t(bigEndian32(p + 4));
    p += 8;
    if (vertices <= 0 || faces <= 0)
        fail(path, std::to_string(vertices) + " vertices and " + std::to_string(faces) +
                       " faces: both must be positive");
    const std::uint64_t need = 12 * (std::uint64_t(vertices) + std::uint64_t(faces));
    const std::uint64_t have = std::uint64_t(end - p);
    if (need > have)
        fail(path, "truncated: " + std::to_string(vertices) + " vertices and " +
                       std::to_string(faces) + " faces need " + std::to_string(need) +
                       " bytes, the file has " + std::to_string(have) + " after its header");
    // The arrays are read where they lie in the file (its bytes checked when it was read):
    // what reading needs besides is the mesh.
    requireDecodedSize(path, meshBytes(std::uint64_t(vertices), std::uint64_t(faces)),
                       "surface (its vertex and triangle arrays)");

    Mesh mesh;
    mesh.positions.resize(std::size_t(vertices));
    for (std::size_t v = 0; v < mesh.positions.size(); ++v, p += 12) {
        const glm::vec3 position(bigEndianFloat(p), bigEndianFloat(p + 4), bigEndianFloat(p + 8));
        if (!std::isfinite(position.x) || !std::isfinite(position.y) || !std::isfinite(position.z))
            fail(path, "vertex " + std::to_string(v) + " is not finite");
        mesh.positions[v] = position;
    }
    mesh.triangles.resize(std::size_t(faces));
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f, p += 12) {
        const glm::uvec3 t(bigEndian32(p), bigEndian32(p + 4), bigEndian32(p + 8));
        for (int i = 0; i < 3; ++i)
            if (t[i] >= std::uint32_t(vertices))
                fail(path, "face " + std::to_string(f) + ": vertex " +
                               std::to_string(std::int32_t(t[i])) + " is not one of the " +
                               std::to_string(vertices) + " vertices");
        mesh.triangles[f] = t;
    }
    placeFreeSurfer(path, mesh, readVolumeInfo(path, p, end), centreRas);
    return mesh;
}

} // namespace volclip::io::detail
