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

/// Whether a missing prerequisite (a data package, a program) fails a test instead of skipping
/// it: when VOLCLIP_TEST_REQUIRE_ALL is set to anything but 0, as CI (.ci/run) sets it, since
/// its set-up installs every package the tests use.
bool prerequisitesRequired();

/// Whether /usr/bin/python3 has nibabel and numpy: the independent reader and writer of NIfTI,
/// MGH, FreeSurfer surfaces and GIfTI that tests compare with.
bool haveNibabel();

/// Run `script` with /usr/bin/python3 (written to a file in `dir`, removed afterwards); false
/// when it fails.
bool runPython(const std::filesystem::path& dir, const std::string& script);

} // namespace volclip::test

/// End the current test when `condition` does not hold: a failure under
/// VOLCLIP_TEST_REQUIRE_ALL (CI), else a skip; either way the message says what is missing.
#define VOLCLIP_REQUIRE(condition, what)                                                           \
    if (condition) {                                                                               \
    } else if (::volclip::test::prerequisitesRequired())                                           \
        GTEST_FAIL() << "missing prerequisite (VOLCLIP_TEST_REQUIRE_ALL is set): " << what;        \
    else                                                                                           \
        GTEST_SKIP() << "missing prerequisite: " << what

/// Require a file that a Debian package installs, naming both when it is missing.
#define VOLCLIP_REQUIRE_FILE(path, package)                                                        \
    VOLCLIP_REQUIRE(::std::filesystem::exists(path),                                               \
                    (path) << " not found (Debian package " << (package) << ")")

/// Require nibabel and numpy for /usr/bin/python3.
#define VOLCLIP_REQUIRE_NIBABEL()                                                                  \
    VOLCLIP_REQUIRE(::volclip::test::haveNibabel(),                                                \
                    "nibabel and numpy for /usr/bin/python3 (Debian packages python3-nibabel, "    \
                    "python3-numpy)")

/// Require a mricron-data file; `var` is its path.
#define VOLCLIP_REQUIRE_MRICRON(var, name)                                                         \
    const auto var = ::volclip::test::mricronFile(name);                                           \
    VOLCLIP_REQUIRE(!var.empty(), ::volclip::test::kMricronTemplates / (name)                      \
                                      << " not found (Debian package mricron-data)")
