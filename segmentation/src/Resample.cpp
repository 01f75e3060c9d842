#include "volclip/segmentation/Resample.h"

#include <algorithm>
#include <cmath>

namespace volclip::segmentation {

bool sameGrid(const io::Grid& a, const io::Grid& b)
{
    if (a.dims != b.dims) return false;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (std::abs(a.worldFromVoxel[c][r] - b.worldFromVoxel[c][r]) > 1e-6) return false;
    return true;
}

io::LabelMap resampleNearest(const io::LabelMap& labels, const io::Grid& target)
{
    if (sameGrid(labels.grid, target)) return labels;
    io::LabelMap out;
    out.grid = target;
    out.labels.assign(target.voxelCount(), 0);
    // source voxel = sourceFromTarget * target voxel: affine, so stepping i adds one column.
    const glm::dmat4 sourceFromTarget = labels.grid.voxelFromWorld() * target.worldFromVoxel;
    const glm::dvec3 stepI = glm::dvec3(sourceFromTarget[0]);
    const glm::ivec3 dims = labels.grid.dims;
    for (int k = 0; k < target.dims.z; ++k)
        for (int j = 0; j < target.dims.y; ++j) {
            glm::dvec3 source = glm::dvec3(sourceFromTarget * glm::dvec4(0.0, j, k, 1.0));
            std::uint16_t* row = &out.labels[target.index(0, j, k)];
            for (int i = 0; i < target.dims.x; ++i, source += stepI) {
                // Nearest voxel centre; a small epsilon makes exact half-way cases (grids offset
                // by half a voxel) round the same way on every platform.
                const glm::ivec3 nearest{int(std::floor(source.x + 0.5 + 1e-9)),
                                         int(std::floor(source.y + 0.5 + 1e-9)),
                                         int(std::floor(source.z + 0.5 + 1e-9))};
                if (glm::any(glm::lessThan(nearest, glm::ivec3(0))) ||
                    glm::any(glm::greaterThanEqual(nearest, dims)))
                    continue;
                row[i] = labels.labels[labels.grid.index(nearest.x, nearest.y, nearest.z)];
            }
        }
    return out;
}

io::Volume downsampledToFit(const io::Volume& volume, int maxSide)
{
    const glm::ivec3 dims = volume.grid.dims;
    glm::ivec3 factor(1);
    for (int axis = 0; axis < 3; ++axis) factor[axis] = (dims[axis] + maxSide - 1) / maxSide;
    if (factor == glm::ivec3(1)) return volume;
    io::Volume out = volume;
    out.grid.dims = (dims + factor - 1) / factor;
    // New voxel v is the block of old voxels f v .. f v + f - 1, centred at f v + (f - 1) / 2.
    glm::dmat4 oldFromNew(1.0);
    for (int axis = 0; axis < 3; ++axis) {
        oldFromNew[axis][axis] = factor[axis];
        oldFromNew[3][axis] = 0.5 * (factor[axis] - 1);
    }
    out.grid.worldFromVoxel = volume.grid.worldFromVoxel * oldFromNew;
    out.stored.assign(out.grid.voxelCount(), 0);
    const glm::ivec3 last = dims - 1;
    const double count = double(factor.x) * factor.y * factor.z;
    for (int z = 0; z < out.grid.dims.z; ++z)
        for (int y = 0; y < out.grid.dims.y; ++y)
            for (int x = 0; x < out.grid.dims.x; ++x) {
                double sum = 0.0;
                for (int k = 0; k < factor.z; ++k)
                    for (int j = 0; j < factor.y; ++j)
                        for (int i = 0; i < factor.x; ++i) {
                            const glm::ivec3 v =
                                glm::min(glm::ivec3(x, y, z) * factor + glm::ivec3(i, j, k), last);
                            sum += volume.stored[volume.grid.index(v.x, v.y, v.z)];
                        }
                out.stored[out.grid.index(x, y, z)] = std::uint16_t(std::lround(sum / count));
            }
    return out;
}

} // namespace volclip::segmentation
