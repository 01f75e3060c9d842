#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Fade.h"

#include <CLI/CLI.hpp>

#include <string>

namespace volclip::app {

/// Smooth fading flags (paper §7): focus + context. Samples inside the focus labels keep their
/// opacity; outside, it falls smoothly to the context weight over the fade width.
struct FadeOptions {
    std::string labels;    // --fade-labels IDS of --labels; empty: no fading
    float widthMm = 15.0f; // --fade-width
    float context = 0.15f; // --fade-context: the opacity weight far from the focus
    int resolution = 128;  // --fade-resolution: voxels along the fade field's longest side
};

void addFadeOptions(CLI::App& command, FadeOptions& options);

/// The fade field the flags ask for over the volume's box, from the label map at `labelsPath`.
/// Empty without --fade-labels. `labelMap`: the map at `labelsPath` when the caller has read it
/// already. Throws Error on bad input.
render::FadeField buildFadeField(const FadeOptions& options, const std::string& labelsPath,
                                 const io::Volume& volume, const io::LabelMap* labelMap = nullptr);

} // namespace volclip::app
