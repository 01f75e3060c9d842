#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace volclip {

/// One value of an enum and the name users write for it (flags, presets, scripts, messages).
template <class Enum>
struct NamedValue {
    Enum value;
    const char* name;
};

/// The name table of an enum: specialise it with `static constexpr std::array entries`, one
/// NamedValue per enumerator in the enum's order. Every front end reads names through it, so a
/// value is spelled the same on the command line, in a preset and in an error message.
template <class Enum>
struct NameTable;

/// The name of `value` ("?" for a value the table lacks, which a test rules out).
template <class Enum>
constexpr const char* nameOf(Enum value)
{
    for (const auto& entry : NameTable<Enum>::entries)
        if (entry.value == value) return entry.name;
    return "?";
}

/// The value named `name`, or nothing.
template <class Enum>
constexpr std::optional<Enum> valueNamed(std::string_view name)
{
    for (const auto& entry : NameTable<Enum>::entries)
        if (name == entry.name) return entry.value;
    return std::nullopt;
}

/// Every name, in the enum's order.
template <class Enum>
std::vector<std::string> namesOf()
{
    std::vector<std::string> names;
    for (const auto& entry : NameTable<Enum>::entries) names.emplace_back(entry.name);
    return names;
}

/// "a, b, c" (or with another separator): the names for a message or a help text.
template <class Enum>
std::string nameList(std::string_view separator = ", ")
{
    std::string list;
    for (const auto& entry : NameTable<Enum>::entries) {
        if (!list.empty()) list += separator;
        list += entry.name;
    }
    return list;
}

} // namespace volclip
