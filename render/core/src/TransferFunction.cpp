#include "volclip/render/TransferFunction.h"

#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>

namespace volclip::render {

glm::dvec4 TransferFunction::evaluate(double value) const
{
    if (points.empty()) return glm::dvec4(0.0);
    const auto asRgba = [](const TfPoint& p) { return glm::dvec4(p.colour, p.opacity); };
    if (value <= points.front().value) return asRgba(points.front());
    if (value >= points.back().value) return asRgba(points.back());
    const auto upper = std::upper_bound(points.begin(), points.end(), value,
                                        [](double v, const TfPoint& p) { return v < p.value; });
    const auto lower = upper - 1;
    const double span = upper->value - lower->value;
    const double w = span > 0.0 ? (value - lower->value) / span : 1.0;
    return glm::mix(asRgba(*lower), asRgba(*upper), w);
}

glm::vec4 TransferTable::lookupAt(double coordinate) const
{
    const int size = int(rgba.size());
    // Same arithmetic as GL_LINEAR with GL_CLAMP_TO_EDGE on a 1D texture.
    const double u = coordinate * size - 0.5;
    const double floorU = std::floor(u);
    const float w = float(u - floorU);
    const int i0 = std::clamp(int(floorU), 0, size - 1);
    const int i1 = std::clamp(int(floorU) + 1, 0, size - 1);
    return rgba[std::size_t(i0)] * (1.0f - w) + rgba[std::size_t(i1)] * w;
}

TransferTable bakeTransferFunction(const TransferFunction& tf, int size)
{
    TransferTable table;
    table.domainMin = tf.minValue();
    table.domainMax = tf.maxValue();
    if (table.domainMax <= table.domainMin) table.domainMax = table.domainMin + 1.0;
    table.rgba.resize(std::size_t(size));
    for (int i = 0; i < size; ++i) {
        const double value =
            table.domainMin + double(i) / (size - 1) * (table.domainMax - table.domainMin);
        table.rgba[std::size_t(i)] = glm::vec4(tf.evaluate(value));
    }
    return table;
}

namespace {

struct PresetPoint {
    double position; // in [0, 1] over the window
    glm::dvec3 colour;
    double opacity;
};

struct Preset {
    RenderMode mode;
    bool shading;
    std::vector<PresetPoint> points;
};

const std::vector<Preset>& presets()
{
    // Opacities are per voxel length; a T1 head: air and noise transparent, skin and fat
    // opaque enough to show the face, brighter tissue whiter.
    // In TfPreset's order (NameTable<TfPreset> names them).
    static const std::vector<Preset> kPresets = {
        {RenderMode::Composite,
         true,
         {{0.00, {0.0, 0.0, 0.0}, 0.0},
          {0.15, {0.55, 0.30, 0.22}, 0.0},
          {0.30, {0.88, 0.64, 0.52}, 0.30},
          {0.55, {0.96, 0.86, 0.76}, 0.55},
          {1.00, {1.0, 1.0, 1.0}, 0.80}}},
        {RenderMode::Composite,
         true,
         {{0.00, {0.0, 0.0, 0.0}, 0.0},
          {0.30, {0.45, 0.20, 0.18}, 0.0},
          {0.45, {0.85, 0.50, 0.42}, 0.04},
          {0.65, {0.95, 0.82, 0.72}, 0.25},
          {1.00, {1.0, 1.0, 0.96}, 0.60}}},
        {RenderMode::Composite,
         true,
         {{0.00, {0.0, 0.0, 0.0}, 0.0},
          {0.15, {0.30, 0.35, 0.70}, 0.0},
          {0.35, {0.55, 0.65, 0.95}, 0.02},
          {0.70, {0.95, 0.85, 0.60}, 0.06},
          {1.00, {1.0, 1.0, 1.0}, 0.12}}},
        {RenderMode::MaximumIntensity,
         false,
         {{0.00, {1.0, 1.0, 1.0}, 0.0}, {1.00, {1.0, 1.0, 1.0}, 1.0}}},
    };
    return kPresets;
}

} // namespace

std::vector<std::string> transferFunctionPresetNames()
{
    return namesOf<TfPreset>();
}

TransferFunction transferFunctionPreset(TfPreset which, const Window& window)
{
    const Preset& preset = presets().at(std::size_t(which));
    TransferFunction tf;
    tf.mode = preset.mode;
    tf.shading = preset.shading;
    const double width = std::max(window.high - window.low, 1e-6);
    for (const auto& p : preset.points)
        tf.points.push_back({window.low + p.position * width, p.colour, p.opacity});
    return tf;
}

TransferFunction transferFunctionPreset(const std::string& name, const Window& window)
{
    if (const auto preset = valueNamed<TfPreset>(name))
        return transferFunctionPreset(*preset, window);
    throw Error(name + ": unknown transfer function (known: " + nameList<TfPreset>() + ")");
}

} // namespace volclip::render

namespace volclip::render {

TransferTable correctedForStep(const TransferTable& table, float stepVoxels)
{
    TransferTable corrected = table;
    for (auto& entry : corrected.rgba)
        entry.a = 1.0f - std::pow(1.0f - std::clamp(entry.a, 0.0f, 1.0f), stepVoxels);
    return corrected;
}

float maxOpacityOver(const TransferTable& table, double low, double high)
{
    const int size = int(table.rgba.size());
    const auto entry = [&](double value) {
        return std::floor(table.coordinateOf(value) * size - 0.5);
    };
    const int first = int(std::clamp(entry(low), 0.0, double(size - 1)));
    const int last = int(std::clamp(entry(high) + 1.0, 0.0, double(size - 1)));
    float maxAlpha = 0.0f;
    for (int i = first; i <= last; ++i) maxAlpha = std::max(maxAlpha, table.rgba[std::size_t(i)].a);
    return maxAlpha;
}

} // namespace volclip::render
