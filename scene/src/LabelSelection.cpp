#include "volclip/scene/LabelSelection.h"

#include "volclip/core/Error.h"
#include "volclip/core/Text.h"
#include "volclip/scene/Scene.h"
#include "volclip/segmentation/LabelSelection.h"

#include <algorithm>
#include <set>

namespace volclip::scene {

namespace {

/// An item of a label list that is an ID or a range: digits, or digits, one dash, digits
/// (blanks around them allowed).
bool isNumericItem(const std::string& item)
{
    const std::string core = trim(item);
    const auto digits = [](const std::string& part) {
        return !part.empty() && part.find_first_not_of("0123456789") == std::string::npos;
    };
    const std::size_t dash = core.find('-');
    if (dash == std::string::npos) return digits(core);
    return digits(trim(core.substr(0, dash))) && digits(trim(core.substr(dash + 1)));
}

} // namespace

LabelSelection parseLabelSelection(const std::string& text, const std::string& what)
{
    LabelSelection selection;
    // All numeric: parsed as one list, so that its errors quote the whole of it.
    if (text.find_first_not_of("0123456789,- \t") == std::string::npos) {
        selection.ids = segmentation::parseLabelIds(text, what);
        return selection;
    }
    std::set<std::uint16_t> ids;
    for (const std::string& item : splitAt(text, ',')) {
        if (isNumericItem(item)) {
            for (std::uint16_t id : segmentation::parseLabelIds(item, what)) ids.insert(id);
        } else {
            std::string name = trim(item);
            if (name.empty()) throw Error(what + " " + text + ": empty name");
            selection.names.push_back(std::move(name));
        }
    }
    selection.ids.assign(ids.begin(), ids.end());
    return selection;
}

LabelSelection parseLabelNames(const std::string& text, const std::string& what,
                               bool commaSeparated)
{
    LabelSelection selection;
    const std::vector<std::string> items =
        commaSeparated ? splitAt(text, ',') : std::vector<std::string>{text};
    for (const std::string& item : items) {
        std::string name = trim(item);
        if (name.empty()) throw Error(what + " " + text + ": empty name");
        selection.names.push_back(std::move(name));
    }
    return selection;
}

std::string formatLabelSelection(const LabelSelection& selection)
{
    std::string text = selection.ids.empty() ? "" : segmentation::formatLabelIds(selection.ids);
    for (const std::string& name : selection.names) text += (text.empty() ? "" : ",") + name;
    return text;
}

LabelIds resolveLabels(const LabelSelection& selection, const io::LabelTable* table,
                       const std::string& field, const std::string& labelsName)
{
    std::set<std::uint16_t> ids(selection.ids.begin(), selection.ids.end());
    if (!selection.names.empty() && !table && labelsName.empty())
        throw SpecError(field, "label names need a label map with a label table", "labels");
    if (!selection.names.empty() && !table)
        throw SpecError(field,
                        "label names need a label table, and there is no label table beside " +
                            labelsName + "; give one, or label IDs",
                        "label_table");
    for (const std::string& name : selection.names) {
        const std::optional<std::uint16_t> id = segmentation::labelIdNamed(name, *table);
        if (!id) throw SpecError(field, segmentation::unknownLabelProblem(name, *table));
        ids.insert(*id);
    }
    return {ids.begin(), ids.end()};
}

} // namespace volclip::scene
