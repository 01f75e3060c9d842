#pragma once

#include "volclip/io/LabelTable.h"

#include <cstdint>
#include <string>
#include <vector>

namespace volclip::scene {

using LabelIds = std::vector<std::uint16_t>;

/// Labels as a front end was given them: IDs (ranges expanded) and names of the label table,
/// which resolveLabels turns into IDs once the table is known.
struct LabelSelection {
    LabelIds ids;
    std::vector<std::string> names;
    bool empty() const { return ids.empty() && names.empty(); }
    bool operator==(const LabelSelection&) const = default;
};

/// "41-44,Left-Hippocampus" -> IDs {41, 42, 43, 44} and names {"Left-Hippocampus"}: each
/// comma-separated item an ID or a range when it is numeric, else a name (FreeSurfer's names
/// have dashes in them). Reads no file. Throws volclip::Error naming `what` (a flag, a preset
/// key) for malformed IDs or an empty name.
LabelSelection parseLabelSelection(const std::string& text, const std::string& what);

/// "Hippocampus_L, Hippocampus_R" -> those names, each trimmed, digits and all (`--names`):
/// a selection of names alone; not comma-separated: the one name `text` (a preset's list item).
/// Throws volclip::Error naming `what` for an empty name.
LabelSelection parseLabelNames(const std::string& text, const std::string& what,
                               bool commaSeparated = true);

/// What parseLabelSelection reads back: "41-44,Left-Hippocampus" (the IDs first).
std::string formatLabelSelection(const LabelSelection& selection);

/// The IDs of a selection: its own and those its names have in `table` (an exact match, else a
/// case-insensitive one), sorted and unique; `table` null: there is none (it is read, never
/// copied). Throws SpecError(`field`) for a name the table lacks (with the closest names of the
/// table) and for names without a table (`labelsName` names the label map in that message; ""
/// when there is no label map, which the error then names as needed).
LabelIds resolveLabels(const LabelSelection& selection, const io::LabelTable* table,
                       const std::string& field, const std::string& labelsName);

} // namespace volclip::scene
