#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

namespace volclip::app {

using Clock = std::chrono::steady_clock;

inline double secondsSince(Clock::time_point start)
{
    return std::chrono::duration<double>(Clock::now() - start).count();
}

/// Throw Error naming `flag` unless `path` ends in one of `extensions` and its folder exists:
/// checked before any work, so bad output paths fail fast and leave nothing behind.
void checkOutputPath(const std::filesystem::path& path, const std::vector<std::string>& extensions,
                     const std::string& flag);

/// STEMN.EXTENSION in the current folder for the first N >= 1 that does not exist yet.
std::filesystem::path nextFreePath(const std::string& stem, const std::string& extension);

/// Write `json` (indented) atomically; throws Error when it cannot be written.
void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json);

} // namespace volclip::app
