#pragma once

#include "volclip/io/Volume.h"
#include "volclip/render/Tags.h"

#include <CLI/CLI.hpp>

#include <string>

namespace volclip::app {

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
};

void addTagOptions(CLI::App& command, TagOptions& options);

/// The tag set the flags ask for, on the volume's grid, from the label map at `labelsPath`
/// (resampled when its grid differs). Empty when --tags is off. Throws Error on bad input.
render::TagSet buildTagSet(const TagOptions& options, const std::string& labelsPath,
                           const io::Volume& volume);

} // namespace volclip::app
