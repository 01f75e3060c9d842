#pragma once

#include <filesystem>
#include <string>

namespace volclip::test {

/// Folder of the real data of Debian's mricron-data package.
inline const std::filesystem::path kMricronTemplates = "/usr/share/mricron/templates";

/// Path of a mricron-data file, or empty when the package is not installed.
std::filesystem::path mricronFile(const std::string& name);

/// A fresh, empty folder under the build tree for one test's files.
std::filesystem::path scratchDir(const std::string& testName);

} // namespace volclip::test

/// Skip the current test when a mricron-data file is missing (the package is installed by the
/// set-up, so CI runs these; a skip says why).
#define VOLCLIP_REQUIRE_MRICRON(var, name)                                                         \
    const auto var = ::volclip::test::mricronFile(name);                                           \
    if (var.empty()) GTEST_SKIP() << "mricron-data not installed: " << (name)
