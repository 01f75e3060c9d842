#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace volclip {

/// The blanks trim() takes off by default: spaces and tabs (what a person puts around the items
/// of a list: "37, 38", "Hippocampus_L,\tHippocampus_R").
inline constexpr std::string_view kBlanks = " \t";

/// Every kind of white space of the C locale (isspace): for text from files.
inline constexpr std::string_view kWhiteSpace = " \t\n\v\f\r";

/// `text` without the characters of `blanks` at its start and end ("  a b " -> "a b"; all
/// blanks -> "").
std::string trim(std::string_view text, std::string_view blanks = kBlanks);

/// `text` cut at each `separator`, which no part keeps: n separators give n + 1 parts, empty
/// ones included ("a,,b" -> "a", "", "b"; "" -> one empty part; "a," -> "a", ""). Parts are not
/// trimmed.
std::vector<std::string> splitAt(std::string_view text, char separator);

} // namespace volclip
