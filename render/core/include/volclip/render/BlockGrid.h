#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"
#include "volclip/render/TransferFunction.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace volclip::render {

/// Min-max of the stored values over blocks of the volume, for empty-space skipping. Block b
/// holds every sample position p (voxel units) with floor(p / blockSize) == b, so its range
/// covers voxels b*blockSize ... (b+1)*blockSize inclusive (the trilinear neighbours).
struct BlockGrid {
    int blockSize = 8;
    glm::ivec3 blockDims{0};
    std::vector<std::uint16_t> minStored;
    std::vector<std::uint16_t> maxStored;

    static BlockGrid build(const io::Volume& volume, int blockSize = 8);

    /// 1 for blocks where the (step-corrected) table gives some opacity, 0 where every sample
    /// is fully transparent and can be skipped without changing the picture.
    /// `scale` and `offset` map stored values to intensity (io::Volume's).
    std::vector<std::uint8_t> occupancy(double scale, double offset,
                                        const TransferTable& table) const;

    /// The tags (values of `tags`, on the volume's grid) in each block's voxel range, sorted.
    std::vector<std::vector<std::uint16_t>> tagsPerBlock(const io::LabelMap& tags) const;

    /// The same for tagged rendering: 1 where the table of some tag present in the block
    /// (`rows[tag]`) gives opacity.
    std::vector<std::uint8_t> occupancy(double scale, double offset,
                                        const std::vector<TransferTable>& rows,
                                        const std::vector<std::vector<std::uint16_t>>& tags) const;
};

} // namespace volclip::render
