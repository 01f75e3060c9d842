#include "volclip/segmentation/ClipField.h"

#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>

namespace volclip::segmentation {

io::ClipVolume clipFieldFrom(const DistanceField& field, ClipFieldKind kind)
{
    VOLCLIP_CHECK(field.distanceMm.size() == field.grid.voxelCount());
    VOLCLIP_CHECK(kind == ClipFieldKind::Binary || field.bandMm > 0.0f);
    io::ClipVolume clip;
    clip.grid = field.grid;
    clip.distance = kind == ClipFieldKind::Distance;
    clip.bandMm = field.bandMm;
    clip.values.resize(field.distanceMm.size());
    if (kind == ClipFieldKind::Binary) {
        // §6 binary clip volume: one inside, zero outside.
        std::transform(field.distanceMm.begin(), field.distanceMm.end(), clip.values.begin(),
                       [](float d) { return std::uint8_t(d < 0.0f ? 255 : 0); });
        return clip;
    }
    // §6 distance volume: the signed distance mapped to [0, 1] so that the surface is the 0.5
    // isovalue and larger is inside; the surface itself (127.5) rounds half up to 128.
    const double scale = 1.0 / (2.0 * double(field.bandMm));
    std::transform(field.distanceMm.begin(), field.distanceMm.end(), clip.values.begin(),
                   [scale](float d) {
                       const double v = std::clamp(0.5 - double(d) * scale, 0.0, 1.0);
                       return std::uint8_t(std::lround(255.0 * v));
                   });
    return clip;
}

std::vector<std::uint8_t> fadeWeights(const DistanceField& field, float widthMm, float context)
{
    VOLCLIP_CHECK(widthMm > 0.0f && field.bandMm >= widthMm);
    VOLCLIP_CHECK(context >= 0.0f && context <= 1.0f);
    std::vector<std::uint8_t> weights(field.distanceMm.size());
    std::transform(field.distanceMm.begin(), field.distanceMm.end(), weights.begin(), [=](float d) {
        const double x = std::clamp(double(d) / double(widthMm), 0.0, 1.0);
        const double falloff = 1.0 - x * x * (3.0 - 2.0 * x); // 1 - smoothstep
        const double w = double(context) + (1.0 - double(context)) * falloff;
        return std::uint8_t(std::lround(255.0 * w));
    });
    return weights;
}

io::Grid gridWithResolution(const io::Grid& like, int longestAxis)
{
    VOLCLIP_CHECK(longestAxis >= 1);
    VOLCLIP_CHECK(glm::all(glm::greaterThan(like.dims, glm::ivec3(0))));
    // The box spans voxel -0.5 .. dims - 0.5 on each axis. Keeping that box exactly keeps the
    // clip texture's [0, 1] coordinates on the volume's box (§6: the clip texture moves with
    // texture coordinates only), so the voxels are as cubic as whole counts allow: the longest
    // side gets exactly `longestAxis` voxels of size L / longestAxis, every other side the
    // nearest whole count of that size (at least 1), stretched by under half a voxel to fit.
    const glm::dvec3 spacing = like.spacingMm();
    const glm::dvec3 extentMm = glm::dvec3(like.dims) * spacing;
    const double longestMm = std::max({extentMm.x, extentMm.y, extentMm.z});
    const double voxelMm = longestMm / longestAxis;

    io::Grid grid;
    glm::dmat4 worldFromVoxel(1.0);
    for (int a = 0; a < 3; ++a) {
        const int count = extentMm[a] == longestMm
                              ? longestAxis
                              : std::max(1, int(std::lround(extentMm[a] / voxelMm)));
        grid.dims[a] = count;
        const glm::dvec3 direction = glm::dvec3(like.worldFromVoxel[a]) / spacing[a];
        worldFromVoxel[a] = glm::dvec4(direction * (extentMm[a] / count), 0.0);
    }
    const glm::dvec3 cornerWorld(like.worldFromVoxel * glm::dvec4(-0.5, -0.5, -0.5, 1.0));
    const glm::dvec3 halfStep =
        0.5 * (glm::dvec3(worldFromVoxel[0]) + glm::dvec3(worldFromVoxel[1]) +
               glm::dvec3(worldFromVoxel[2]));
    worldFromVoxel[3] = glm::dvec4(cornerWorld + halfStep, 1.0);
    grid.worldFromVoxel = worldFromVoxel;
    return grid;
}

} // namespace volclip::segmentation
