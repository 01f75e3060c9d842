#pragma once

// DICOM trees as they come off a scanner or a CD, written by tests/support/make_dicom_tree.py
// with Debian's pydicom (python3-pydicom), which /usr/bin/python3 imports.

#include "TestData.h"

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <sys/wait.h>

#ifndef VOLCLIP_MAKE_DICOM_TREE
#error "VOLCLIP_MAKE_DICOM_TREE (the path of tests/support/make_dicom_tree.py) must be defined"
#endif

namespace volclip::test {

/// Whether /usr/bin/python3 has pydicom's FileSet, which the script needs.
inline bool pydicomFileSetAvailable()
{
    static const bool available =
        std::system("/usr/bin/python3 -c 'import pydicom.fileset' >/dev/null 2>&1") == 0;
    return available;
}

/// What one run of the script did: its exit status and its standard output.
struct ScriptRun {
    int exitCode = -1;
    std::string out;
};

/// make_dicom_tree.py `folder` `options` ("", "--no-dicomdir", "--missing", "--bench N").
inline ScriptRun makeDicomTree(const std::filesystem::path& folder, const std::string& options = "")
{
    const std::string command = "/usr/bin/python3 '" VOLCLIP_MAKE_DICOM_TREE "' '" +
                                folder.string() + "' " + options + " 2>&1";
    ScriptRun run;
    std::FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) return run;
    std::array<char, 4096> buffer;
    for (std::size_t n; (n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
        run.out.append(buffer.data(), n);
    const int status = ::pclose(pipe);
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return run;
}

/// The ReferencedFileID of the tree's first image, as the script's DICOMDIR names it.
inline const std::string kFirstImageId = "PT000000\\ST000000\\SE000000\\IM000000";

/// `dicomdir` with the ReferencedFileID `from` made `to`, padded with spaces to the same length
/// (the element's length stays); false when `from` is not in it or `to` is longer.
inline bool replaceReferencedFileId(const std::filesystem::path& dicomdir, const std::string& from,
                                    const std::string& to)
{
    std::ifstream in(dicomdir, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::size_t at = bytes.find(from);
    if (at == std::string::npos || to.size() > from.size()) return false;
    std::string replacement = to;
    replacement.resize(from.size(), ' ');
    bytes.replace(at, from.size(), replacement);
    std::ofstream(dicomdir, std::ios::binary | std::ios::trunc) << bytes;
    return true;
}

} // namespace volclip::test

/// End the test (skip, or fail under VOLCLIP_TEST_REQUIRE_ALL) when pydicom is missing.
#define VOLCLIP_REQUIRE_PYDICOM_FILESET()                                                          \
    VOLCLIP_REQUIRE(::volclip::test::pydicomFileSetAvailable(),                                    \
                    "/usr/bin/python3 with pydicom.fileset (Debian package python3-pydicom)")
