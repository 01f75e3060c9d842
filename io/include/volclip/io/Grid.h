#pragma once

#include <glm/glm.hpp>

#include <cmath>
#include <cstddef>

namespace volclip::io {

/// A regular 3D sampling grid: voxel (i, j, k) has its centre at worldFromVoxel * (i, j, k, 1),
/// in RAS millimetres.
struct Grid {
    glm::ivec3 dims{0};
    glm::dmat4 worldFromVoxel{1.0};

    std::size_t voxelCount() const
    {
        return std::size_t(dims.x) * std::size_t(dims.y) * std::size_t(dims.z);
    }
    std::size_t index(int i, int j, int k) const
    {
        return (std::size_t(k) * std::size_t(dims.y) + std::size_t(j)) * std::size_t(dims.x) +
               std::size_t(i);
    }
    /// Length in mm of one voxel step along each index axis.
    glm::dvec3 spacingMm() const
    {
        return {glm::length(glm::dvec3(worldFromVoxel[0])),
                glm::length(glm::dvec3(worldFromVoxel[1])),
                glm::length(glm::dvec3(worldFromVoxel[2]))};
    }
    /// Volume in mm^3 of one voxel: the parallelepiped of the three steps (sheared grids too).
    double voxelVolumeMm3() const { return std::abs(glm::determinant(glm::dmat3(worldFromVoxel))); }
    glm::dmat4 voxelFromWorld() const { return glm::inverse(worldFromVoxel); }
    /// World position of the centre of the grid's bounding box.
    glm::dvec3 centreWorld() const
    {
        return glm::dvec3(worldFromVoxel * glm::dvec4(0.5 * (glm::dvec3(dims) - 1.0), 1.0));
    }
    /// The world box (low, high corners, mm) around the voxels' cubes.
    void worldBox(glm::dvec3& low, glm::dvec3& high) const
    {
        low = glm::dvec3(1e300);
        high = glm::dvec3(-1e300);
        for (int corner = 0; corner < 8; ++corner) {
            const glm::dvec3 voxel((corner & 1) ? dims.x - 0.5 : -0.5,
                                   (corner & 2) ? dims.y - 0.5 : -0.5,
                                   (corner & 4) ? dims.z - 0.5 : -0.5);
            const glm::dvec3 world(worldFromVoxel * glm::dvec4(voxel, 1.0));
            low = glm::min(low, world);
            high = glm::max(high, world);
        }
    }
};

} // namespace volclip::io
