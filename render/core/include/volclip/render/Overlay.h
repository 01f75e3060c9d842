#pragma once

#include "volclip/core/Names.h"
#include "volclip/io/Grid.h"
#include "volclip/render/Bindings.h"

#include <glm/glm.hpp>

#include <array>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

/// Overlays: volumes on grids of their own (a statistical map, a second modality) shown on the
/// anatomy in colour. The GPU ray caster (OverlayStage, overlay.glsl), the CPU reference and the
/// viewer's slices all classify an overlay's samples with the functions here.
namespace volclip::render {

// kMaxOverlays, the most overlays one render shows: Bindings.h, the table of limits.

/// An overlay's values on its own grid (x fastest), in its file's units; NaN where it has none
/// (a statistical map outside its brain mask): those voxels are transparent.
struct OverlayVolume {
    io::Grid grid;
    std::vector<float> values;
    /// The largest |value| of the voxels that have one (0 when none has).
    float maxAbs = 0.0f;
    /// Whether some voxel's value is below 0.
    bool hasNegative = false;
};

/// Counts maxAbs and hasNegative of `volume.values`.
void summarize(OverlayVolume& volume);

/// How an overlay is shown in 3D.
enum class OverlayMode {
    /// Its colour and opacity join the anatomy's, sample by sample.
    Blend,
    /// Its own ray is composited over the anatomy's picture ("visible through the anatomy").
    OnTop,
};

/// The kColourMapSize (Bindings.h) entries of a colour map, evenly spaced over [0, 1]; looked up
/// linearly between them.
struct ColourMap {
    std::array<glm::vec3, kColourMapSize> colours{};
    /// The colour at t in [0, 1] (clamped), linear between entries (GL_LINEAR on a 1D texture of
    /// the entries, as the GPU samples it).
    glm::vec3 at(float t) const;
    bool operator==(const ColourMap&) const = default;
};

/// The built-in colour maps.
enum class ColourMapName { Hot, Cool, Viridis, RedYellow, BlueGreen, Grey };
ColourMap builtinColourMap(ColourMapName name);

/// Control points (value, colour) of a colour table: sorted by value, at least two distinct
/// values. The map spans the first point's value to the last's: entry i is the colour at
/// first + i / 255 * (last - first), linear between the points.
ColourMap colourMapFromPoints(std::vector<std::pair<double, glm::vec3>> points);

/// One overlay as the renderers take it.
struct Overlay {
    std::shared_ptr<const OverlayVolume> volume;
    /// Values above 0 (and 0 itself) and values below 0.
    ColourMap positive = builtinColourMap(ColourMapName::Hot);
    ColourMap negative = builtinColourMap(ColourMapName::BlueGreen);
    /// |value| below `low` is transparent; from `low` to `high` the map runs from its first entry
    /// to its last; above `high` it saturates. low <= high.
    float low = 0.0f;
    float high = 1.0f;
    /// Opacity of one voxel's length of the anatomy (as the transfer function's opacity).
    float opacity = 0.5f;
    OverlayMode mode = OverlayMode::Blend;
    /// false: clip objects do not remove it.
    bool clipped = true;
};

struct OverlaySet {
    std::vector<Overlay> overlays;
    bool empty() const { return overlays.empty(); }
};

/// An overlay's sample at a position in its voxel index space (voxel centres at integers):
/// the trilinear mean of the neighbouring voxels that have a value, weighted as GL_LINEAR
/// weighs them, where those voxels hold at least half the weight (outside the grid a voxel has
/// no value). The GPU computes the same from a texture of (value, 1) and (0, 0) texels:
/// value = filtered.r / filtered.g where filtered.g >= 0.5.
struct OverlaySample {
    float value = 0.0f;
    bool valid = false;
};
OverlaySample overlaySampleAt(const OverlayVolume& volume, const glm::vec3& voxel);

/// The colour map coordinate of a value (0..1), or a negative number where it is transparent
/// (|value| < low).
float overlayMapCoordinate(const Overlay& overlay, float value);

/// The colour of a value with its opacity before any step correction (alpha 0: transparent).
glm::vec4 overlayColour(const Overlay& overlay, float value);

/// An overlay voxel position of an anatomy voxel position: overlay.voxelFromWorld *
/// anatomy.worldFromVoxel.
glm::dmat4 overlayVoxelFromVolumeVoxel(const io::Grid& overlayGrid, const io::Grid& volumeGrid);

/// The opacity of one sample `stepVoxels` long from an opacity per voxel's length:
/// 1 - (1 - opacity)^step.
float overlayStepAlpha(float opacity, float stepVoxels);

/// `over` composited over `under` within one sample, both with non-premultiplied colour: the
/// colour and alpha of the sample (premultiplied sums divided back by alpha).
glm::vec4 sampleOver(const glm::vec4& over, const glm::vec4& under);

} // namespace volclip::render

namespace volclip {

template <>
struct NameTable<render::OverlayMode> {
    static constexpr std::array<NamedValue<render::OverlayMode>, 2> entries{{
        {render::OverlayMode::Blend, "blend"},
        {render::OverlayMode::OnTop, "on-top"},
    }};
};

template <>
struct NameTable<render::ColourMapName> {
    static constexpr std::array<NamedValue<render::ColourMapName>, 6> entries{{
        {render::ColourMapName::Hot, "hot"},
        {render::ColourMapName::Cool, "cool"},
        {render::ColourMapName::Viridis, "viridis"},
        {render::ColourMapName::RedYellow, "red-yellow"},
        {render::ColourMapName::BlueGreen, "blue-green"},
        {render::ColourMapName::Grey, "grey"},
    }};
};

} // namespace volclip
