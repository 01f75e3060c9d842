#pragma once

// volclip's own readers of the mesh formats whose OpenMesh readers cannot take bad input.
// Not public API: io::readMesh chooses them by extension.

#include "volclip/io/Mesh.h"

#include <filesystem>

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

} // namespace volclip::io::detail
