#include "OutputFiles.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/io/Error.h"

#include <fstream>

namespace volclip::app {

void checkOutputPath(const std::filesystem::path& path, const std::vector<std::string>& extensions,
                     const std::string& flag)
{
    bool known = false;
    std::string list;
    for (const std::string& extension : extensions) {
        const std::string name = path.filename().string();
        known = known || (name.size() > extension.size() &&
                          name.compare(name.size() - extension.size(), extension.size(), extension) == 0);
        list += (list.empty() ? "" : ", ") + extension;
    }
    if (!known) throw Error(flag + " " + path.string() + ": must end in " + list);
    const auto folder = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
    if (!std::filesystem::exists(folder))
        throw Error(flag + " " + path.string() + ": folder " + folder.string() + " does not exist");
    if (!std::filesystem::is_directory(folder))
        throw Error(flag + " " + path.string() + ": " + folder.string() + " is not a folder");
}

void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json)
{
    io::writeAtomically(path, [&](const std::filesystem::path& temporary) {
        std::ofstream out(temporary);
        out << json.dump(2) << '\n';
        if (!out) throw Error(path.string() + ": cannot write");
    });
}

std::filesystem::path nextFreePath(const std::string& stem, const std::string& extension)
{
    for (int n = 1;; ++n) {
        std::filesystem::path path = stem + std::to_string(n) + extension;
        if (!std::filesystem::exists(path)) return path;
    }
}

} // namespace volclip::app
