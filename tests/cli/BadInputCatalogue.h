#pragma once

// The bad-input catalogue's fixture (docs/robustness.md): a scratch folder with a small head,
// files to build hostile inputs from, and the checks every refusal must pass through the real
// binary: exit code 2, one line on stderr naming the file and the problem, no signal, no run
// over 10 s, peak memory under 2 GB, nothing written and the inputs unchanged.

#include "CliRun.h"
#include "TestData.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

namespace volclip::test::catalogue {

namespace fs = std::filesystem;

/// What a refusal may cost: a header is judged before anything it claims is allocated.
inline constexpr double kMaxRefusalSeconds = 10.0;
inline constexpr long long kMaxRefusalRssBytes = 2000LL * 1000 * 1000;

/// The names in a folder.
inline std::set<std::string> filesIn(const fs::path& folder)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
}

/// Each entry of a folder (recursively, symlinks not followed) with its type, size and a hash of
/// its content (of files up to 64 MB; larger ones, sparse test files, by size and time), so that
/// a run that changes, adds or removes anything shows.
using FolderState = std::map<std::string, std::tuple<int, std::uintmax_t, std::size_t>>;
inline FolderState folderState(const fs::path& folder)
{
    FolderState state;
    std::error_code error;
    for (fs::recursive_directory_iterator it(folder, error), end; !error && it != end;
         it.increment(error)) {
        const fs::file_status status = it->symlink_status(error);
        std::uintmax_t size = 0;
        std::size_t hash = 0;
        if (status.type() == fs::file_type::regular) {
            size = fs::file_size(it->path(), error);
            if (size <= (64u << 20)) {
                std::ifstream in(it->path(), std::ios::binary);
                std::stringstream bytes;
                bytes << in.rdbuf();
                hash = std::hash<std::string>{}(bytes.str());
            } else {
                hash =
                    std::size_t(fs::last_write_time(it->path(), error).time_since_epoch().count());
            }
        }
        state[fs::relative(it->path(), folder).string()] = {int(status.type()), size, hash};
    }
    return state;
}

/// The checks of a refused run: exit code 2, no signal, in time and memory, and exactly one line
/// on stderr naming `file` and `problem`.
inline void expectOneLineRefusal(const CliRun& run, const std::string& file,
                                 const std::string& problem)
{
    EXPECT_EQ(run.signal, 0) << "killed by signal " << run.signal << ": " << run.err;
    EXPECT_FALSE(run.timedOut) << run.err;
    EXPECT_LT(run.seconds, kMaxRefusalSeconds) << run.err;
    EXPECT_LT(run.peakRssBytes, kMaxRefusalRssBytes) << run.err;
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_NE(run.err.find(file), std::string::npos) << run.err;
    EXPECT_NE(run.err.find(problem), std::string::npos) << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(run.err.rfind("volclip: ", 0), 0u) << run.err;
}

inline void put16(std::vector<char>& h, std::size_t at, std::int16_t v)
{
    std::memcpy(&h[at], &v, 2);
}
inline void putFloat(std::vector<char>& h, std::size_t at, float v)
{
    std::memcpy(&h[at], &v, 4);
}

/// A single-file NIfTI-1 (little endian, pixdim geometry) of `dims` (up to 4) voxels of
/// `datatype`, then `data` (which may be shorter or longer than the header says).
inline void writeNifti(const fs::path& path, std::vector<int> dims, std::int16_t datatype,
                       std::int16_t bitpix, const std::vector<char>& data,
                       std::vector<float> spacing = {1, 1, 1})
{
    std::vector<char> h(352, 0);
    const std::int32_t size = 348;
    std::memcpy(&h[0], &size, 4);
    put16(h, 40, std::int16_t(dims.size()));
    for (std::size_t i = 0; i < 7; ++i)
        put16(h, 42 + 2 * i, std::int16_t(i < dims.size() ? dims[i] : 1));
    put16(h, 70, datatype);
    put16(h, 72, bitpix);
    putFloat(h, 76, 1.0f);
    for (std::size_t i = 0; i < 3; ++i) putFloat(h, 80 + 4 * i, spacing[i]);
    putFloat(h, 108, 352.0f);
    putFloat(h, 112, 1.0f);
    std::memcpy(&h[344], "n+1\0", 4);
    std::ofstream out(path, std::ios::binary);
    out.write(h.data(), long(h.size()));
    out.write(data.data(), long(data.size()));
}

template <typename T>
inline std::vector<char> bytesOf(const std::vector<T>& values)
{
    std::vector<char> bytes(values.size() * sizeof(T));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
}

/// A 16^3 int16 head-like blob: 0 outside a ball, 800 inside.
inline std::vector<char> ball(int n = 16, int frames = 1)
{
    std::vector<std::int16_t> values;
    for (int f = 0; f < frames; ++f)
        for (int z = 0; z < n; ++z)
            for (int y = 0; y < n; ++y)
                for (int x = 0; x < n; ++x) {
                    const double r = std::hypot(x - n / 2.0, y - n / 2.0, z - n / 2.0);
                    values.push_back(std::int16_t(r < n / 3.0 ? 800 + 50 * f : 0));
                }
    return bytesOf(values);
}

/// The catalogue's fixture: a scratch folder per test with head.nii, a 16^3 int16 ball.
class BadInputCatalogueTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = scratchDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
        writeNifti(dir_ / "head.nii", {16, 16, 16}, 4, 16, ball());
    }

    /// Exit code 2, one line on stderr naming `file` and `problem`, and no file added to the
    /// folder (no output, no temporary left behind); inputs unchanged; no signal, within
    /// kMaxRefusalSeconds and kMaxRefusalRssBytes (what a refusal may cost: the header is
    /// checked before anything is allocated).
    void expectRefused(const std::string& arguments, const std::string& file,
                       const std::string& problem, const std::string& prefix = "")
    {
        SCOPED_TRACE(arguments);
        const FolderState before = folderState(dir_);
        const CliRun run = runVolclip(dir_, arguments, prefix, 2 * kMaxRefusalSeconds);
        expectOneLineRefusal(run, file, problem);
        EXPECT_EQ(folderState(dir_), before) << "a file was written, removed or changed";
    }

    /// Exit code 0, a warning naming `file` and `problem`, and the picture written.
    void expectShownWithWarning(const std::string& arguments, const std::string& file,
                                const std::string& problem)
    {
        SCOPED_TRACE(arguments);
        fs::remove(dir_ / "out.png");
        const CliRun run = runVolclip(dir_, arguments + " --output out.png");
        EXPECT_EQ(run.exitCode, 0) << run.err;
        EXPECT_NE(run.err.find("warning: " + file), std::string::npos) << run.err;
        EXPECT_NE(run.err.find(problem), std::string::npos) << run.err;
        EXPECT_TRUE(fs::exists(dir_ / "out.png"));
        fs::remove(dir_ / "out.png");
    }

    fs::path dir_;
};

} // namespace volclip::test::catalogue
