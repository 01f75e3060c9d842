#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace volclip::io {

/// One segment of a 3D Slicer segmentation (`Segment<i>_*` keys of its NRRD header).
struct SlicerSegment {
    std::string id;   // Segment<i>_ID
    std::string name; // Segment<i>_Name (the ID when absent)
    glm::u8vec3 colour{200, 200, 200};
    bool hasColour = false; // Segment<i>_Color given
    int layer = 0;          // Segment<i>_Layer: which layer of a 4D file holds it
    int labelValue = 1;     // Segment<i>_LabelValue: its voxels' value in that layer
    /// The segment's ID in volclip's label map: its LabelValue when the label values of all
    /// segments differ, else its index + 1 (old 4D files give every segment LabelValue 1).
    std::uint16_t label = 0;
};

/// A 3D Slicer segmentation (.seg.nrrd) flattened to one label per voxel.
struct SlicerSegmentation {
    LabelMap labels;
    std::vector<SlicerSegment> segments; // in the file's order, Segment0 first
    int layers = 1;                      // 1: the 3D layout; more: a 4D file
    /// Voxels in more than one segment (4D files): each holds the last of them in file order.
    std::size_t overlapVoxels = 0;
    std::string geometrySource; // as RawImage::geometrySource

    /// Names and colours of the segments by label (palette colours where the file gives none).
    LabelTable table() const;
};

/// Whether `path` is a NRRD file (.nrrd, .nhdr) whose header holds 3D Slicer segments (a
/// `Segment0_ID` key). False for anything it cannot read; readImage then says what is wrong.
bool isSlicerSegmentation(const std::filesystem::path& path);

/// The segments of a segmentation's header, with their labels, without reading the voxels.
/// Throws Error naming the file on bad input (see readSlicerSegmentation).
std::vector<SlicerSegment> readSlicerSegments(const std::filesystem::path& path);

/// Read a segmentation in either layout Slicer writes: 3D (one layer, each segment's voxels
/// hold its LabelValue) or 4D (a leading axis of kind `list`, one layer per entry; older files
/// have no LabelValue/Layer keys and one binary layer per segment). Overlapping segments are
/// flattened: a voxel takes the segment that comes last in the file (overlapVoxels counts them).
/// World geometry from `space` (LPS or RAS), `space directions` and `space origin`, in RAS.
/// Throws Error naming the file and the problem: a segment without LabelValue while others
/// have one, a label value twice in a layer, a layer the file lacks, voxel values no segment
/// has, axis kinds other than `list domain domain domain` in a 4D file.
SlicerSegmentation readSlicerSegmentation(const std::filesystem::path& path);

/// Write `labels` as a 3D-layout .seg.nrrd that 3D Slicer opens as a segmentation: one segment
/// per distinct non-zero label (LabelValue = the label, layer 0), named and coloured from
/// `table` (palette colours otherwise), gzip, atomically. Throws Error when it cannot be written.
void writeSlicerSegmentation(const LabelMap& labels, const LabelTable& table,
                             const std::filesystem::path& path);

} // namespace volclip::io
