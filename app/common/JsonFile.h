#pragma once

// JSON files of the front ends: stats, benchmark rows, the viewer's layouts and sidecars.

#include "volclip/io/AtomicFile.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace volclip::app {

/// Dump JSON built from file contents: invalid UTF-8 there (a Latin-1 DICOM description, a
/// segment name) becomes U+FFFD instead of an exception.
inline std::string dumpJson(const nlohmann::json& json, int indent = -1)
{
    return json.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

/// Write `json` (indented, and a newline) atomically; throws Error when it cannot be written.
inline void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json)
{
    io::writeTextAtomically(path, dumpJson(json, 2) + "\n");
}

} // namespace volclip::app
