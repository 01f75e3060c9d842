#pragma once

#include <filesystem>
#include <functional>

namespace volclip::io {

/// Write a file atomically: `write` gets a temporary path beside `path` and fills it; on success
/// the temporary is renamed onto `path`, on any exception it is removed and the exception
/// rethrown. Throws Error when the folder is not writable.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& temporary)>& write);

} // namespace volclip::io
