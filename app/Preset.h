#pragma once

#include "Scene.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace volclip::app {

/// The preset schema version this build reads and writes (docs/presets.md).
constexpr int kPresetVersion = 1;

/// Folders where shipped presets are found by name: $VOLCLIP_PRESETS, the install's
/// share/volclip/presets, and the source tree's presets/.
std::vector<std::filesystem::path> presetFolders();

/// A preset file from `--preset FILE.json|NAME`: a path to a file, or the name of a shipped
/// preset. Throws Error when neither exists (listing the shipped names).
std::filesystem::path findPreset(const std::string& fileOrName);

/// Names of the shipped presets (files NAME.json in the first preset folder that has any).
std::vector<std::string> shippedPresetNames();

/// Lay the preset in `file` over `options`: every key it names replaces the option, the rest
/// keep their values. Relative paths are taken from the preset's folder, then from the data
/// folders ($VOLCLIP_DATA, then mricron-data's templates). Throws Error "FILE: KEY: problem"
/// for an unknown key, a value of the wrong type or range, a newer version, or a missing file.
void applyPreset(const std::filesystem::path& file, SceneOptions& options);

/// The scene options as a preset to be saved at `presetFile`: every key explicit, paths
/// relative to the preset's folder (bare names for files in a data folder).
nlohmann::json presetFromOptions(const SceneOptions& options,
                                 const std::filesystem::path& presetFile);

} // namespace volclip::app
