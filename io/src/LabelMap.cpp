#include "volclip/io/LabelMap.h"

#include "ReaderSupport.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/io/SlicerSegmentation.h"

#include <cmath>
#include <cstdio>

namespace volclip::io {

namespace {

std::string voxelText(const Grid& grid, std::size_t index)
{
    const std::size_t nx = std::size_t(grid.dims.x);
    const std::size_t ny = std::size_t(grid.dims.y);
    return "(" + std::to_string(index % nx) + ", " + std::to_string((index / nx) % ny) + ", " +
           std::to_string(index / (nx * ny)) + ")";
}

} // namespace

std::vector<std::uint16_t> LabelMap::distinctLabels() const
{
    std::vector<bool> present(65536, false);
    for (std::uint16_t label : labels) present[label] = true;
    std::vector<std::uint16_t> distinct;
    for (std::size_t id = 1; id < present.size(); ++id)
        if (present[id]) distinct.push_back(std::uint16_t(id));
    return distinct;
}

std::vector<LabelVolume> labelVolumes(const LabelMap& labels)
{
    std::vector<std::uint64_t> counts(65536, 0);
    for (std::uint16_t label : labels.labels) ++counts[label];
    const double millilitresPerVoxel = labels.grid.voxelVolumeMm3() / 1000.0;
    std::vector<LabelVolume> volumes;
    for (std::size_t id = 1; id < counts.size(); ++id)
        if (counts[id] > 0)
            volumes.push_back(
                {std::uint16_t(id), counts[id], double(counts[id]) * millilitresPerVoxel});
    return volumes;
}

LabelMap labelMapFromRaw(const RawImage& raw, const std::string& nameForErrors)
{
    VOLCLIP_CHECK(raw.bytes.size() == raw.grid.voxelCount() * scalarTypeSize(raw.type));
    LabelMap map;
    map.grid = raw.grid;
    map.labels.resize(raw.grid.voxelCount());
    const double slope = raw.slope;
    const double intercept = raw.intercept;
    detail::forEachStored(raw, [&](std::size_t i, double stored) {
        const double value = slope * stored + intercept;
        if (!std::isfinite(value)) {
            throw Error(nameForErrors + ": label map contains NaN or Inf at voxel " +
                        voxelText(raw.grid, i));
        }
        if (value != std::floor(value)) {
            throw Error(nameForErrors + ": not a label map: non-integral label value " +
                        detail::numberText(value) + " at voxel " + voxelText(raw.grid, i));
        }
        if (value < 0.0) {
            throw Error(nameForErrors + ": negative label value " + detail::numberText(value) +
                        " at voxel " + voxelText(raw.grid, i));
        }
        if (value > 65535.0) {
            throw Error(nameForErrors + ": label value " + detail::numberText(value) +
                        " at voxel " + voxelText(raw.grid, i) + " is above the maximum 65535");
        }
        map.labels[i] = std::uint16_t(value);
    });
    return map;
}

LabelMap readLabelMap(const std::filesystem::path& path)
{
    if (isSlicerSegmentation(path)) {
        SlicerSegmentation segmentation = readSlicerSegmentation(path);
        if (segmentation.overlapVoxels > 0)
            warn(path.string() + ": " + std::to_string(segmentation.overlapVoxels) +
                 " voxels lie in more than one segment; each takes the segment that comes last "
                 "in the file");
        return std::move(segmentation.labels);
    }
    return labelMapFromRaw(readImage(path), path.string());
}

} // namespace volclip::io
