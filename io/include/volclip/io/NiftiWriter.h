#pragma once

#include "volclip/io/RawImage.h"

#include <filesystem>

namespace volclip::io {

/// Write a NIfTI-1 file (.nii or .nii.gz by extension) with sform and qform set from
/// image.grid.worldFromVoxel (qform gets the closest rigid+scale part). Written to a temporary
/// name and renamed when complete. Throws Error when the path cannot be written.
void writeNifti(const RawImage& image, const std::filesystem::path& path);

} // namespace volclip::io
