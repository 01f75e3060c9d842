#include "TagSetup.h"

#include "volclip/io/Error.h"
#include "volclip/io/LabelTable.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Resample.h"

#include "Scene.h"

#include <cmath>
#include <set>

namespace volclip::app {

namespace {

/// "37,38=mr-brain" -> ("37,38", "mr-brain"); throws Error naming `flag`.
std::pair<std::string, std::string> splitAssignment(const std::string& text, const std::string& flag,
                                                    const char* valueName, const char* example)
{
    const auto equals = text.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == text.size())
        throw Error(flag + " " + text + ": expected IDS=" + valueName + ", for example 37,38=" +
                    example);
    return {text.substr(0, equals), text.substr(equals + 1)};
}

} // namespace

std::vector<TagStyleOptions> TagOptions::allStyles() const
{
    std::vector<TagStyleOptions> all = styles;
    for (const std::string& text : tfFlags) {
        const auto [which, name] = splitAssignment(text, "--tag-tf", "NAME", "mr-brain");
        TagStyleOptions style;
        style.labels = which;
        style.tf.emplace();
        style.tf->preset = name;
        style.origin = "--tag-tf";
        all.push_back(style);
    }
    for (const std::string& text : colourFlags) {
        const auto [which, colour] = splitAssignment(text, "--tag-colour", "COLOUR", "#ffcc00");
        TagStyleOptions style;
        style.labels = which;
        style.colour = parseColour(colour, "--tag-colour " + which + "=");
        style.origin = "--tag-colour";
        all.push_back(style);
    }
    return all;
}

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
    command.add_option("--tag-tf", options.tfFlags,
                       "a transfer function preset for some tags, IDS=NAME, e.g. 37,38=mr-brain "
                       "(repeatable; default: the base one tinted by the label colour)");
    command.add_option("--tag-colour", options.colourFlags,
                       "a colour for some tags, IDS=R,G,B or IDS=#rrggbb (repeatable)");
    command.add_option("--label-table", options.labelTable,
                       "label names and colours (default: the table beside --labels)");
}

render::TagSet buildTagSet(const TagOptions& options, const std::string& labelsPath,
                           const io::Volume& volume, const render::Window& window,
                           const io::LabelMap* labelMap)
{
    render::TagSet set;
    if (options.tags != "on") {
        for (const auto& [given, flag] :
             {std::pair{!options.tagLabels.empty(), "--tag-labels"},
              std::pair{!options.unclipped.empty(), "--tag-unclipped"},
              std::pair{!options.tfFlags.empty(), "--tag-tf"},
              std::pair{!options.colourFlags.empty(), "--tag-colour"}})
            if (given) throw Error(std::string(flag) + " needs --tags on");
        return set;
    }
    if (labelsPath.empty()) throw Error("--tags on needs --labels FILE");
    io::LabelMap labels = labelMap ? *labelMap : io::readLabelMap(labelsPath);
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
        style.colour = io::paletteColour(ids[i]);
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
    // Styles, then the flags: later entries win.
    for (const TagStyleOptions& style : options.allStyles()) {
        const std::string& where = style.origin;
        render::TransferFunction tf;
        if (style.tf) tf = style.tf->resolve(window, where);
        for (std::uint16_t id : segmentation::parseLabelIds(style.labels, where)) {
            if (tagOf[id] == 0)
                throw Error(where + " " + style.labels + ": label " + std::to_string(id) +
                            " is not tagged");
            render::TagStyle& target = set.styles[tagOf[id] - 1];
            if (style.colour) target.colour = *style.colour;
            if (style.opacity) target.opacity = *style.opacity;
            if (style.visible) target.visible = *style.visible;
            if (style.clipped) target.clipped = *style.clipped;
            if (style.tf) target.tf = tf;
        }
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
