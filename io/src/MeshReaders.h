#pragma once

// volclip's own readers of the mesh formats whose OpenMesh readers cannot take bad input.
// Not public API: io::readMesh chooses them by extension.

#include "volclip/io/Mesh.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>

namespace volclip::io::detail {

/// PLY, ASCII or binary of either byte order: the x, y, z of the "vertex" element and the
/// vertex_indices (or vertex_index) lists of the "face" element; every other element and
/// property is read past. Throws Error naming the file on bad input.
Mesh readPly(const std::filesystem::path& path);

/// Wavefront OBJ: the "v" and "f" statements (corners v, v/vt, v//vn, v/vt/vn, negative ones
/// counting back); every other statement is ignored. Throws Error naming the file on bad input.
Mesh readObj(const std::filesystem::path& path);

/// ASCII OFF (and COFF, NOFF, STOFF and their combinations: what follows a vertex's x, y, z or
/// a face's corners on its line is ignored). Throws Error naming the file on bad input.
Mesh readOff(const std::filesystem::path& path);

/// More vertices or triangles than any cortical surface has (a pial surface has about 150 000
/// vertices, a high-resolution one a few million); a lying header is refused above it.
inline constexpr std::uint64_t kMaxSurfaceElements = std::uint64_t(1) << 27;

/// What reading a surface of `vertices` and `triangles` needs beyond the arrays it decodes:
/// the mesh made of them (float32 x, y, z a vertex, uint32 corners a triangle).
inline constexpr std::uint64_t meshBytes(std::uint64_t vertices, std::uint64_t triangles)
{
    return 12 * (vertices + triangles);
}

/// Whether the file starts with a FreeSurfer triangle surface's magic bytes FF FF FE.
bool hasFreeSurferSurfaceMagic(const std::filesystem::path& path);

/// FreeSurfer binary triangle surface (SurfaceReaders.cpp), moved from tkregister RAS to
/// scanner RAS with its footer's c_ras, else `centreRas`, else left as it is (Mesh::space and
/// Mesh::spaceWarning say which). The second form reads bytes in memory that stand for `path`
/// (the fuzz target). Throws Error naming the file on bad input.
Mesh readFreeSurferSurface(const std::filesystem::path& path,
                           const std::optional<glm::dvec3>& centreRas);
Mesh readFreeSurferSurface(const std::filesystem::path& path, const std::uint8_t* data,
                           std::size_t size, const std::optional<glm::dvec3>& centreRas);

/// GIfTI surface (GiftiReader.cpp) through nifticlib's GIfTI library: the first
/// NIFTI_INTENT_POINTSET and NIFTI_INTENT_TRIANGLE arrays, the POINTSET's coordinate system
/// transform applied; ExternalFileBinary data from a file in the GIfTI's folder. Throws Error
/// naming the file on bad input.
Mesh readGifti(const std::filesystem::path& path);

} // namespace volclip::io::detail

namespace volclip::io::detail {

/// Writers of a mesh with colours (Mesh.h says what each format keeps), to `temporary`; the
/// messages name `target`. writeColouredObj also writes `mtlTemporary`, the material library
/// named `mtlName` in the OBJ. Throw Error when a file cannot be written.
void writeColouredPly(const Mesh& mesh, const std::filesystem::path& target,
                      const std::filesystem::path& temporary);
void writeColouredStl(const Mesh& mesh, const std::filesystem::path& target,
                      const std::filesystem::path& temporary);
void writeColouredOff(const Mesh& mesh, const std::filesystem::path& target,
                      const std::filesystem::path& temporary);
void writeColouredObj(const Mesh& mesh, const std::filesystem::path& target,
                      const std::filesystem::path& temporary, const std::string& mtlName);
void writeObjMaterials(const Mesh& mesh, const std::filesystem::path& target,
                       const std::filesystem::path& temporary);

} // namespace volclip::io::detail
