#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

namespace volclip::gl {

/// Bytes of GPU memory that the current context's live textures, buffers and renderbuffers
/// hold, from what the GL itself reports about each (sizes, formats, levels), with the object
/// names 1 .. maxName looked at. Requires a current context. For checking a renderer's own
/// account of its memory against the GL's.
std::size_t allocatedBytes(unsigned maxName = 4096);

/// Bytes of GPU memory free for textures as the driver reports them, where it reports any
/// (GL_NVX_gpu_memory_info, GL_ATI_meminfo); nullopt where it does not (Mesa's llvmpipe, Intel).
/// The environment variable VOLCLIP_GPU_MEMORY ("512M", "2G", bytes) stands for the driver's
/// figure when set: to keep volclip below a share of a GPU other programs use too, and for
/// tests. Requires a current context.
std::optional<std::uint64_t> reportedFreeGpuBytes();

} // namespace volclip::gl
