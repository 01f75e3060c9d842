#include "volclip/io/AtomicFile.h"

#include "volclip/io/Error.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>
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
    const std::string name = path.filename().string();
    const std::string temporary = "." + name + ".tmp-" + std::to_string(::getpid()) + "-" +
                                  std::to_string(gTemporaryCounter.fetch_add(1)) +
                                  path.extension().string();
    return path.parent_path() / temporary;
}

void removeQuietly(const fs::path& path)
{
    std::error_code ignored;
    fs::remove(path, ignored);
}

} // namespace

void writeAtomically(const fs::path& path,
                     const std::function<void(const fs::path& temporary)>& write)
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

    const fs::path temporary = temporaryBeside(path);
    // Create the temporary first so that an unwritable folder is reported with the target's name
    // rather than as a failure deep inside some encoder.
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) cannotWrite(path, std::strerror(errno));
    ::close(fd);

    try {
        write(temporary);
    } catch (...) {
        removeQuietly(temporary);
        throw;
    }
    fs::rename(temporary, path, error);
    if (error) {
        removeQuietly(temporary);
        cannotWrite(path, error.message());
    }
}

} // namespace volclip::io
