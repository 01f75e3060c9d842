#pragma once

#include "volclip/io/RawImage.h"

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace volclip::io {

struct NrrdWriteOptions {
    /// gzip encoding (default), else raw.
    bool gzip = true;
    /// `key:=value` lines written after the fields, in this order (3D Slicer's segment keys).
    std::vector<std::pair<std::string, std::string>> keyValues;
};

/// Write a 3D NRRD file: `.nrrd` with the data attached, or `.nhdr` with the data beside it in
/// `<stem>.raw.gz` (`<stem>.raw` when not gzipped). Little-endian; `space:
/// left-posterior-superior` (what 3D Slicer writes) with `space directions` and `space origin`
/// from image.grid.worldFromVoxel, so readImage gives back the same grid. The image must have
/// slope 1 and intercept 0 (NRRD has no scaling). Every file is written to a temporary name and
/// renamed when complete. Throws Error when the path cannot be written.
void writeNrrd(const RawImage& image, const std::filesystem::path& path,
               const NrrdWriteOptions& options = {});

/// The files writeImage (writeNrrd with `gzip`) writes for `path`: the path itself and, for a
/// `.nhdr`, its data file `<stem>.raw.gz` (`<stem>.raw`), last.
std::vector<std::filesystem::path> imageFilesWritten(const std::filesystem::path& path,
                                                     bool gzip = true);

/// Write a FreeSurfer MGH file: `.mgz` or `.mgh.gz` gzipped, `.mgh` plain; one frame, big-endian,
/// with delta, Mdc and c_ras from image.grid.worldFromVoxel so readImage gives back the same
/// grid. Types MGH lacks are widened (int8 to short, uint16 to int, float64 to float); an image
/// with slope/intercept is written as float values. Written to a temporary name and renamed when
/// complete. Throws Error when the grid is sheared (MGH holds perpendicular axes only), a uint32
/// value does not fit an int, or the path cannot be written.
void writeMgh(const RawImage& image, const std::filesystem::path& path);

/// The image extensions writeImage takes.
inline const std::vector<std::string> kImageWriteExtensions = {".nii",  ".nii.gz", ".nrrd",
                                                               ".nhdr", ".mgz",    ".mgh"};

/// writeNifti, writeNrrd or writeMgh by the path's extension (.nii, .nii.gz, .nrrd, .nhdr, .mgz,
/// .mgh, .mgh.gz). Throws Error for another extension or when the path cannot be written.
void writeImage(const RawImage& image, const std::filesystem::path& path);

} // namespace volclip::io
