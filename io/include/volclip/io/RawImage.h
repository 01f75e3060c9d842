#pragma once

#include "volclip/io/DicomSeries.h"
#include "volclip/io/Grid.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace volclip::io {

enum class ScalarType { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

const char* scalarTypeName(ScalarType type);
std::size_t scalarTypeSize(ScalarType type);
bool isIntegerType(ScalarType type);

enum class ImageFormat { Nifti1, Nifti2, Nrrd, MetaImage, Dicom, Mgh };
const char* imageFormatName(ImageFormat format);

/// An image as stored in its file: one scalar per voxel (the first frame of a 4D file), values
/// after the file's own scaling (NIfTI scl_slope/scl_inter) are given by `value(i)`.
struct RawImage {
    ImageFormat format = ImageFormat::Nifti1;
    Grid grid;
    ScalarType type = ScalarType::UInt8;
    /// Native-endian voxel values, x fastest, grid.voxelCount() * scalarTypeSize(type) bytes.
    std::vector<std::uint8_t> bytes;
    /// Intensity in scanner units = slope * stored + intercept (1, 0 when the file has none).
    double slope = 1.0;
    double intercept = 0.0;
    /// Frames in the file along the 4th dimension (a time series, diffusion directions); one of
    /// them is loaded, `frame`.
    int frames = 1;
    int frame = 0;
    /// Which transform gave worldFromVoxel: "sform", "qform", "pixdim", "space directions", ...
    std::string geometrySource;
    /// Of a DICOM image: the series it is (uid, description, modality, slices).
    std::optional<DicomSeries> series;

    /// Stored value of voxel `index` converted to double, before slope/intercept.
    double storedValue(std::size_t index) const;
    /// Value of voxel `index` in scanner units.
    double value(std::size_t index) const { return slope * storedValue(index) + intercept; }
};

/// What to read of a file that holds more than one image.
struct ImageReadOptions {
    /// Of a 4D file, this frame (0: the first).
    int frame = 0;
    /// Of a DICOM folder with several series: "N" (1-based, listDicomSeries' numbering) or a
    /// SeriesInstanceUID. Empty: the folder's only series (several: Error listing them).
    std::string series;
};

/// Bytes of memory this process may have: the machine's physical memory, or less under a
/// ulimit (RLIMIT_DATA, RLIMIT_AS). What the readers check a file's claims against.
std::uint64_t memoryLimitBytes();

/// Read any supported image (NIfTI-1/2 .nii/.nii.gz/.hdr, NRRD .nrrd/.nhdr, MetaImage .mha/.mhd,
/// FreeSurfer MGH .mgh/.mgz/.mgh.gz, DICOM: a folder holding a series, or one file, see
/// isDicomPath), chosen by extension and
/// checked by magic. Throws volclip::Error naming the file on bad input, a frame or series the
/// file does not have included. Never modifies the file.
RawImage readImage(const std::filesystem::path& path, const ImageReadOptions& options);
/// readImage of frame `frame` (0: the first), no series chosen.
RawImage readImage(const std::filesystem::path& path, int frame = 0);

} // namespace volclip::io
