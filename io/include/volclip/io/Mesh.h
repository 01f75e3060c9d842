#pragma once

#include <glm/glm.hpp>

#include <filesystem>
#include <vector>

namespace volclip::io {

/// A triangle mesh in world mm (RAS). Triangles index `positions`; a closed mesh is oriented
/// with counter-clockwise triangles seen from outside (normals point out).
struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;
};

/// Read STL (ASCII or binary), OBJ, PLY (ASCII or binary) or OFF (ASCII), chosen by extension;
/// polygons become fans of triangles. Throws volclip::Error naming the file when it is missing,
/// unreadable, malformed (counts the file cannot hold, corners that are not vertices), or holds
/// no triangles.
Mesh readMesh(const std::filesystem::path& path);

/// Write STL (binary), OBJ, PLY (binary) or OFF by extension, atomically. Throws volclip::Error.
void writeMesh(const Mesh& mesh, const std::filesystem::path& path);

} // namespace volclip::io
