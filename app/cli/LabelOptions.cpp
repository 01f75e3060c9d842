#include "LabelOptions.h"

#include "volclip/scene/LabelSelection.h"

#include "volclip/core/Error.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/segmentation/LabelSelection.h"

#include <set>

namespace volclip::app {

void addLabelOptions(CLI::App& command, LabelOptions& options, bool required)
{
    auto* labels = command.add_option("--labels", options.labelsPath,
                                      "label map (NIfTI, NRRD, MetaImage, 3D Slicer .seg.nrrd)");
    if (required) labels->required();
    command.add_option("--ids", options.ids, "label IDs and ranges, e.g. 37,38,41-44");
    command.add_option("--names", options.names, "label names, e.g. Hippocampus_L,Hippocampus_R");
    command.add_option("--label-table", options.labelTable,
                       "label table for --names (default: the one beside the label map)");
}

std::optional<io::LabelTable> labelTableFor(const std::string& labelsPath,
                                            const std::string& labelTable)
{
    if (!labelTable.empty()) return io::readLabelTable(labelTable);
    return io::findLabelTableBeside(labelsPath);
}

std::vector<io::CommandInput> labelInputs(const LabelOptions& options)
{
    std::vector<io::CommandInput> inputs{{"--labels", options.labelsPath}};
    if (!options.labelTable.empty()) {
        inputs.push_back({"--label-table", options.labelTable});
    } else if (!options.labelsPath.empty()) {
        for (const std::filesystem::path& file : io::labelTableFilesBeside(options.labelsPath))
            inputs.push_back({"the label table of --labels", file});
    }
    return inputs;
}

io::Grid gridOfImage(const std::string& path)
{
    if (io::isSlicerSegmentation(path)) return io::readSlicerSegmentation(path).labels.grid;
    return io::readImage(path).grid;
}

SelectedLabels loadSelectedLabels(const LabelOptions& options)
{
    if (options.ids.empty() && options.names.empty())
        throw Error("--labels " + options.labelsPath + ": give --ids or --names to select labels");
    SelectedLabels selected{io::readLabelMap(options.labelsPath), {}};
    scene::LabelSelection selection;
    if (!options.names.empty()) selection = scene::parseLabelNames(options.names, "--names");
    if (!options.ids.empty()) {
        const std::vector<std::uint16_t> ids = segmentation::parseLabelIds(options.ids, "--ids");
        selection.ids.insert(selection.ids.end(), ids.begin(), ids.end());
    }
    const std::optional<io::LabelTable> table =
        selection.names.empty() ? std::nullopt
                                : labelTableFor(options.labelsPath, options.labelTable);
    selected.ids =
        scene::resolveLabels(selection, table ? &*table : nullptr, "--names", options.labelsPath);
    segmentation::requirePresent(selected.ids, selected.labels, options.labelsPath);
    return selected;
}

} // namespace volclip::app
