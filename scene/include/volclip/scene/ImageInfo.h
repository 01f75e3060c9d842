#pragma once

#include "volclip/io/DicomSeries.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/segmentation/MeshCheck.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

/// What `volclip info` says of a file, as values and as the JSON text of `info --json`.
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

/// The volume of one label (`info --volumes`), with its name in the label table ("" where the
/// table does not name it, or there is none).
struct NamedLabelVolume {
    std::uint16_t id = 0;
    std::string name;
    std::uint64_t voxels = 0;
    double millilitres = 0.0;
};

/// The volume of each label of `labels`, by ascending ID, named from `table` (null: none).
std::vector<NamedLabelVolume> namedLabelVolumes(const io::LabelMap& labels,
                                                const io::LabelTable* table);

/// What `volclip info` shows of a mesh or surface: its counts and the checks the clip objects
/// need, whether it crosses itself, its bounds, and the space its coordinates were in.
struct MeshSummary {
    segmentation::MeshReport report;
    segmentation::SelfIntersections crossings;
    glm::dvec3 boundsMin{0.0}; ///< world mm
    glm::dvec3 boundsMax{0.0};
    std::string space; ///< "world mm (as stored)" when the file names none
};

MeshSummary summarizeMesh(const io::Mesh& mesh);

/// Whether `path` is listed as a tree of series rather than shown as one volume: several
/// series, or a folder whose one series is not one volume (one file that is not is refused,
/// naming its problem).
bool listsSeries(const std::filesystem::path& path, const io::DicomScan& scan);

/// What `info --json` adds to the JSON of an image beside its summary.
struct ImageJsonExtras {
    /// The scan of a DICOM folder: what it could not read ("unreadable" [{file, message}]) and
    /// where it stopped ("scan_stopped", "" when it looked at everything). Null: no such keys.
    const io::DicomScan* scan = nullptr;
    /// "volumes" [{id, name, voxels, ml}]; null: no such key.
    const std::vector<NamedLabelVolume>* volumes = nullptr;
    /// "volumes_not_measured": why a file asked for its volumes has none; "": no such key.
    std::string volumesNotMeasured;
};

// The JSON of `info --json`, one object on one line (text from files that is not UTF-8, such as
// a Latin-1 DICOM description, has U+FFFD in place of its bad bytes).

/// For an image: file, format, dims, spacing, world_from_voxel, geometry_source, type, range,
/// non_finite, frames, the series of a DICOM image, labels and label_names of an integer one,
/// and `extras`.
std::string imageSummaryJson(const std::filesystem::path& path, const ImageSummary& summary,
                             const ImageJsonExtras& extras = {});

/// For a DICOM folder listed as its series (with its scan's problems).
std::string seriesListJson(const std::filesystem::path& path, const io::DicomScan& scan);

/// For a 3D Slicer segmentation (`summary` from summarizeSegmentation): the image's keys, then
/// layers, overlap_voxels and segments, and "volumes" when `volumes` is given.
std::string segmentationJson(const std::filesystem::path& path,
                             const io::SlicerSegmentation& segmentation,
                             const ImageSummary& summary,
                             const std::vector<NamedLabelVolume>* volumes = nullptr);

/// For a mesh or surface (`summary` from summarizeMesh).
std::string meshJson(const std::filesystem::path& path, const MeshSummary& summary);

/// What `volclip info --json FILE [--series S]` prints for one file: the grid, type, range and
/// labels of an image; a 3D Slicer segmentation's segments; a mesh's checks; for a DICOM folder
/// of several series (and no `series`), the list of its series. Throws Error like `info`.
std::string imageInfoJson(const std::filesystem::path& file, const std::string& series = {});

} // namespace volclip::scene
