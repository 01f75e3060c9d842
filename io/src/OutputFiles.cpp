#include "volclip/io/OutputFiles.h"

#include "volclip/core/Error.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

namespace volclip::io {

void checkOutputPath(const std::filesystem::path& path, const std::vector<std::string>& extensions,
                     const std::string& flag)
{
    bool known = false;
    std::string list;
    for (const std::string& extension : extensions) {
        const std::string name = path.filename().string();
        known = known ||
                (name.size() > extension.size() &&
                 name.compare(name.size() - extension.size(), extension.size(), extension) == 0);
        list += (list.empty() ? "" : ", ") + extension;
    }
    if (!known) throw Error(flag + " " + path.string() + ": must end in " + list);
    const auto folder =
        path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
    std::error_code error;
    const auto status = std::filesystem::status(folder, error);
    if (status.type() == std::filesystem::file_type::not_found)
        throw Error(flag + " " + path.string() + ": folder " + folder.string() + " does not exist");
    if (error)
        throw Error(flag + " " + path.string() + ": folder " + folder.string() + ": " +
                    error.message());
    if (status.type() != std::filesystem::file_type::directory)
        throw Error(flag + " " + path.string() + ": " + folder.string() + " is not a folder");
}

void checkWritableOutput(const std::filesystem::path& path,
                         const std::vector<std::string>& extensions, const std::string& flag)
{
    checkOutputPath(path, extensions, flag);
    std::error_code error;
    if (std::filesystem::is_directory(path, error))
        throw Error(flag + " " + path.string() + ": is a folder");
    const std::filesystem::path probe =
        (path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path()) /
        (".volclip-write-check-" + std::to_string(::getpid()));
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
    if (fd < 0)
        throw Error(flag + " " + path.string() + ": cannot write there: " + std::strerror(errno));
    ::close(fd);
    std::filesystem::remove(probe, error);
}

void refuseOverwritingInputs(const std::vector<std::filesystem::path>& outputs,
                             const std::vector<CommandInput>& inputs)
{
    for (const std::filesystem::path& output : outputs)
        for (const CommandInput& input : inputs) {
            if (input.path.empty()) continue;
            std::error_code error;
            // false with an error when either does not exist: nothing to overwrite then.
            if (std::filesystem::equivalent(output, input.path, error) && !error)
                throw Error(output.string() + " is an input of this command (" + input.flag + " " +
                            input.path.string() + "); choose another --output");
        }
}

std::filesystem::path nextFreePath(const std::string& stem, const std::string& extension)
{
    for (int n = 1;; ++n) {
        std::filesystem::path path = stem + std::to_string(n) + extension;
        std::error_code error;
        if (!std::filesystem::exists(std::filesystem::symlink_status(path, error))) return path;
    }
}

} // namespace volclip::io
