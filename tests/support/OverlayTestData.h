#pragma once

#include "SceneTestData.h"

#include "volclip/io/NiftiWriter.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Overlay.h"

#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <vector>

/// Overlays for tests, made at test time: a z-map on the MNI 2 mm grid and a second modality.
namespace volclip::test {

/// Float voxels as a raw image's bytes (native endian). Copied byte by byte: GCC 12 at -O3 sees
/// a memcpy into a vector just resized as out of bounds (-Warray-bounds).
inline std::vector<std::uint8_t> bytesOfFloats(const std::vector<float>& values)
{
    const auto* first = reinterpret_cast<const std::uint8_t*>(values.data());
    return std::vector<std::uint8_t>(first, first + values.size() * sizeof(float));
}

/// The MNI152 2 mm grid: 91 x 109 x 91, x flipped (affine diag(-2, 2, 2), offset (90, -126, -72)).
inline io::Grid mni2mmGrid()
{
    io::Grid grid;
    grid.dims = {91, 109, 91};
    grid.worldFromVoxel = glm::dmat4(1.0);
    grid.worldFromVoxel[0][0] = -2.0;
    grid.worldFromVoxel[1][1] = 2.0;
    grid.worldFromVoxel[2][2] = 2.0;
    grid.worldFromVoxel[3] = glm::dvec4(90.0, -126.0, -72.0, 1.0);
    return grid;
}

/// The z-map's blobs: a positive one and a negative one, Gaussian, in world mm.
struct ZMapBlob {
    glm::dvec3 centreMm;
    double peak;
};
inline constexpr double kZMapBlobSigmaMm = 6.0;
inline const ZMapBlob kPositiveBlob{{40.0, -20.0, 50.0}, 6.0};
inline const ZMapBlob kNegativeBlob{{-40.0, -20.0, 50.0}, -6.0};

/// The z-map's value at a world position, without the mask.
inline double zMapValueAt(const glm::dvec3& world)
{
    double value = 0.0;
    for (const ZMapBlob& blob : {kPositiveBlob, kNegativeBlob}) {
        const glm::dvec3 d = world - blob.centreMm;
        value +=
            blob.peak * std::exp(-glm::dot(d, d) / (2.0 * kZMapBlobSigmaMm * kZMapBlobSigmaMm));
    }
    return value;
}

/// Inside the z-map's "brain mask": an ellipsoid about (0, -18, 8) mm with radii (70, 95, 80).
/// Outside it the map holds NaN, as statistical maps do.
inline bool inZMapMask(const glm::dvec3& world)
{
    const glm::dvec3 d = (world - glm::dvec3(0.0, -18.0, 8.0)) / glm::dvec3(70.0, 95.0, 80.0);
    return glm::dot(d, d) <= 1.0;
}

/// The z-map as float32 voxels (NaN outside the mask) on the MNI 2 mm grid.
inline io::RawImage zMapImage()
{
    io::RawImage raw;
    raw.grid = mni2mmGrid();
    raw.type = io::ScalarType::Float32;
    const glm::ivec3 dims = raw.grid.dims;
    std::vector<float> values(raw.grid.voxelCount());
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x) {
                const glm::dvec3 world(raw.grid.worldFromVoxel * glm::dvec4(x, y, z, 1.0));
                values[raw.grid.index(x, y, z)] = inZMapMask(world)
                                                      ? float(zMapValueAt(world))
                                                      : std::numeric_limits<float>::quiet_NaN();
            }
    raw.bytes = bytesOfFloats(values);
    return raw;
}

/// The z-map as an overlay volume (what a reader makes of zMapImage()).
inline render::OverlayVolume zMapOverlayVolume()
{
    const io::RawImage raw = zMapImage();
    render::OverlayVolume volume;
    volume.grid = raw.grid;
    volume.values.resize(raw.grid.voxelCount());
    std::memcpy(volume.values.data(), raw.bytes.data(), raw.bytes.size());
    render::summarize(volume);
    return volume;
}

/// The z-map written as NIfTI (float32) to `file`.
inline void writeZMapFile(const std::filesystem::path& file)
{
    io::writeNifti(zMapImage(), file);
}

/// A second modality: `anatomy` with its contrast inverted (max - value), resampled
/// (trilinearly, in world space) onto a grid of `spacingMm` voxels covering the same box, as
/// float32.
inline io::RawImage invertedOnGrid(const io::Volume& anatomy, double spacingMm)
{
    const io::Grid& from = anatomy.grid;
    const glm::dvec3 extent = glm::dvec3(from.dims - 1) * from.spacingMm();
    io::RawImage raw;
    raw.type = io::ScalarType::Float32;
    raw.grid.dims = glm::ivec3(glm::floor(extent / spacingMm)) + 1;
    raw.grid.worldFromVoxel =
        from.worldFromVoxel * glm::dmat4(glm::dmat3(1.0 / from.spacingMm().x * spacingMm, 0, 0, 0,
                                                    1.0 / from.spacingMm().y * spacingMm, 0, 0, 0,
                                                    1.0 / from.spacingMm().z * spacingMm));
    const glm::dmat4 fromVoxel = glm::inverse(from.worldFromVoxel) * raw.grid.worldFromVoxel;
    std::vector<float> values(raw.grid.voxelCount());
    const glm::ivec3 dims = raw.grid.dims;
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x) {
                const glm::dvec3 v(fromVoxel * glm::dvec4(x, y, z, 1.0));
                const glm::ivec3 base =
                    glm::clamp(glm::ivec3(glm::floor(v)), glm::ivec3(0), from.dims - 2);
                const glm::dvec3 f = glm::clamp(v - glm::dvec3(base), 0.0, 1.0);
                double sum = 0.0;
                for (int corner = 0; corner < 8; ++corner) {
                    const glm::ivec3 o{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
                    const double w =
                        (o.x ? f.x : 1 - f.x) * (o.y ? f.y : 1 - f.y) * (o.z ? f.z : 1 - f.z);
                    const glm::ivec3 i = base + o;
                    sum += w * anatomy.intensity(anatomy.stored[from.index(i.x, i.y, i.z)]);
                }
                values[raw.grid.index(x, y, z)] = float(anatomy.maxValue - sum);
            }
    raw.bytes = bytesOfFloats(values);
    return raw;
}

} // namespace volclip::test
