#include "TestData.h"

#include <cstdlib>

namespace volclip::test {

std::filesystem::path mricronFile(const std::string& name)
{
    auto path = kMricronTemplates / name;
    return std::filesystem::exists(path) ? path : std::filesystem::path{};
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
