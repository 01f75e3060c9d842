// Hostile input through the real binary: files that decode to gigabytes, headers that name data
// outside their folder, messages that would run over several lines, and the smaller cases of the
// hostile-input trial (docs/robustness.md). The files are made at test time from mricron-data's
// with small edits (tests/support/make_hostile_inputs.py); every refusal is one line naming the
// file, exit code 2, no signal, under 10 s and 2 GB, nothing written, inputs unchanged.

#include "BadInputCatalogue.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

using namespace volclip::test::catalogue;
using volclip::test::CliRun;
using volclip::test::runVolclip;

namespace {

/// A shell word for `text`: single quotes, which keep newlines and control bytes as they are.
std::string quoted(const std::string& text)
{
    std::string word = "'";
    for (const char c : text) word += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return word + "'";
}

/// An 8^3 uint8 NIfTI with sform_code 1 and an infinite sform row, 2 mm voxels, and `voxels`
/// bytes of data (512 is all of them; fewer: truncated).
void writeInfiniteSform(const fs::path& path, std::size_t voxels)
{
    writeNifti(path, {8, 8, 8}, 2, 8, std::vector<char>(voxels, 1), {2.0f, 2.0f, 2.0f});
    std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
    const std::int16_t sformCode = 1;
    file.seekp(254);
    file.write(reinterpret_cast<const char*>(&sformCode), 2);
    const float row[4] = {std::numeric_limits<float>::infinity(), 0.0f, 0.0f, 0.0f};
    file.seekp(280);
    file.write(reinterpret_cast<const char*>(row), sizeof row);
}

class HostileInputTest : public BadInputCatalogueTest {
protected:
    /// The cases make_hostile_inputs.py wrote into the scratch folder.
    nlohmann::json makeInputs()
    {
        const fs::path templates = volclip::test::mricronFile("ch2.nii.gz").parent_path();
        const std::string command = "/usr/bin/python3 " VOLCLIP_HOSTILE_INPUTS " " +
                                    quoted(dir_.string()) + " " + quoted(templates.string());
        EXPECT_EQ(std::system(command.c_str()), 0) << command;
        std::ifstream in(dir_ / "cases.json");
        return nlohmann::json::parse(in);
    }
};

} // namespace

TEST_F(HostileInputTest, EveryCaseIsRefusedOnOneLineAsVolumeAndAsLabels)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const nlohmann::json cases = makeInputs();
    ASSERT_GE(cases.size(), 12u);
    for (const auto& entry : cases) {
        const std::string file = entry["file"], shown = entry["shown"], problem = entry["problem"];
        SCOPED_TRACE(entry["name"].get<std::string>());
        expectRefused("info " + quoted(file), shown, problem);
        for (const std::string kind : entry["kinds"]) {
            const std::string flag = kind == "volume" ? "--volume " : "--labels ";
            expectRefused("render " + flag + quoted(file) + " --size 32x32 --output out.png", shown,
                          problem);
        }
    }
}

TEST_F(HostileInputTest, DataOutsideTheFolderIsNeverOpenedNorDescribed)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    makeInputs();
    // outside/data.raw is a FIFO: an open() of it blocks until a writer comes, so a run that
    // ends in time did not open it. Nothing of it may reach the message either.
    ASSERT_EQ(fs::status(dir_ / "outside" / "data.raw").type(), fs::file_type::fifo);
    for (const std::string header :
         {"inside/absolute.nhdr", "inside/dotdot.nhdr", "inside/symlink.nhdr",
          "inside/absolute.mhd", "inside/dotdot.mhd", "inside/symlink.mhd", "inside/analyze.hdr"}) {
        SCOPED_TRACE(header);
        const CliRun run = runVolclip(dir_, "info " + header, "", 20.0);
        expectOneLineRefusal(run, header, "lies outside the header's folder");
        for (const char* leak : {"truncated", "bytes", "fifo", "not a regular file", "exist"})
            EXPECT_EQ(run.err.find(leak), std::string::npos) << leak << ": " << run.err;
    }

    // A dangling link out of the folder is refused the same way: whether the outside file
    // exists tells nothing.
    fs::create_symlink("../outside/none.raw", dir_ / "inside" / "dangling.raw");
    std::ofstream(dir_ / "inside" / "dangling.nhdr")
        << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n"
           "data file: dangling.raw\n";
    expectOneLineRefusal(runVolclip(dir_, "info inside/dangling.nhdr", "", 20.0),
                         "inside/dangling.nhdr", "lies outside the header's folder");
    // The label table beside a label map, a link to the FIFO: refused without opening it.
    writeNifti(dir_ / "inside" / "lab.nii", {8, 8, 8}, 2, 8, std::vector<char>(512, 3));
    fs::create_symlink("../outside/data.raw", dir_ / "inside" / "lab.nii.txt");
    expectOneLineRefusal(runVolclip(dir_, "info inside/lab.nii", "", 20.0), "inside/lab.nii",
                         "label table 'lab.nii.txt' lies outside the label map's folder");
    // A DICOMDIR that links out of its folder is not followed: the folder reads as one without
    // a DICOMDIR, whatever the link leads to (the FIFO, or nothing).
    fs::create_directories(dir_ / "inside" / "cd" / "a");
    fs::create_directories(dir_ / "inside" / "cd" / "b");
    fs::create_symlink("../../../outside/data.raw", dir_ / "inside" / "cd" / "a" / "DICOMDIR");
    fs::create_symlink("../../../outside/none", dir_ / "inside" / "cd" / "b" / "DICOMDIR");
    fs::create_directories(dir_ / "inside" / "cd" / "c");
    std::ofstream(dir_ / "outside" / "plain.txt") << "not a DICOMDIR\n";
    fs::create_symlink("../../../outside/plain.txt", dir_ / "inside" / "cd" / "c" / "DICOMDIR");
    const CliRun toFifo = runVolclip(dir_, "info inside/cd/a", "", 20.0);
    const CliRun toNothing = runVolclip(dir_, "info inside/cd/b", "", 20.0);
    const CliRun toFile = runVolclip(dir_, "info inside/cd/c", "", 20.0);
    expectOneLineRefusal(toFifo, "inside/cd/a", "a directory without DICOM files");
    const auto problem = [](const std::string& err) { return err.substr(err.find("/cd/") + 5); };
    EXPECT_EQ(problem(toFifo.err), problem(toNothing.err));
    EXPECT_EQ(problem(toFile.err), problem(toNothing.err));

    // Allowed, the same headers read a regular file outside as their data.
    fs::remove(dir_ / "outside" / "data.raw");
    {
        std::ofstream data(dir_ / "outside" / "data.raw", std::ios::binary);
        const std::string voxels(512, char(100));
        data.write(voxels.data(), std::streamsize(voxels.size()));
    }
    for (const std::string header :
         {"inside/dotdot.nhdr", "inside/symlink.mhd", "inside/analyze.hdr"}) {
        SCOPED_TRACE(header);
        const CliRun refused = runVolclip(dir_, "info " + header);
        EXPECT_EQ(refused.exitCode, 2) << refused.err;
        const CliRun allowed = runVolclip(dir_, "info --allow-outside-data --json " + header);
        EXPECT_EQ(allowed.exitCode, 0) << allowed.err;
        const nlohmann::json info = nlohmann::json::parse(allowed.out);
        EXPECT_EQ(info["range"][0], 100.0);
        EXPECT_EQ(info["range"][1], 100.0);
    }
    // Inside the folder, through a symlink too, data is read as always.
    fs::copy_file(dir_ / "outside" / "data.raw", dir_ / "inside" / "own.raw");
    fs::create_symlink("own.raw", dir_ / "inside" / "own-link.raw");
    std::ofstream(dir_ / "inside" / "own.nhdr")
        << "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n"
           "data file: own-link.raw\n";
    const CliRun own = runVolclip(dir_, "info inside/own.nhdr");
    EXPECT_EQ(own.exitCode, 0) << own.err;
}

TEST_F(HostileInputTest, TheDecodedSizeLimitIsRaisedByFlagOrVariableAndSaysHow)
{
    // head.nii: 16^3 int16, 8 KiB decoded.
    expectRefused("info --max-memory 4K head.nii", "head.nii",
                  "needs 8.0 KiB decoded, more than the limit of 4.0 KiB (raise it with "
                  "--max-memory 8K");
    expectRefused("render --volume head.nii --output out.png", "head.nii",
                  "more than the limit of 4.0 KiB", "VOLCLIP_MAX_MEMORY=4K");
    const CliRun raised =
        runVolclip(dir_, "info --max-memory 8K head.nii", "VOLCLIP_MAX_MEMORY=4K");
    EXPECT_EQ(raised.exitCode, 0) << raised.err;
    expectRefused("info --max-memory 2Q head.nii", "--max-memory", "'2Q' is not a memory size");
    expectRefused("info head.nii", "VOLCLIP_MAX_MEMORY", "'lots' is not a memory size",
                  "VOLCLIP_MAX_MEMORY=lots");
}

TEST_F(HostileInputTest, AVolumeTheGpuCannotHoldIsDownsampledOrRefusedNeverAnInternalError)
{
    // VOLCLIP_GPU_MEMORY stands for the memory the driver reports free. 8 KiB of texture with
    // 2 KiB free: downsampled by 2 (1 KiB), with a warning; with 10 bytes free not even by 8.
    fs::remove(dir_ / "out.png");
    const CliRun shown = runVolclip(dir_, "render --volume head.nii --size 32x32 --output out.png",
                                    "VOLCLIP_GPU_MEMORY=2K");
    EXPECT_EQ(shown.exitCode, 0) << shown.err;
    EXPECT_NE(shown.err.find("warning: the GPU cannot hold the volume's 16x16x16 voxels"),
              std::string::npos)
        << shown.err;
    EXPECT_NE(shown.err.find("downsampled by 2 to 8x8x8"), std::string::npos) << shown.err;
    EXPECT_TRUE(fs::exists(dir_ / "out.png"));
    fs::remove(dir_ / "out.png");
    expectRefused("render --volume head.nii --size 32x32 --output out.png", "16x16x16",
                  "even downsampled by 8", "VOLCLIP_GPU_MEMORY=10");
}

TEST_F(HostileInputTest, MessagesStayOneLineAndWarningsNeverPrecedeAnError)
{
    // A newline in a preset's key and in a string value.
    std::ofstream(dir_ / "key.json") << "{\"volclip_preset\": 1, \"came\\nra\": {}}";
    expectRefused("render --preset key.json --output out.png", "key.json", "came\\nra");
    std::ofstream(dir_ / "value.json")
        << "{\"volclip_preset\": 1, \"volume\": \"no\\nsuch\\u0001.nii\"}";
    expectRefused("render --preset value.json --output out.png", "no\\nsuch\\x01.nii", "not found");
    // A message past 300 characters is cut.
    const std::string longName(600, 'n');
    const CliRun cut = runVolclip(dir_, "info " + longName + ".nii");
    EXPECT_EQ(cut.exitCode, 2);
    EXPECT_LE(cut.err.size(), std::string("volclip: ").size() + 300 + 3 + 1) << cut.err;
    EXPECT_NE(cut.err.find("...\n"), std::string::npos) << cut.err;
    // Bounds read as numbers.
    expectRefused("render --frame -1 --output out.png", "--frame", "must be 0 or more (got -1)");
    // A 4D volume warns that it shows frame 0; the label map that does not exist ends the
    // command, and its error is the only line.
    writeNifti(dir_ / "series.nii", {16, 16, 16, 3}, 4, 16, ball(16, 3));
    expectRefused("render --volume series.nii --labels missing.nii --output out.png", "missing.nii",
                  "no such file");
}

TEST_F(HostileInputTest, NonFiniteIntensitiesAndTransforms)
{
    // Some NaN voxels: info gives the range of the finite ones and counts the others.
    std::vector<float> values(512, 5.0f);
    values[7] = std::numeric_limits<float>::quiet_NaN();
    values[9] = 9.0f;
    writeNifti(dir_ / "some-nan.nii", {8, 8, 8}, 16, 32, bytesOf(values));
    const CliRun some = runVolclip(dir_, "info --json some-nan.nii");
    ASSERT_EQ(some.exitCode, 0) << some.err;
    const nlohmann::json info = nlohmann::json::parse(some.out);
    EXPECT_EQ(info["range"][0], 5.0);
    EXPECT_EQ(info["range"][1], 9.0);
    EXPECT_EQ(info["non_finite"], 1);

    // sform_code 1 with an infinite row: the pixdim geometry, with a warning naming the file.
    writeInfiniteSform(dir_ / "inf-sform.nii", 512);
    const CliRun inf = runVolclip(dir_, "info --json inf-sform.nii");
    ASSERT_EQ(inf.exitCode, 0) << inf.err;
    EXPECT_EQ(nlohmann::json::parse(inf.out)["geometry_source"], "pixdim");
    EXPECT_NE(inf.err.find("warning: inf-sform.nii: the header's sform (sform_code 1) is not "
                           "finite or not invertible; using the voxel sizes (pixdim) instead"),
              std::string::npos)
        << inf.err;
    EXPECT_EQ(std::count(inf.err.begin(), inf.err.end(), '\n'), 1) << inf.err;
}
