#include "FuzzInput.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::fuzz {

namespace {

fs::path scratchParent()
{
    std::error_code error;
    if (fs::is_directory("/dev/shm", error) && access("/dev/shm", W_OK) == 0) return "/dev/shm";
    const fs::path temporary = fs::temp_directory_path(error);
    return error ? fs::path("/tmp") : temporary;
}

class ScratchFolder {
public:
    ScratchFolder() : path_(scratchParent() / ("volclip-fuzz-" + std::to_string(getpid())))
    {
        std::error_code error;
        fs::remove_all(path_, error);
        fs::create_directories(path_, error);
        if (error) {
            std::fprintf(stderr, "fuzz: cannot make %s: %s\n", path_.c_str(),
                         error.message().c_str());
            std::abort();
        }
    }
    ~ScratchFolder()
    {
        std::error_code error;
        fs::remove_all(path_, error);
    }
    ScratchFolder(const ScratchFolder&) = delete;
    ScratchFolder& operator=(const ScratchFolder&) = delete;

    const fs::path& path() const { return path_; }

private:
    fs::path path_;
};

} // namespace

const fs::path& scratchFolder()
{
    static const ScratchFolder folder;
    return folder.path();
}

void refused(const std::exception& error)
{
    static const bool verbose = std::getenv("VOLCLIP_FUZZ_VERBOSE") != nullptr;
    if (verbose) std::fprintf(stderr, "fuzz: refused: %s\n", error.what());
}

fs::path writeScratchFile(std::string_view name, std::span<const std::uint8_t> bytes)
{
    fs::path path = scratchFolder() / name;
    std::FILE* file = std::fopen(path.c_str(), "wb");
    // A harness that cannot write its input tests nothing: stop loudly rather than pass.
    if (!file ||
        (!bytes.empty() && std::fwrite(bytes.data(), 1, bytes.size(), file) != bytes.size())) {
        std::fprintf(stderr, "fuzz: cannot write %s\n", path.c_str());
        std::abort();
    }
    std::fclose(file);
    return path;
}

ChosenInput splitVariant(const std::uint8_t* data, std::size_t size, std::size_t variants)
{
    if (size == 0) return {};
    return {std::span<const std::uint8_t>(data, size - 1), std::size_t(data[size - 1]) % variants};
}

} // namespace volclip::fuzz
