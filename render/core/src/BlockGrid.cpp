#include "volclip/render/BlockGrid.h"

#include "volclip/core/Error.h"

#include <algorithm>

namespace volclip::render {

BlockGrid BlockGrid::build(const io::Volume& volume, int blockSize)
{
    BlockGrid blocks;
    blocks.blockSize = blockSize;
    const glm::ivec3 dims = volume.grid.dims;
    blocks.blockDims = (dims + blockSize - 1) / blockSize;
    const std::size_t count =
        std::size_t(blocks.blockDims.x) * blocks.blockDims.y * blocks.blockDims.z;
    blocks.minStored.assign(count, 0xffff);
    blocks.maxStored.assign(count, 0);
    for (int bz = 0; bz < blocks.blockDims.z; ++bz)
        for (int by = 0; by < blocks.blockDims.y; ++by)
            for (int bx = 0; bx < blocks.blockDims.x; ++bx) {
                const glm::ivec3 b{bx, by, bz};
                const glm::ivec3 first = b * blockSize;
                const glm::ivec3 last = glm::min((b + 1) * blockSize, dims - 1);
                std::uint16_t lo = 0xffff;
                std::uint16_t hi = 0;
                for (int k = first.z; k <= last.z; ++k)
                    for (int j = first.y; j <= last.y; ++j) {
                        const std::uint16_t* row = &volume.stored[volume.grid.index(0, j, k)];
                        for (int i = first.x; i <= last.x; ++i) {
                            lo = std::min(lo, row[i]);
                            hi = std::max(hi, row[i]);
                        }
                    }
                const std::size_t index =
                    (std::size_t(bz) * blocks.blockDims.y + by) * blocks.blockDims.x + bx;
                blocks.minStored[index] = lo;
                blocks.maxStored[index] = hi;
            }
    return blocks;
}

std::vector<std::vector<std::uint16_t>> BlockGrid::tagsPerBlock(const io::LabelMap& tags) const
{
    const glm::ivec3 dims = tags.grid.dims;
    VOLCLIP_CHECK(blockDims == (dims + blockSize - 1) / blockSize);
    std::vector<std::vector<std::uint16_t>> present(minStored.size());
    for (int bz = 0; bz < blockDims.z; ++bz)
        for (int by = 0; by < blockDims.y; ++by)
            for (int bx = 0; bx < blockDims.x; ++bx) {
                const glm::ivec3 b{bx, by, bz};
                const glm::ivec3 first = b * blockSize;
                const glm::ivec3 last = glm::min((b + 1) * blockSize, dims - 1);
                std::vector<std::uint16_t>& list =
                    present[(std::size_t(bz) * blockDims.y + by) * blockDims.x + bx];
                std::uint16_t previous = 0xffff;
                for (int k = first.z; k <= last.z; ++k)
                    for (int j = first.y; j <= last.y; ++j) {
                        const std::uint16_t* row = &tags.labels[tags.grid.index(0, j, k)];
                        for (int i = first.x; i <= last.x; ++i)
                            if (row[i] != previous) { // runs of one tag are the rule
                                previous = row[i];
                                if (std::find(list.begin(), list.end(), previous) == list.end())
                                    list.push_back(previous);
                            }
                    }
                std::sort(list.begin(), list.end());
            }
    return present;
}

std::vector<std::uint8_t>
BlockGrid::occupancy(double scale, double offset, const std::vector<TransferTable>& rows,
                     const std::vector<std::vector<std::uint16_t>>& tags) const
{
    VOLCLIP_CHECK(tags.size() == minStored.size());
    std::vector<std::uint8_t> occupied(minStored.size());
    for (std::size_t i = 0; i < occupied.size(); ++i) {
        const double a = offset + scale * minStored[i];
        const double b = offset + scale * maxStored[i];
        for (std::uint16_t tag : tags[i]) {
            VOLCLIP_CHECK(tag < rows.size());
            if (maxOpacityOver(rows[tag], std::min(a, b), std::max(a, b)) > 0.0f) {
                occupied[i] = 1;
                break;
            }
        }
    }
    return occupied;
}

std::vector<std::uint8_t> BlockGrid::occupancy(double scale, double offset,
                                               const TransferTable& table) const
{
    std::vector<std::uint8_t> occupied(minStored.size());
    for (std::size_t i = 0; i < occupied.size(); ++i) {
        // A negative scale flips which stored value is the lower intensity.
        const double a = offset + scale * minStored[i];
        const double b = offset + scale * maxStored[i];
        occupied[i] = maxOpacityOver(table, std::min(a, b), std::max(a, b)) > 0.0f ? 1 : 0;
    }
    return occupied;
}

} // namespace volclip::render
