#include "volclip/io/AtomicFile.h"

#include "volclip/core/Error.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <random>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

std::atomic<unsigned> gTemporaryCounter{0};

[[noreturn]] void cannotWrite(const fs::path& path, const std::string& reason)
{
    throw Error(path.string() + ": cannot write: " + reason);
}

/// A hidden name beside `path` that ends with the same extension, because some writers (OpenCV)
/// choose the encoder from it.
fs::path temporaryBeside(const fs::path& path)
{
    // The process ID alone repeats across the containers of a job array on one shared file
    // system: a random part per process keeps their temporaries apart.
    static const std::uint64_t kProcessTag =
        std::random_device{}() * 0x9e3779b97f4a7c15ull ^ std::uint64_t(::getpid());
    const std::string name = path.filename().string();
    char tag[17];
    std::snprintf(tag, sizeof tag, "%016llx", static_cast<unsigned long long>(kProcessTag));
    const std::string temporary = "." + name + ".tmp-" + std::to_string(::getpid()) + "-" + tag +
                                  "-" + std::to_string(gTemporaryCounter.fetch_add(1)) +
                                  path.extension().string();
    return path.parent_path() / temporary;
}

void removeQuietly(const fs::path& path)
{
    std::error_code ignored;
    fs::remove(path, ignored);
}

/// Error unless `path` can be a file in an existing folder.
void requireWritablePlace(const fs::path& path)
{
    if (path.filename().empty()) cannotWrite(path, "not a file name");
    const fs::path folder = path.parent_path().empty() ? fs::path(".") : path.parent_path();
    std::error_code error;
    const auto folderStatus = fs::status(folder, error);
    if (folderStatus.type() == fs::file_type::not_found)
        cannotWrite(path, "folder " + folder.string() + " does not exist");
    if (folderStatus.type() != fs::file_type::directory)
        cannotWrite(path, folder.string() + " is not a folder");
    if (fs::is_directory(path, error)) cannotWrite(path, "is a directory");
}

/// A new, empty temporary beside `path`. Created first so that an unwritable folder is reported
/// with the target's name rather than as a failure deep inside some encoder.
fs::path createTemporary(const fs::path& path)
{
    const fs::path temporary = temporaryBeside(path);
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) cannotWrite(path, std::strerror(errno));
    ::close(fd);
    return temporary;
}

} // namespace

void writeAtomically(const fs::path& path,
                     const std::function<void(const fs::path& temporary)>& write)
{
    writeAtomicallyTogether(
        {path}, [&](const std::vector<fs::path>& temporaries) { write(temporaries.front()); });
}

void writeTextAtomically(const fs::path& path, std::string_view text)
{
    writeAtomically(path, [&](const fs::path& temporary) {
        std::ofstream out(temporary, std::ios::binary);
        out.write(text.data(), std::streamsize(text.size()));
        out.close();
        if (!out) throw Error(path.string() + ": cannot write");
    });
}

void writeAtomicallyTogether(
    const std::vector<fs::path>& paths,
    const std::function<void(const std::vector<fs::path>& temporaries)>& write)
{
    for (const fs::path& path : paths) requireWritablePlace(path);
    std::vector<fs::path> temporaries;
    std::vector<bool> existed;
    try {
        for (const fs::path& path : paths) {
            std::error_code error;
            existed.push_back(fs::exists(fs::symlink_status(path, error)));
            temporaries.push_back(createTemporary(path));
        }
        write(temporaries);
    } catch (...) {
        for (const fs::path& temporary : temporaries) removeQuietly(temporary);
        throw;
    }
    for (std::size_t i = 0; i < paths.size(); ++i) {
        std::error_code error;
        fs::rename(temporaries[i], paths[i], error);
        if (!error) continue;
        // Half of a set of files is worse than none: undo what this call added.
        for (std::size_t j = i; j < paths.size(); ++j) removeQuietly(temporaries[j]);
        for (std::size_t j = 0; j < i; ++j)
            if (!existed[j]) removeQuietly(paths[j]);
        cannotWrite(paths[i], error.message());
    }
}

} // namespace volclip::io
