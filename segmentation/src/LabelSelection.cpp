#include "volclip/segmentation/LabelSelection.h"

#include "volclip/core/Error.h"
#include "volclip/core/Text.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>
#include <optional>
#include <set>

namespace volclip::segmentation {

namespace {

std::string lower(std::string text)
{
    std::transform(text.begin(), text.end(), text.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return text;
}

/// Levenshtein distance, case-insensitive, for "did you mean" lists.
std::size_t editDistance(const std::string& a, const std::string& b)
{
    const std::string x = lower(a);
    const std::string y = lower(b);
    std::vector<std::size_t> previous(y.size() + 1);
    std::vector<std::size_t> current(y.size() + 1);
    for (std::size_t j = 0; j <= y.size(); ++j) previous[j] = j;
    for (std::size_t i = 1; i <= x.size(); ++i) {
        current[0] = i;
        for (std::size_t j = 1; j <= y.size(); ++j)
            current[j] = std::min({previous[j] + 1, current[j - 1] + 1,
                                   previous[j - 1] + (x[i - 1] == y[j - 1] ? 0 : 1)});
        std::swap(previous, current);
    }
    return previous[y.size()];
}

} // namespace

std::string formatLabelIds(std::vector<std::uint16_t> ids)
{
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    std::string text;
    for (std::size_t i = 0; i < ids.size();) {
        std::size_t j = i;
        while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
        // Runs of three or more as ranges; a pair stays a pair ("37,38").
        if (j < i + 2) j = i;
        if (!text.empty()) text += ",";
        text += std::to_string(ids[i]);
        if (j > i) text += "-" + std::to_string(ids[j]);
        i = j + 1;
    }
    return text;
}

std::vector<std::uint16_t> parseLabelIds(const std::string& text, const std::string& flag)
{
    std::set<std::uint16_t> ids;
    const auto fail = [&](const std::string& why) {
        return Error(flag + " " + text + ": " + why +
                     " (expected IDs and ranges such as 37,38,41-44)");
    };
    const auto number = [&](const std::string& part) {
        long value = 0;
        const auto result = std::from_chars(part.data(), part.data() + part.size(), value);
        if (part.empty() || result.ec != std::errc{} || result.ptr != part.data() + part.size())
            throw fail("'" + part + "' is not a label ID");
        if (value < 1 || value > 65535) throw fail(part + " is outside 1..65535");
        return std::uint16_t(value);
    };
    if (trim(text).empty()) throw fail("no IDs");
    for (const std::string& raw : splitAt(text, ',')) {
        const std::string part = trim(raw);
        const auto dash = part.find('-', 1);
        if (dash == std::string::npos) {
            ids.insert(number(part));
            continue;
        }
        const std::uint16_t first = number(trim(part.substr(0, dash)));
        const std::uint16_t last = number(trim(part.substr(dash + 1)));
        if (last < first) throw fail("range " + part + " runs backwards");
        for (unsigned id = first; id <= last; ++id) ids.insert(std::uint16_t(id));
    }
    return {ids.begin(), ids.end()};
}

namespace {

/// "Left-Hippocampus|Hippocampus_L" -> its alternatives, each trimmed.
std::vector<std::string> alternativesOf(const std::string& name)
{
    std::vector<std::string> alternatives;
    for (const std::string& alternative : splitAt(name, '|')) {
        const std::string trimmed = trim(alternative);
        if (!trimmed.empty()) alternatives.push_back(trimmed);
    }
    return alternatives;
}

std::optional<std::uint16_t> entryNamed(const std::string& name, const io::LabelTable& table)
{
    // Of several entries of one name, the last (highest ID).
    std::optional<std::uint16_t> found;
    for (const auto& [id, entry] : table.entries)
        if (entry.name == name) found = id;
    if (!found)
        for (const auto& [id, entry] : table.entries)
            if (lower(entry.name) == lower(name)) found = id;
    return found;
}

} // namespace

std::optional<std::uint16_t> labelIdNamed(const std::string& name, const io::LabelTable& table)
{
    // A name of the table with a '|' in it is that name; else the first alternative found.
    if (const auto whole = entryNamed(name, table)) return whole;
    for (const std::string& alternative : alternativesOf(name))
        if (const auto found = entryNamed(alternative, table)) return found;
    return std::nullopt;
}

std::string unknownLabelProblem(const std::string& name, const io::LabelTable& table)
{
    const std::vector<std::string> alternatives = alternativesOf(name);
    std::vector<std::pair<std::size_t, std::string>> candidates;
    for (const auto& [id, entry] : table.entries) {
        std::size_t nearest = editDistance(name, entry.name);
        for (const std::string& alternative : alternatives)
            nearest = std::min(nearest, editDistance(alternative, entry.name));
        candidates.emplace_back(nearest, entry.name);
    }
    std::sort(candidates.begin(), candidates.end());
    std::string closest;
    for (std::size_t c = 0; c < std::min<std::size_t>(5, candidates.size()); ++c)
        closest += (c ? ", " : "") + candidates[c].second;
    return name + ": no such label" +
           (closest.empty() ? std::string(" (the label table is empty)")
                            : " (closest: " + closest + ")");
}

std::vector<std::uint16_t> labelIdsByName(const std::string& names, const io::LabelTable& table,
                                          const std::string& flag)
{
    std::set<std::uint16_t> ids;
    for (const std::string& raw : splitAt(names, ',')) {
        const std::string name = trim(raw);
        if (name.empty()) throw Error(flag + " " + names + ": empty name");
        const std::optional<std::uint16_t> found = labelIdNamed(name, table);
        if (!found) throw Error(flag + " " + unknownLabelProblem(name, table));
        ids.insert(*found);
    }
    return {ids.begin(), ids.end()};
}

void requirePresent(const std::vector<std::uint16_t>& ids, const io::LabelMap& labels,
                    const std::string& labelsName)
{
    if (ids.empty()) throw Error(labelsName + ": the label selection is empty");
    const std::vector<std::uint16_t> present = labels.distinctLabels();
    std::vector<std::uint16_t> absent;
    for (std::uint16_t id : ids)
        if (!std::binary_search(present.begin(), present.end(), id)) absent.push_back(id);
    if (absent.empty()) return;
    std::string absentText;
    for (std::uint16_t id : absent)
        absentText += (absentText.empty() ? "" : ",") + std::to_string(id);
    std::string closest;
    if (present.empty()) {
        closest = "the label map has no labels";
    } else {
        // The present IDs nearest to the first absent one.
        std::vector<std::uint16_t> byNearness = present;
        std::sort(byNearness.begin(), byNearness.end(), [&](std::uint16_t a, std::uint16_t b) {
            return std::abs(int(a) - int(absent.front())) < std::abs(int(b) - int(absent.front()));
        });
        byNearness.resize(std::min<std::size_t>(5, byNearness.size()));
        std::sort(byNearness.begin(), byNearness.end());
        closest = "closest present:";
        for (std::uint16_t id : byNearness) closest += " " + std::to_string(id);
    }
    throw Error(labelsName + ": label " + absentText + " not present (" + closest + ")");
}

} // namespace volclip::segmentation
