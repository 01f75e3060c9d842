#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace volclip::scene {

/// Dump JSON built from file contents: invalid UTF-8 there (a Latin-1 DICOM description, a
/// segment name) becomes U+FFFD instead of an exception.
std::string dumpJson(const nlohmann::json& json, int indent = -1);

/// Write `json` (indented) atomically; throws Error when it cannot be written.
void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json);

} // namespace volclip::scene
