#pragma once

#include "volclip/core/Names.h"

#include <glm/glm.hpp>

#include <string>
#include <vector>

namespace volclip::render {

/// One control point: intensity in scanner units, colour in [0,1], and opacity per voxel length
/// (the opacity one voxel-long segment of this material has; corrected for the step size).
struct TfPoint {
    double value = 0.0;
    glm::dvec3 colour{1.0};
    double opacity = 0.0;
    bool operator==(const TfPoint&) const = default;
};

enum class RenderMode { Composite, MaximumIntensity };

/// A 1D transfer function, piecewise linear between control points sorted by value, constant
/// outside them.
struct TransferFunction {
    std::vector<TfPoint> points;
    RenderMode mode = RenderMode::Composite;
    /// Whether the preset asks for gradient shading by default.
    bool shading = true;

    glm::dvec4 evaluate(double value) const;
    double minValue() const { return points.empty() ? 0.0 : points.front().value; }
    double maxValue() const { return points.empty() ? 1.0 : points.back().value; }
    bool operator==(const TransferFunction&) const = default;
};

/// The transfer function sampled into a table of `size` entries: entry i holds the TF at
/// domainMin + i / (size - 1) * (domainMax - domainMin), so both ends are exact. A value maps to
/// the texture coordinate of a linearly filtered 1D texture (`coordinateOf`), so the GPU's
/// GL_LINEAR lookup and `lookup` give the same result. Alpha is per voxel length.
struct TransferTable {
    double domainMin = 0.0;
    double domainMax = 1.0;
    std::vector<glm::vec4> rgba;

    /// Texture coordinate of an intensity: entry centres sit at (i + 0.5) / size.
    double coordinateOf(double value) const
    {
        const double n = double(rgba.size());
        return ((value - domainMin) / (domainMax - domainMin) * (n - 1.0) + 0.5) / n;
    }
    /// Linear interpolation between entries, clamped at the ends (GL_CLAMP_TO_EDGE, GL_LINEAR).
    glm::vec4 lookup(double value) const { return lookupAt(coordinateOf(value)); }
    /// The same at a texture coordinate.
    glm::vec4 lookupAt(double coordinate) const;
    /// (a, b) with coordinate = a * t + b for a texture value t of a volume whose intensity is
    /// intensityOffset + intensityScale * 65535 * t (io::Volume's scale and offset).
    glm::dvec2 coordinateMapping(double intensityScale, double intensityOffset) const
    {
        const double n = double(rgba.size());
        const double perIntensity = (n - 1.0) / (n * (domainMax - domainMin));
        return {intensityScale * 65535.0 * perIntensity,
                (intensityOffset - domainMin) * perIntensity + 0.5 / n};
    }
};

TransferTable bakeTransferFunction(const TransferFunction& tf, int size = 1024);

/// An intensity window in scanner units.
struct Window {
    double low = 0.0;
    double high = 1.0;
    static Window fromWidthLevel(double width, double level)
    {
        return {level - 0.5 * width, level + 0.5 * width};
    }
    bool operator==(const Window&) const = default;
};

/// The built-in transfer functions, for T1-weighted MR.
enum class TfPreset { MrDefault, MrBrain, MrTranslucent, Mip };

/// Names of the built-in presets (`mr-default`, `mr-brain`, `mip`, ...), in TfPreset's order.
std::vector<std::string> transferFunctionPresetNames();

/// A built-in preset laid over an intensity window.
TransferFunction transferFunctionPreset(TfPreset preset, const Window& window);
/// The same by name. Throws volclip::Error for an unknown name (the message lists the known
/// ones).
TransferFunction transferFunctionPreset(const std::string& name, const Window& window);

} // namespace volclip::render

namespace volclip {

template <>
struct NameTable<render::TfPreset> {
    static constexpr std::array<NamedValue<render::TfPreset>, 4> entries{{
        {render::TfPreset::MrDefault, "mr-default"},
        {render::TfPreset::MrBrain, "mr-brain"},
        {render::TfPreset::MrTranslucent, "mr-translucent"},
        {render::TfPreset::Mip, "mip"},
    }};
};

} // namespace volclip

namespace volclip::render {

/// The table with its per-voxel-length opacities turned into opacities of one `stepVoxels`-long
/// segment, alpha' = 1 - (1 - alpha)^step. GPU and reference composite this same table.
TransferTable correctedForStep(const TransferTable& table, float stepVoxels);

/// Largest opacity the table can return for any intensity in [low, high] under linear
/// interpolation (conservative: includes the neighbouring entries).
float maxOpacityOver(const TransferTable& table, double low, double high);

} // namespace volclip::render
