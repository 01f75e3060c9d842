#include "volclip/segmentation/Resample.h"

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

} // namespace volclip::segmentation
