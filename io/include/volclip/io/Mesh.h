#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace volclip::io {

/// A triangle mesh in world mm (RAS). Triangles index `positions`; a closed mesh is oriented
/// with counter-clockwise triangles seen from outside (normals point out).
struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;

    /// A named, coloured part of the surface (the label it bounds).
    struct Part {
        std::string name;
        glm::u8vec3 colour{200, 200, 200};
    };
    /// Optional colours: the part of each triangle (an index into `parts`) and one colour per
    /// vertex. Empty when the mesh has none; the readers leave them empty.
    std::vector<Part> parts;
    std::vector<std::uint32_t> trianglePart;
    std::vector<glm::u8vec3> vertexColours;

    bool hasColours() const { return !trianglePart.empty() || !vertexColours.empty(); }
};

/// Read STL (ASCII or binary), OBJ, PLY (ASCII or binary) or OFF (ASCII), chosen by extension;
/// polygons become fans of triangles. Throws volclip::Error naming the file when it is missing,
/// unreadable, malformed (counts the file cannot hold, corners that are not vertices), or holds
/// no triangles.
Mesh readMesh(const std::filesystem::path& path);

/// Write STL (binary), OBJ, PLY (binary) or OFF by extension, atomically. Throws volclip::Error.
/// A mesh with colours keeps them where the format can:
/// - PLY: `uchar red green blue` per vertex (vertexColours) and per face (its part's colour);
/// - STL: each facet's part colour in its attribute bytes, VisCAM/SolidView's 15-bit
///   convention (bit 15 set: valid; red in bits 10-14, green 5-9, blue 0-4);
/// - OBJ: a material per part in objMaterialsPath(path) beside it (`Kd` its colour), the faces
///   grouped by `usemtl`; both files written to temporaries, then renamed, the .mtl first;
/// - OFF: `COFF`, a vertex's colour after its position (R G B A, 0-255).
void writeMesh(const Mesh& mesh, const std::filesystem::path& path);

/// The materials file writeMesh writes beside a coloured OBJ: `<stem>.mtl`, blanks in its name
/// replaced by '_' (`mtllib` separates names by blanks): `my mesh.obj` -> `my_mesh.mtl`.
std::filesystem::path objMaterialsPath(const std::filesystem::path& objPath);

} // namespace volclip::io
