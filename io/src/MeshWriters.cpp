// Writers of meshes with colours. OpenMesh writes the plain meshes (MeshIo.cpp); these keep a
// colour per vertex and per triangle's part where each format has room for one.

#include "MeshReaders.h"

#include "volclip/core/Error.h"

#include <bit>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

/// Enough digits that a float survives the text formats bit for bit.
constexpr int kTextPrecision = 9;

/// A vertex colour and a triangle colour for every vertex and triangle, whichever of the two
/// the mesh gives (a vertex takes the part of its first triangle; a triangle without parts its
/// first corner's colour).
struct CompleteColours {
    std::vector<glm::u8vec3> vertex;
    std::vector<glm::u8vec3> triangle;
};

CompleteColours completeColours(const Mesh& mesh)
{
    VOLCLIP_CHECK(mesh.trianglePart.empty() || mesh.trianglePart.size() == mesh.triangles.size());
    VOLCLIP_CHECK(mesh.vertexColours.empty() || mesh.vertexColours.size() == mesh.positions.size());
    CompleteColours colours;
    const glm::u8vec3 grey(200, 200, 200);
    colours.triangle.assign(mesh.triangles.size(), grey);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        if (!mesh.trianglePart.empty()) {
            VOLCLIP_CHECK(mesh.trianglePart[t] < mesh.parts.size());
            colours.triangle[t] = mesh.parts[mesh.trianglePart[t]].colour;
        } else if (!mesh.vertexColours.empty()) {
            colours.triangle[t] = mesh.vertexColours[mesh.triangles[t].x];
        }
    }
    if (!mesh.vertexColours.empty()) {
        colours.vertex = mesh.vertexColours;
    } else {
        colours.vertex.assign(mesh.positions.size(), grey);
        std::vector<bool> seen(mesh.positions.size(), false);
        for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
            for (int c = 0; c < 3; ++c) {
                const unsigned v = mesh.triangles[t][c];
                if (!seen[v]) colours.vertex[v] = colours.triangle[t];
                seen[v] = true;
            }
    }
    return colours;
}

class BinaryOut {
public:
    BinaryOut(const fs::path& target, const fs::path& temporary)
        : target_(target), out_(temporary, std::ios::binary)
    {
        if (!out_) throw Error(target.string() + ": cannot write: " + std::strerror(errno));
    }
    template <typename T>
    void put(T value)
    {
        unsigned char bytes[sizeof(T)];
        std::memcpy(bytes, &value, sizeof(T));
        if constexpr (std::endian::native == std::endian::big)
            for (std::size_t i = 0; i < sizeof(T) / 2; ++i)
                std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
        out_.write(reinterpret_cast<const char*>(bytes), sizeof(T));
    }
    void text(const std::string& text) { out_.write(text.data(), std::streamsize(text.size())); }
    void finish()
    {
        out_.close();
        if (!out_) throw Error(target_.string() + ": cannot write mesh");
    }

private:
    fs::path target_;
    std::ofstream out_;
};

std::ofstream openText(const fs::path& target, const fs::path& temporary)
{
    std::ofstream out(temporary);
    if (!out) throw Error(target.string() + ": cannot write: " + std::strerror(errno));
    out.precision(kTextPrecision);
    return out;
}

void finishText(std::ofstream& out, const fs::path& target)
{
    out.close();
    if (!out) throw Error(target.string() + ": cannot write mesh");
}

/// Material names: the part's name with spaces as underscores, made unique.
std::vector<std::string> materialNames(const Mesh& mesh)
{
    std::vector<std::string> names;
    std::set<std::string> used;
    for (std::size_t p = 0; p < mesh.parts.size(); ++p) {
        std::string name =
            mesh.parts[p].name.empty() ? "part_" + std::to_string(p) : mesh.parts[p].name;
        for (char& c : name)
            if (std::isspace(static_cast<unsigned char>(c)) || c == '#') c = '_';
        if (used.count(name)) name += "_" + std::to_string(p);
        used.insert(name);
        names.push_back(name);
    }
    return names;
}

} // namespace

void writeColouredPly(const Mesh& mesh, const fs::path& target, const fs::path& temporary)
{
    const CompleteColours colours = completeColours(mesh);
    BinaryOut out(target, temporary);
    out.text("ply\nformat binary_little_endian 1.0\ncomment volclip: colours of the labels\n"
             "element vertex " +
             std::to_string(mesh.positions.size()) +
             "\nproperty float x\nproperty float y\nproperty float z\n"
             "property uchar red\nproperty uchar green\nproperty uchar blue\n"
             "element face " +
             std::to_string(mesh.triangles.size()) +
             "\nproperty list uchar int vertex_indices\n"
             "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n");
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        for (int a = 0; a < 3; ++a) out.put<float>(mesh.positions[v][a]);
        for (int c = 0; c < 3; ++c) out.put<std::uint8_t>(colours.vertex[v][c]);
    }
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        out.put<std::uint8_t>(3);
        for (int c = 0; c < 3; ++c) out.put<std::int32_t>(std::int32_t(mesh.triangles[t][c]));
        for (int c = 0; c < 3; ++c) out.put<std::uint8_t>(colours.triangle[t][c]);
    }
    out.finish();
}

void writeColouredStl(const Mesh& mesh, const fs::path& target, const fs::path& temporary)
{
    const CompleteColours colours = completeColours(mesh);
    BinaryOut out(target, temporary);
    // Not "COLOR=" in the header: that marks Materialise's other convention.
    std::string header = "volclip binary STL; facet colours: VisCAM/SolidView 15-bit RGB";
    header.resize(80, ' ');
    out.text(header);
    out.put<std::uint32_t>(std::uint32_t(mesh.triangles.size()));
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::uvec3& tri = mesh.triangles[t];
        const glm::vec3 a = mesh.positions[tri.x], b = mesh.positions[tri.y],
                        c = mesh.positions[tri.z];
        glm::vec3 normal = glm::cross(b - a, c - a);
        const float length = glm::length(normal);
        normal = length > 0.0f ? normal / length : glm::vec3(0.0f);
        for (const glm::vec3& p : {normal, a, b, c})
            for (int axis = 0; axis < 3; ++axis) out.put<float>(p[axis]);
        const glm::u8vec3 colour = colours.triangle[t];
        const auto five = [](std::uint8_t channel) {
            return std::uint16_t((channel * 31 + 127) / 255);
        };
        out.put<std::uint16_t>(std::uint16_t(0x8000u | (five(colour.r) << 10) |
                                             (five(colour.g) << 5) | five(colour.b)));
    }
    out.finish();
}

void writeColouredOff(const Mesh& mesh, const fs::path& target, const fs::path& temporary)
{
    const CompleteColours colours = completeColours(mesh);
    std::ofstream out = openText(target, temporary);
    out << "COFF\n" << mesh.positions.size() << ' ' << mesh.triangles.size() << " 0\n";
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        const glm::vec3& p = mesh.positions[v];
        const glm::u8vec3 c = colours.vertex[v];
        out << p.x << ' ' << p.y << ' ' << p.z << ' ' << int(c.r) << ' ' << int(c.g) << ' '
            << int(c.b) << " 255\n";
    }
    for (const glm::uvec3& t : mesh.triangles)
        out << "3 " << t.x << ' ' << t.y << ' ' << t.z << '\n';
    finishText(out, target);
}

void writeObjMaterials(const Mesh& mesh, const fs::path& target, const fs::path& temporary)
{
    std::ofstream out = openText(target, temporary);
    out.precision(6);
    out << "# volclip: one material per label\n";
    const std::vector<std::string> names = materialNames(mesh);
    for (std::size_t p = 0; p < mesh.parts.size(); ++p) {
        const glm::u8vec3 c = mesh.parts[p].colour;
        out << "\nnewmtl " << names[p] << "\nKa 0 0 0\nKd " << c.r / 255.0 << ' ' << c.g / 255.0
            << ' ' << c.b / 255.0 << "\nKs 0 0 0\nd 1\nillum 1\n";
    }
    finishText(out, target);
}

void writeColouredObj(const Mesh& mesh, const fs::path& target, const fs::path& temporary,
                      const std::string& mtlName)
{
    VOLCLIP_CHECK(mesh.trianglePart.size() == mesh.triangles.size());
    std::ofstream out = openText(target, temporary);
    out << "# volclip\nmtllib " << mtlName << '\n';
    for (const glm::vec3& p : mesh.positions)
        out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
    const std::vector<std::string> names = materialNames(mesh);
    // Faces grouped by part, each group under its material.
    std::map<std::uint32_t, std::vector<std::size_t>> byPart;
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
        byPart[mesh.trianglePart[t]].push_back(t);
    for (const auto& [part, triangles] : byPart) {
        out << "g " << names[part] << "\nusemtl " << names[part] << '\n';
        for (std::size_t t : triangles) {
            const glm::uvec3& tri = mesh.triangles[t];
            out << "f " << tri.x + 1 << ' ' << tri.y + 1 << ' ' << tri.z + 1 << '\n';
        }
    }
    finishText(out, target);
}

} // namespace volclip::io::detail
