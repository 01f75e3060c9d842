#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/OutputFiles.h"

#include <CLI/CLI.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace volclip::app {

/// A label map and a selection of its labels, by ID (`--ids 37,38,41-44`) or by name
/// (`--names Hippocampus_L,Hippocampus_R`, from `--label-table` or the table beside the file).
struct LabelOptions {
    std::string labelsPath;
    std::string ids;
    std::string names;
    std::string labelTable;
};

void addLabelOptions(CLI::App& command, LabelOptions& options, bool required);

struct SelectedLabels {
    io::LabelMap labels;
    std::vector<std::uint16_t> ids;
};

/// The label table of `labelTable` (--label-table) when given, else the one beside the label map
/// (a .seg.nrrd's own segments included); nullopt when there is none. Throws Error.
std::optional<io::LabelTable> labelTableFor(const std::string& labelsPath,
                                            const std::string& labelTable);

/// What the label options make a command read: --labels, and --label-table or the table files
/// beside the label map (for io::refuseOverwritingInputs).
std::vector<io::CommandInput> labelInputs(const LabelOptions& options);

/// The grid of an image, or of a 3D Slicer segmentation (whose 4D layout readImage refuses).
io::Grid gridOfImage(const std::string& path);

/// Read the label map and resolve the selection; throws Error for an empty or absent selection.
SelectedLabels loadSelectedLabels(const LabelOptions& options);

} // namespace volclip::app
