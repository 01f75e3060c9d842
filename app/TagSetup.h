#pragma once

#include "TfChoice.h"

#include "volclip/io/Volume.h"
#include "volclip/render/Tags.h"

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

namespace volclip::app {

/// How some tagged labels look, overriding the defaults (a preset's `tags.styles`, or
/// `--tag-tf` and `--tag-colour`); later entries override earlier ones.
struct TagStyleOptions {
    std::string labels; // IDS, each of them tagged
    std::optional<glm::vec3> colour;
    std::optional<float> opacity;
    std::optional<bool> visible;
    std::optional<bool> clipped;
    std::optional<TfChoice> tf;
    std::string origin = "tags.styles"; // the preset key or flag it came from, for errors
};

/// Volume tagging flags (paper §7): every selected label of `--labels` becomes a tag tinted by
/// its label table colour.
struct TagOptions {
    std::string tags = "off";       // --tags on|off
    std::string tagLabels;          // --tag-labels IDS; empty: every label in the map
    std::string untagged = "shown"; // --untagged shown|hidden
    std::string boundaries = "smooth";
    std::string unclipped;          // --tag-unclipped IDS: tags the clip objects leave alone
    float opacity = 1.0f;           // --tag-opacity
    std::string labelTable;         // --label-table FILE; default: the table beside --labels
    std::vector<TagStyleOptions> styles;
    std::vector<std::string> tfFlags;     // --tag-tf IDS=NAME
    std::vector<std::string> colourFlags; // --tag-colour IDS=COLOUR

    /// `styles`, then those of --tag-tf and --tag-colour. Throws Error for a malformed flag.
    std::vector<TagStyleOptions> allStyles() const;
};

void addTagOptions(CLI::App& command, TagOptions& options);

/// The tag set the flags ask for, on the volume's grid, from the label map at `labelsPath`
/// (resampled when its grid differs). Empty when --tags is off. Transfer functions of presets
/// without a window of their own take `window`. `labelMap`: the map at `labelsPath` when the
/// caller has read it already. Throws Error on bad input.
render::TagSet buildTagSet(const TagOptions& options, const std::string& labelsPath,
                           const io::Volume& volume, const render::Window& window,
                           const io::LabelMap* labelMap = nullptr);

} // namespace volclip::app
