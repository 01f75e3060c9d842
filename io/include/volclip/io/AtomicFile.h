#pragma once

#include <filesystem>
#include <functional>
#include <string_view>
#include <vector>

namespace volclip::io {

/// Write a file atomically: `write` gets a temporary path beside `path` and fills it; on success
/// the temporary is renamed onto `path`, on any exception it is removed and the exception
/// rethrown. Throws Error when the folder is not writable.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

/// Write `text` as the whole of `path`, atomically (writeAtomically); throws Error naming `path`
/// when it cannot be written.
void writeTextAtomically(const std::filesystem::path& path, std::string_view text);

/// Write several files that belong together (a .nhdr and its data file, an .obj and its .mtl):
/// `write` gets a temporary beside each of `paths`, in the same order, and fills them; when it
/// returns, the temporaries are renamed onto `paths` in that order. On any exception, or when a
/// rename fails, every temporary is removed, and so is each file already renamed into place
/// that did not exist before, then the exception is rethrown (Error for a failed rename).
void writeAtomicallyTogether(
    const std::vector<std::filesystem::path>& paths,
    const std::function<void(const std::vector<std::filesystem::path>& temporaries)>& write);

} // namespace volclip::io
