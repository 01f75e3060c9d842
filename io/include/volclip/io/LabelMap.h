#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/RawImage.h"

#include <cstdint>
#include <filesystem>
#include <vector>

namespace volclip::io {

/// A label map (segmentation, atlas): one integer ID per voxel, 0 = background, up to 65 535.
struct LabelMap {
    Grid grid;
    std::vector<std::uint16_t> labels;

    /// The distinct non-zero IDs, ascending.
    std::vector<std::uint16_t> distinctLabels() const;
};

/// How much of the grid one label takes: its voxels, and their volume in millilitres (voxels
/// times the voxel volume, Grid::voxelVolumeMm3, over 1000).
struct LabelVolume {
    std::uint16_t id = 0;
    std::uint64_t voxels = 0;
    double millilitres = 0.0;
};

/// The volume of every non-zero label present, by ascending ID.
std::vector<LabelVolume> labelVolumes(const LabelMap& labels);

/// Convert a raw image to a label map. Throws Error when the type is not an integer type (a float
/// image whose values are all integral is accepted), or a value is negative or above 65 535.
LabelMap labelMapFromRaw(const RawImage& raw, const std::string& nameForErrors);

/// Read a label map: any image readImage reads, or a 3D Slicer segmentation (.seg.nrrd, see
/// readSlicerSegmentation; a warning on stderr when segments overlap). Throws Error.
LabelMap readLabelMap(const std::filesystem::path& path);

} // namespace volclip::io
