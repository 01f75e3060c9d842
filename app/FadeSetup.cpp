#include "FadeSetup.h"

#include "volclip/io/Error.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/Resample.h"

#include <algorithm>
#include <optional>

namespace volclip::app {

void addFadeOptions(CLI::App& command, FadeOptions& options)
{
    command.add_option("--fade-labels", options.labels,
                       "focus + context: labels of --labels that keep their opacity while the "
                       "rest fades with distance from them, e.g. 37,38");
    command.add_option("--fade-width", options.widthMm,
                       "distance (mm) over which the opacity falls to the context (default 15)")
        ->check(CLI::Range(0.1, 500.0));
    command.add_option("--fade-context", options.context,
                       "opacity weight of the context far from the focus (default 0.15)")
        ->check(CLI::Range(0.0, 1.0));
    command.add_option("--fade-resolution", options.resolution,
                       "voxels along the fade field's longest side (default 128)")
        ->check(CLI::Range(4, 1024));
}

render::FadeField buildFadeField(const FadeOptions& options, const std::string& labelsPath,
                                 const io::Volume& volume, const io::LabelMap* labelMap)
{
    render::FadeField fade;
    if (options.labels.empty()) {
        const FadeOptions defaults;
        if (options.widthMm != defaults.widthMm || options.context != defaults.context ||
            options.resolution != defaults.resolution)
            throw Error("--fade-width, --fade-context and --fade-resolution need --fade-labels");
        return fade;
    }
    if (labelsPath.empty()) throw Error("--fade-labels needs --labels FILE");
    std::optional<io::LabelMap> read;
    if (!labelMap) labelMap = &read.emplace(io::readLabelMap(labelsPath));
    const io::LabelMap& labels = *labelMap;
    const auto ids = segmentation::parseLabelIds(options.labels, "--fade-labels");
    segmentation::requirePresent(ids, labels, labelsPath);
    // Fading is smooth by nature: a coarser grid than the volume's is enough (and small).
    const int longest = std::max({volume.grid.dims.x, volume.grid.dims.y, volume.grid.dims.z});
    const io::Grid grid =
        segmentation::gridWithResolution(volume.grid, std::min(options.resolution, longest));
    const segmentation::Mask focus =
        segmentation::maskOfLabels(segmentation::resampleNearest(labels, grid), ids);
    if (focus.count() == 0)
        throw Error("--fade-labels " + options.labels + ": the labels vanish on the fade grid; " +
                    "raise --fade-resolution");
    const segmentation::DistanceField distance =
        segmentation::distanceFromMask(focus, options.widthMm);
    fade.grid = grid;
    fade.weights = segmentation::fadeWeights(distance, options.widthMm, options.context);
    return fade;
}

} // namespace volclip::app
