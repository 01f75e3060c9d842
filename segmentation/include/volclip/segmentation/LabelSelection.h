#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace volclip::segmentation {

/// "37,38,41-44" -> {37, 38, 41, 42, 43, 44}, sorted and unique. Throws volclip::Error naming
/// `flag` for malformed text, IDs outside 1..65535, or reversed ranges.
std::vector<std::uint16_t> parseLabelIds(const std::string& text,
                                         const std::string& flag = "--ids");

/// {1, 2, 3, 5, 6} -> "1-3,5,6": what parseLabelIds reads back (sorted; runs of three or
/// more as ranges).
std::string formatLabelIds(std::vector<std::uint16_t> ids);

/// "Hippocampus_L,Hippocampus_R" -> their IDs in `table` (exact, then case-insensitive match).
/// An unknown name throws volclip::Error listing the closest names of the table.
std::vector<std::uint16_t> labelIdsByName(const std::string& names, const io::LabelTable& table,
                                          const std::string& flag = "--names");

/// The ID of the label `name` in `table`: an exact match, else a case-insensitive one. A name
/// may list alternatives separated by '|' ("Left-Hippocampus|Hippocampus_L", FreeSurfer's and
/// AAL's names): the first one the table has.
std::optional<std::uint16_t> labelIdNamed(const std::string& name, const io::LabelTable& table);

/// "Hipocampus_L: no such label (closest: Hippocampus_L, ...)": the five closest names of
/// `table` by edit distance (to the nearest alternative), for a name labelIdNamed does not find.
std::string unknownLabelProblem(const std::string& name, const io::LabelTable& table);

/// Throw volclip::Error when `ids` is empty or an ID does not occur in `labels` (the message
/// lists the absent IDs and the closest present ones).
void requirePresent(const std::vector<std::uint16_t>& ids, const io::LabelMap& labels,
                    const std::string& labelsName);

} // namespace volclip::segmentation
