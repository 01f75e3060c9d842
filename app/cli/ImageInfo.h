#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

namespace volclip::app {

/// What `volclip info --json FILE [--series S]` prints for one file, as JSON: the grid, type,
/// range and labels of an image; a 3D Slicer segmentation's segments; for a DICOM folder of
/// several series (and no `series`), the list of its series. Throws Error like `info`.
nlohmann::json imageInfoJson(const std::filesystem::path& file, const std::string& series = {});

} // namespace volclip::app
