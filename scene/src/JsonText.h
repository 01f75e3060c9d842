#pragma once

// JSON text as the scene library writes it (`info --json`, presets). Private to the library:
// nlohmann's types stay out of its public headers, which give JSON as text.

#include <nlohmann/json.hpp>

#include <string>

namespace volclip::scene {

/// Dump JSON built from file contents: invalid UTF-8 there (a Latin-1 DICOM description, a
/// segment name) becomes U+FFFD instead of an exception.
inline std::string dumpJson(const nlohmann::json& json, int indent = -1)
{
    return json.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

} // namespace volclip::scene
