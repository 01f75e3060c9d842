#pragma once

#include "volclip/io/Grid.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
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

    /// The space the file's coordinates were in and how they were moved to world mm, for
    /// `info` ("scanner RAS (tkregister RAS + c_ras of the volume-info footer)"); empty for
    /// the formats that store world mm (STL, OBJ, PLY, OFF).
    std::string space;
    /// Set when the reader had to take the coordinates as they are without knowing their
    /// space (a FreeSurfer surface with no c_ras): for the front end to show.
    std::string spaceWarning;
};

/// What readMesh needs to place a surface that does not say where it lies.
struct MeshReadOptions {
    /// c_ras of the volume a FreeSurfer surface belongs to (freeSurferCentreRas of an MGH/MGZ
    /// volume's grid): added to the surface's tkregister RAS when its footer has none.
    std::optional<glm::dvec3> surfaceCentreRas;
};

/// FreeSurfer's c_ras of an MGH/MGZ volume: the world position of voxel dims / 2,
/// worldFromVoxel * (dims / 2); tkregister RAS + c_ras = scanner RAS.
glm::dvec3 freeSurferCentreRas(const Grid& grid);

/// Whether `path` names a volume whose c_ras places FreeSurfer surfaces (.mgh, .mgz, .mgh.gz).
bool isFreeSurferVolumePath(const std::filesystem::path& path);

/// Whether readMesh takes the file: a mesh extension (.stl .obj .ply .off .gii) or a FreeSurfer
/// surface's magic bytes at the start, whatever its name (lh.pial).
bool isMeshFile(const std::filesystem::path& path);

/// Read STL (ASCII or binary), OBJ, PLY (ASCII or binary) or OFF (ASCII), chosen by extension,
/// GIfTI surfaces (.gii, .surf.gii: the POINTSET and TRIANGLE arrays, the POINTSET's transform
/// applied) and FreeSurfer triangle surfaces (recognised by their magic bytes whatever the
/// name; moved from tkregister RAS to scanner RAS as docs/formats.md says); polygons become fans
/// of triangles. Throws volclip::Error naming the file when it is missing, unreadable, malformed
/// (counts the file cannot hold, corners that are not vertices), or holds no triangles.
Mesh readMesh(const std::filesystem::path& path, const MeshReadOptions& options = {});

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
