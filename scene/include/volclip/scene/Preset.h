#pragma once

#include "volclip/io/LabelTable.h"
#include "volclip/scene/SceneSpec.h"

#include <filesystem>
#include <string>
#include <vector>

/// Presets: a scene saved as JSON (docs/presets.md), read into and written from a SceneSpec.
namespace volclip::scene {

/// The preset schema version this build reads and writes.
constexpr int kPresetVersion = 1;

/// A preset file from a path to a file or the name of a shipped preset. Throws Error when
/// neither exists (listing the shipped names); `what` names the flag or field that asked.
std::filesystem::path findPreset(const std::string& fileOrName, const std::string& what = "preset");

/// Names of the shipped presets (files NAME.json in the first of io::presetFolders() that has
/// any).
std::vector<std::string> shippedPresetNames();

/// Lay the preset in `file` over `spec`: every key it names replaces the field, the rest keep
/// their values. Relative paths are taken from the preset's folder, then from the data folders
/// (io::dataFolders()). Throws Error "FILE: KEY: problem" for an
/// unknown key, a value of the wrong type or range, a newer version, or a missing file.
void applyPreset(const std::filesystem::path& file, SceneSpec& spec);

/// The preset in `file` over the default spec.
SceneSpec loadPreset(const std::filesystem::path& file);

/// The spec as a preset to be saved at `presetFile`: the JSON text of the file (indented, ending
/// in a newline), every key explicit, paths relative to the preset's folder (bare names for
/// files in a data folder). Throws Error for what a preset cannot name (a clip mesh in memory).
std::string presetText(const SceneSpec& spec, const std::filesystem::path& presetFile);

/// Write presetText(spec, presetFile) to `presetFile`, atomically: applyPreset reads it back to
/// an equal spec. Throws Error when it cannot be written (or presetText throws; nothing is
/// written then).
void savePreset(const SceneSpec& spec, const std::filesystem::path& presetFile);

/// The spec with each label ID of its clip objects, tags, fading and camera frame given by its
/// name in `table` instead, so that a preset of it fits any label map whose table has those
/// names (`--save-preset --portable`). `given`: the spec as given before its names were
/// resolved (Scene::spec holds IDs only), whose names, alternatives and all, are kept. Throws
/// Error naming `tableName` for an ID the table has no name for, a name two IDs share, or one
/// that reads as IDs.
SceneSpec portableSpec(const SceneSpec& spec, const io::LabelTable& table,
                       const std::string& tableName, const SceneSpec* given = nullptr);

} // namespace volclip::scene
