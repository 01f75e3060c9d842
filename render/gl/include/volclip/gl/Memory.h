#pragma once

#include <cstddef>

namespace volclip::gl {

/// Bytes of GPU memory that the current context's live textures, buffers and renderbuffers
/// hold, from what the GL itself reports about each (sizes, formats, levels), with the object
/// names 1 .. maxName looked at. Requires a current context. For checking a renderer's own
/// account of its memory against the GL's.
std::size_t allocatedBytes(unsigned maxName = 4096);

} // namespace volclip::gl
