#include "volclip/render/Overlay.h"

#include "volclip/core/Error.h"
#include "volclip/render/Trilinear.h"

#include <algorithm>
#include <cmath>

namespace volclip::render {

void summarize(OverlayVolume& volume)
{
    volume.maxAbs = 0.0f;
    volume.hasNegative = false;
    for (const float value : volume.values) {
        if (std::isnan(value)) continue;
        volume.maxAbs = std::max(volume.maxAbs, std::abs(value));
        volume.hasNegative = volume.hasNegative || value < 0.0f;
    }
}

glm::vec3 ColourMap::at(float t) const
{
    // GL_LINEAR on a 1D texture of kColourMapSize texels, clamped to its edge: texel centres at
    // (i + 0.5) / size, the coordinate (t * (size - 1) + 0.5) / size.
    const float position = std::clamp(t, 0.0f, 1.0f) * float(kColourMapSize - 1);
    const int i = std::min(int(position), kColourMapSize - 2);
    const float f = position - float(i);
    return colours[std::size_t(i)] * (1.0f - f) + colours[std::size_t(i) + 1] * f;
}

ColourMap colourMapFromPoints(std::vector<std::pair<double, glm::vec3>> points)
{
    std::stable_sort(points.begin(), points.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    VOLCLIP_CHECK(points.size() >= 2 && points.back().first > points.front().first);
    ColourMap map;
    const double first = points.front().first;
    const double last = points.back().first;
    std::size_t segment = 0;
    for (int i = 0; i < kColourMapSize; ++i) {
        const double value = first + (last - first) * double(i) / double(kColourMapSize - 1);
        while (segment + 2 < points.size() && points[segment + 1].first < value) ++segment;
        const auto& [v0, c0] = points[segment];
        const auto& [v1, c1] = points[segment + 1];
        const double f = v1 > v0 ? std::clamp((value - v0) / (v1 - v0), 0.0, 1.0) : 1.0;
        map.colours[std::size_t(i)] = c0 * float(1.0 - f) + c1 * float(f);
    }
    return map;
}

ColourMap builtinColourMap(ColourMapName name)
{
    using P = std::vector<std::pair<double, glm::vec3>>;
    switch (name) {
    case ColourMapName::Hot:
        // Black-red-yellow-white without its darkest start: a value at the threshold is a dark
        // red, not black.
        return colourMapFromPoints(P{{0.0, {0.4f, 0.0f, 0.0f}},
                                     {0.4, {1.0f, 0.0f, 0.0f}},
                                     {0.75, {1.0f, 1.0f, 0.0f}},
                                     {1.0, {1.0f, 1.0f, 1.0f}}});
    case ColourMapName::Cool: return colourMapFromPoints(P{{0.0, {0, 1, 1}}, {1.0, {1, 0, 1}}});
    case ColourMapName::Viridis: {
        // The viridis map (van der Walt and Smith, matplotlib 2015) at ten evenly spaced places.
        const std::array<unsigned, 10> hex{0x440154, 0x482878, 0x3e4989, 0x31688e, 0x26828e,
                                           0x1f9e89, 0x35b779, 0x6ece58, 0xb5de2b, 0xfde725};
        P points;
        for (std::size_t i = 0; i < hex.size(); ++i)
            points.emplace_back(double(i) / double(hex.size() - 1),
                                glm::vec3(float((hex[i] >> 16) & 255u), float((hex[i] >> 8) & 255u),
                                          float(hex[i] & 255u)) /
                                    255.0f);
        return colourMapFromPoints(points);
    }
    case ColourMapName::RedYellow:
        return colourMapFromPoints(P{{0.0, {1, 0, 0}}, {1.0, {1, 1, 0}}});
    case ColourMapName::BlueGreen:
        return colourMapFromPoints(P{{0.0, {0, 0, 1}}, {1.0, {0, 1, 0}}});
    case ColourMapName::Grey: return colourMapFromPoints(P{{0.0, {0, 0, 0}}, {1.0, {1, 1, 1}}});
    }
    VOLCLIP_CHECK(false);
    return {};
}

OverlaySample overlaySampleAt(const OverlayVolume& volume, const glm::vec3& voxel)
{
    const glm::ivec3 dims = volume.grid.dims;
    // GL_CLAMP_TO_BORDER with a (0, 0) border: voxels outside the grid have no value.
    const auto valueTexel = [&](const glm::ivec3& i) {
        if (glm::any(glm::lessThan(i, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(i, dims)))
            return 0.0f;
        const float v = volume.values[volume.grid.index(i.x, i.y, i.z)];
        return std::isnan(v) ? 0.0f : v;
    };
    const auto weightTexel = [&](const glm::ivec3& i) {
        if (glm::any(glm::lessThan(i, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(i, dims)))
            return 0.0f;
        return std::isnan(volume.values[volume.grid.index(i.x, i.y, i.z)]) ? 0.0f : 1.0f;
    };
    const float weight = trilinearAt(voxel, weightTexel);
    if (!(weight >= 0.5f)) return {};
    return {trilinearAt(voxel, valueTexel) / weight, true};
}

float overlayMapCoordinate(const Overlay& overlay, float value)
{
    const float magnitude = std::abs(value);
    if (!(magnitude >= overlay.low)) return -1.0f;
    if (!(overlay.high > overlay.low)) return 1.0f;
    return std::clamp((magnitude - overlay.low) / (overlay.high - overlay.low), 0.0f, 1.0f);
}

glm::vec4 overlayColour(const Overlay& overlay, float value)
{
    const float t = overlayMapCoordinate(overlay, value);
    if (t < 0.0f) return glm::vec4(0.0f);
    const ColourMap& map = value < 0.0f ? overlay.negative : overlay.positive;
    return glm::vec4(map.at(t), overlay.opacity);
}

glm::dmat4 overlayVoxelFromVolumeVoxel(const io::Grid& overlayGrid, const io::Grid& volumeGrid)
{
    return glm::inverse(overlayGrid.worldFromVoxel) * volumeGrid.worldFromVoxel;
}

float overlayStepAlpha(float opacity, float stepVoxels)
{
    return 1.0f - std::pow(1.0f - std::clamp(opacity, 0.0f, 1.0f), stepVoxels);
}

glm::vec4 sampleOver(const glm::vec4& over, const glm::vec4& under)
{
    const float alpha = over.a + (1.0f - over.a) * under.a;
    if (!(alpha > 0.0f)) return glm::vec4(0.0f);
    const glm::vec3 premultiplied =
        glm::vec3(over) * over.a + glm::vec3(under) * under.a * (1.0f - over.a);
    return glm::vec4(premultiplied / alpha, alpha);
}

} // namespace volclip::render
