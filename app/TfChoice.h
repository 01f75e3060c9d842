#pragma once

#include "volclip/render/TransferFunction.h"

#include <optional>
#include <string>

namespace volclip::app {

/// A transfer function as flags and presets name it: a built-in preset over a window (the
/// scene's unless given), or explicit control points in scanner units.
struct TfChoice {
    std::string preset = "mr-default";
    std::optional<double> window; // width, scanner units
    std::optional<double> level;  // centre
    std::optional<render::TransferFunction> custom; // control points; preset and window unused

    /// The transfer function over `sceneWindow` (for a preset without its own window). Throws
    /// Error naming `what` for an unknown preset name.
    render::TransferFunction resolve(const render::Window& sceneWindow, const std::string& what) const;
};

} // namespace volclip::app
