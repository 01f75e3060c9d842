#include "TestData.h"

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

} // namespace volclip::test
