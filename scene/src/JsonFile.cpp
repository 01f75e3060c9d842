#include "volclip/scene/JsonFile.h"

#include "volclip/core/Error.h"
#include "volclip/io/AtomicFile.h"

#include <fstream>

namespace volclip::scene {

std::string dumpJson(const nlohmann::json& json, int indent)
{
    return json.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& json)
{
    io::writeAtomically(path, [&](const std::filesystem::path& temporary) {
        std::ofstream out(temporary);
        out << dumpJson(json, 2) << '\n';
        if (!out) throw Error(path.string() + ": cannot write");
    });
}

} // namespace volclip::scene
