#include "TestData.h"

#include <fstream>

#include <cstdlib>

namespace volclip::test {

std::filesystem::path mricronFile(const std::string& name)
{
    auto path = kMricronTemplates / name;
    return std::filesystem::exists(path) ? path : std::filesystem::path{};
}

bool haveNibabel()
{
    return std::system("/usr/bin/python3 -c 'import nibabel, numpy' 2>/dev/null") == 0;
}

bool runPython(const std::filesystem::path& dir, const std::string& script)
{
    const std::filesystem::path file = dir / "script.py";
    std::ofstream(file) << script;
    const bool ok = std::system(("/usr/bin/python3 '" + file.string() + "'").c_str()) == 0;
    std::filesystem::remove(file);
    return ok;
}

std::filesystem::path scratchDir(const std::string& testName)
{
    auto dir = std::filesystem::path(VOLCLIP_TEST_OUTPUT_DIR) / "scratch" / testName;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

bool prerequisitesRequired()
{
    const char* value = std::getenv("VOLCLIP_TEST_REQUIRE_ALL");
    return value != nullptr && *value != '\0' && std::string(value) != "0";
}

} // namespace volclip::test
