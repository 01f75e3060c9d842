#include "volclip/io/Folders.h"

#include <cstdlib>
#include <sstream>
#include <string>
#include <system_error>

namespace volclip::io {

namespace fs = std::filesystem;

std::vector<fs::path> dataFolders()
{
    std::vector<fs::path> folders;
    if (const char* env = std::getenv("VOLCLIP_DATA")) {
        std::stringstream list(env);
        for (std::string folder; std::getline(list, folder, ':');)
            if (!folder.empty()) folders.emplace_back(folder);
    }
    folders.emplace_back("/usr/share/mricron/templates");
    return folders;
}

std::vector<fs::path> presetFolders()
{
    std::vector<fs::path> candidates;
    if (const char* env = std::getenv("VOLCLIP_PRESETS")) candidates.emplace_back(env);
    std::error_code error;
    const fs::path exe = fs::read_symlink("/proc/self/exe", error);
    if (!error) candidates.push_back(exe.parent_path() / "../share/volclip/presets");
#ifdef VOLCLIP_SOURCE_PRESETS
    candidates.emplace_back(VOLCLIP_SOURCE_PRESETS);
#endif
    std::vector<fs::path> folders;
    for (const fs::path& folder : candidates)
        if (fs::is_directory(folder, error)) folders.push_back(folder.lexically_normal());
    return folders;
}

} // namespace volclip::io
