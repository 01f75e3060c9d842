#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace volclip::io {

/// Throw Error naming `flag` unless `path` ends in one of `extensions` and its folder exists:
/// checked before any work, so bad output paths fail fast and leave nothing behind.
void checkOutputPath(const std::filesystem::path& path, const std::vector<std::string>& extensions,
                     const std::string& flag);

/// checkOutputPath, and that a file can be written there now: `path` is not a folder and a
/// temporary file can be made beside it (then removed). For outputs written only at the end of
/// a long run (the viewer's --stats), so that they fail before it begins.
void checkWritableOutput(const std::filesystem::path& path,
                         const std::vector<std::string>& extensions, const std::string& flag);

/// An input of a command: the flag that named it (for the message) and its path.
struct CommandInput {
    std::string flag;
    std::filesystem::path path;
};

/// Throw Error "OUTPUT is an input of this command (FLAG INPUT)" when one of `outputs` (the
/// output and every side file the command would write) is the same existing file as one of
/// `inputs`: checked before any work, so a command never overwrites what it reads.
void refuseOverwritingInputs(const std::vector<std::filesystem::path>& outputs,
                             const std::vector<CommandInput>& inputs);

/// STEMN.EXTENSION in the current folder for the first N >= 1 that does not exist yet.
std::filesystem::path nextFreePath(const std::string& stem, const std::string& extension);

} // namespace volclip::io
