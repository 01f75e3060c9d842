#pragma once

#include "volclip/io/DicomSeries.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/SlicerSegmentation.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace volclip::scene {

/// What `volclip info` shows of one image: the image, its finite range and its labels.
struct ImageSummary {
    io::RawImage image;
    double minValue = 0.0;
    double maxValue = 0.0;
    std::uint64_t nonFinite = 0;       // NaN and Inf voxels, left out of the range
    std::vector<std::uint32_t> labels; // distinct non-zero values of an integer image
    std::optional<io::LabelTable> table;
};

/// Read `path` (series `series` of a DICOM folder, the only one when empty) and summarize it.
/// Throws Error when it cannot be read or no voxel is finite.
ImageSummary summarizeImage(const std::filesystem::path& path, const std::string& series);

/// A 3D Slicer segmentation: its flattened label map described like any label map, then its
/// segments (ID in volclip, name, colour, layer and LabelValue in the file).
ImageSummary summarizeSegmentation(const io::SlicerSegmentation& segmentation);

/// The JSON of `info --json` for an image: file, format, dims, spacing, world_from_voxel, ...
nlohmann::json imageSummaryJson(const std::filesystem::path& path, const ImageSummary& summary);

/// The JSON of `info --json` for a DICOM folder listed as its series.
nlohmann::json seriesListJson(const std::filesystem::path& path, const io::DicomScan& scan);

/// What a DICOM scan could not read, and where it stopped: "unreadable" [{file, message}] and
/// "scan_stopped" ("" when it looked at everything).
void addScanProblems(nlohmann::json& json, const io::DicomScan& scan);

/// Whether `path` is listed as a tree of series rather than shown as one volume: several
/// series, or a folder whose one series is not one volume (one file that is not is refused,
/// naming its problem).
bool listsSeries(const std::filesystem::path& path, const io::DicomScan& scan);

/// The JSON of `info --json` for a 3D Slicer segmentation (`summary` from
/// summarizeSegmentation).
nlohmann::json segmentationJson(const std::filesystem::path& path,
                                const io::SlicerSegmentation& segmentation,
                                const ImageSummary& summary);

/// The volume of each label of `labels`, named from `table` where it names them: for
/// `info --volumes`.
nlohmann::json labelVolumesJson(const io::LabelMap& labels,
                                const std::optional<io::LabelTable>& table);

/// A mesh or surface: its counts, the checks the clip objects need, its bounds and the space
/// its coordinates were in.
nlohmann::json meshJson(const std::filesystem::path& path, const io::Mesh& mesh);

/// What `volclip info --json FILE [--series S]` prints for one file, as JSON: the grid, type,
/// range and labels of an image; a 3D Slicer segmentation's segments; a mesh's checks; for a
/// DICOM folder of several series (and no `series`), the list of its series. Throws Error like
/// `info`.
nlohmann::json imageInfoJson(const std::filesystem::path& file, const std::string& series = {});

} // namespace volclip::scene
