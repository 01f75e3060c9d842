#include "TagSetup.h"

#include "volclip/io/Error.h"
#include "volclip/io/LabelTable.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Resample.h"

#include <cmath>
#include <set>

namespace volclip::app {

namespace {

/// A colour for a label without one in its table: hues spread by the golden angle.
glm::vec3 paletteColour(std::uint16_t id)
{
    const double hue = std::fmod(double(id) * 0.618033988749895, 1.0) * 6.0;
    const double x = 1.0 - std::abs(std::fmod(hue, 2.0) - 1.0);
    const glm::dvec3 rgb = hue < 1 ? glm::dvec3(1, x, 0) : hue < 2 ? glm::dvec3(x, 1, 0)
                         : hue < 3 ? glm::dvec3(0, 1, x) : hue < 4 ? glm::dvec3(0, x, 1)
                         : hue < 5 ? glm::dvec3(x, 0, 1) : glm::dvec3(1, 0, x);
    return glm::vec3(0.35 + 0.65 * rgb);
}

} // namespace

void addTagOptions(CLI::App& command, TagOptions& options)
{
    command.add_option("--tags", options.tags,
                       "per-label transfer functions: each label of --labels tinted by its "
                       "label table colour (on|off, default off)")
        ->check(CLI::IsMember({"on", "off"}));
    command.add_option("--tag-labels", options.tagLabels,
                       "labels to tag, e.g. 37,38,41-44 (default: every label in the map)");
    command.add_option("--untagged", options.untagged,
                       "voxels of no tag: shown with the base transfer function, or hidden")
        ->check(CLI::IsMember({"shown", "hidden"}));
    command.add_option("--tag-boundaries", options.boundaries,
                       "smooth (trilinear vote of the 8 neighbours, default) or nearest")
        ->check(CLI::IsMember({"smooth", "nearest"}));
    command.add_option("--tag-unclipped", options.unclipped,
                       "tagged labels the clip objects leave alone, e.g. 37,38");
    command.add_option("--tag-opacity", options.opacity, "opacity scale of the tags (default 1)")
        ->check(CLI::Range(0.0, 10.0));
    command.add_option("--label-table", options.labelTable,
                       "label names and colours (default: the table beside --labels)");
}

render::TagSet buildTagSet(const TagOptions& options, const std::string& labelsPath,
                           const io::Volume& volume)
{
    render::TagSet set;
    if (options.tags != "on") {
        for (const auto& [value, flag] : {std::pair{options.tagLabels, "--tag-labels"},
                                          std::pair{options.unclipped, "--tag-unclipped"}})
            if (!value.empty()) throw Error(std::string(flag) + " needs --tags on");
        return set;
    }
    if (labelsPath.empty()) throw Error("--tags on needs --labels FILE");
    io::LabelMap labels = io::readLabelMap(labelsPath);
    std::vector<std::uint16_t> ids;
    if (options.tagLabels.empty()) {
        ids = labels.distinctLabels();
        if (ids.empty()) throw Error("--labels " + labelsPath + ": no labels to tag");
    } else {
        ids = segmentation::parseLabelIds(options.tagLabels, "--tag-labels");
        segmentation::requirePresent(ids, labels, labelsPath);
    }
    if (int(ids.size()) > render::kMaxTags)
        throw Error("--labels " + labelsPath + ": " + std::to_string(ids.size()) +
                    " labels are more than the " + std::to_string(render::kMaxTags) +
                    " tags one render holds");
    std::set<std::uint16_t> unclipped;
    if (!options.unclipped.empty())
        for (std::uint16_t id : segmentation::parseLabelIds(options.unclipped, "--tag-unclipped")) {
            if (!std::binary_search(ids.begin(), ids.end(), id))
                throw Error("--tag-unclipped: label " + std::to_string(id) + " is not tagged");
            unclipped.insert(id);
        }
    std::optional<io::LabelTable> table;
    if (!options.labelTable.empty())
        table = io::readLabelTable(options.labelTable);
    else
        table = io::findLabelTableBeside(labelsPath);

    // Tag i + 1 for ids[i]; every other label untagged.
    std::vector<std::uint16_t> tagOf(65536, 0);
    for (std::size_t i = 0; i < ids.size(); ++i) {
        tagOf[ids[i]] = std::uint16_t(i + 1);
        render::TagStyle style;
        style.colour = paletteColour(ids[i]);
        if (table) {
            const auto entry = table->entries.find(ids[i]);
            if (entry != table->entries.end()) {
                style.name = entry->second.name;
                if (entry->second.hasColour) style.colour = glm::vec3(entry->second.colour) / 255.0f;
            }
        }
        if (style.name.empty()) style.name = "label " + std::to_string(ids[i]);
        style.opacity = options.opacity;
        style.clipped = !unclipped.count(ids[i]);
        set.styles.push_back(style);
    }
    if (!segmentation::sameGrid(labels.grid, volume.grid))
        labels = segmentation::resampleNearest(labels, volume.grid);
    for (std::uint16_t& value : labels.labels) value = tagOf[value];
    set.tags = std::make_shared<io::LabelMap>(std::move(labels));
    set.untagged.visible = options.untagged == "shown";
    set.smoothBoundaries = options.boundaries == "smooth";
    return set;
}

} // namespace volclip::app
