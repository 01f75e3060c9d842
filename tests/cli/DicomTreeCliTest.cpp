// `volclip info` and `bench --dicom-scan` on DICOM trees as they come off a scanner or a CD
// (tests/support/make_dicom_tree.py; its docstring lists the series).

#include "CliRun.h"
#include "DicomTree.h"
#include "TestData.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <algorithm>
#include <fstream>

namespace fs = std::filesystem;
namespace test = volclip::test;
using test::CliRun;
using test::runVolclip;

namespace {

bool contains(const std::string& text, const std::string& part)
{
    return text.find(part) != std::string::npos;
}

/// One line on stderr naming `mention`, exit code 2, nothing on stdout.
void expectOneLineError(const CliRun& run, const std::string& mention, const std::string& more)
{
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_TRUE(contains(run.err, mention)) << "stderr: " << run.err;
    EXPECT_TRUE(contains(run.err, more)) << "stderr: " << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(run.out, "");
}

/// `tree` (relative to `dir`) written by the script with `options`; false when it failed.
bool writeTree(const fs::path& dir, const std::string& tree, const std::string& options = "")
{
    const test::ScriptRun run = test::makeDicomTree(dir / tree, options);
    EXPECT_EQ(run.exitCode, 0) << run.out;
    return run.exitCode == 0;
}

} // namespace

TEST(CliTest, InfoPrintsADicomTreeIndentedByPatientAndStudy)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree");
    ASSERT_TRUE(writeTree(dir, "cd"));
    const CliRun run = runVolclip(dir, "info cd");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const std::string& out = run.out;
    EXPECT_TRUE(
        contains(out, "cd\n  format      DICOM, 5 series (pick one with --series N or UID)\n"))
        << out;
    // Each heading, and each series under it, in the script's order.
    const std::vector<std::string> lines = {
        "\n  Patient DOE^JANE (ID 12345)\n",
        "\n    Study 2024-03-01 \"Brain MRI\" (2 series)\n",
        "\n      1: MR \"localizer\" 3 slices, 32x32, 2024-03-01, UID ",
        " - not one volume: localizer (slices in 3 orientations)\n",
        "\n      2: MR \"T1 axial\" 6 slices, 16x16, 2024-03-01, UID ",
        "\n    Study 2024-04-15 \"Follow-up\" (1 series)\n",
        "\n      3: MR \"T2 axial\" 5 slices, 24x20, 2024-04-15, UID ",
        "\n  Patient ROE^RICHARD (ID 67890)\n",
        "\n    Study 2023-01-10 \"Knee\" (2 series)\n",
        "\n      4: MR \"PD sag\" 4 slices, 32x32, 2023-01-10, UID ",
        "\n      5: MR \"PD cor\" 7 slices, 20x24, 2023-01-10, UID ",
    };
    std::size_t at = 0;
    for (const std::string& line : lines) {
        const std::size_t found = out.find(line, at);
        ASSERT_NE(found, std::string::npos) << "'" << line << "' after byte " << at << " of\n"
                                            << out;
        at = found + 1;
    }
    EXPECT_EQ(std::count(out.begin(), out.end(), '\n'), 12) << out;

    const auto json = nlohmann::json::parse(runVolclip(dir, "info --json cd").out);
    ASSERT_EQ(json["series"].size(), 5u);
    const auto& localizer = json["series"][0];
    EXPECT_EQ(localizer["not_volume"], "localizer (slices in 3 orientations)");
    EXPECT_EQ(localizer["patient_name"], "DOE^JANE");
    const auto& cor = json["series"][4];
    EXPECT_EQ(cor["description"], "PD cor");
    EXPECT_EQ(cor["patient_id"], "67890");
    EXPECT_EQ(cor["study_description"], "Knee");
    EXPECT_EQ(cor["study_date"], "20230110");
    EXPECT_EQ(cor["series_number"], -1);
    EXPECT_EQ(cor["columns"], 20);
    EXPECT_EQ(cor["rows"], 24);
    EXPECT_EQ(cor["not_volume"], "");
    // As the path given names it: relative to where volclip ran.
    EXPECT_TRUE(fs::is_regular_file(dir / cor["middle_file"].get<std::string>())) << cor;
}

TEST(CliTest, SeriesNIsNumberedOverTheWholeTreeWithAndWithoutDicomdir)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree-series");
    ASSERT_TRUE(writeTree(dir, "cd"));
    ASSERT_TRUE(writeTree(dir, "nested", "--no-dicomdir"));
    for (const std::string tree : {"cd", "nested"}) {
        SCOPED_TRACE(tree);
        // Series 3 is DOE^JANE's second study, T2 axial: 24x20x5, 300 + z, 50 more in the
        // right half.
        const CliRun t2 = runVolclip(dir, "info --json --series 3 " + tree);
        ASSERT_EQ(t2.exitCode, 0) << t2.err;
        const auto json = nlohmann::json::parse(t2.out);
        EXPECT_EQ(json["dims"], nlohmann::json({24, 20, 5}));
        EXPECT_EQ(json["range"], nlohmann::json({300.0, 354.0}));
        EXPECT_EQ(json["series"]["description"], "T2 axial");
        // Series 5, the other patient's second: 20x24x7, 500 .. 556.
        const auto cor =
            nlohmann::json::parse(runVolclip(dir, "info --json --series 5 " + tree).out);
        EXPECT_EQ(cor["dims"], nlohmann::json({20, 24, 7}));
        EXPECT_EQ(cor["range"], nlohmann::json({500.0, 556.0}));
    }
}

TEST(CliTest, BadDicomTreesAreOneLineNamingThePathWithExit2)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree-bad");
    ASSERT_TRUE(writeTree(dir, "cd"));
    // The localizer asked for by number.
    expectOneLineError(runVolclip(dir, "info --series 1 cd"), "cd: series 1 (\"localizer\"",
                       "is not one volume: localizer (slices in 3 orientations)");
    expectOneLineError(
        runVolclip(dir, "render --volume cd --series 1 --size 32x32 --output out.png"),
        "cd: series 1", "localizer");
    EXPECT_FALSE(fs::exists(dir / "out.png"));
    // A DICOMDIR naming a file that is gone.
    ASSERT_TRUE(writeTree(dir, "damaged", "--missing"));
    expectOneLineError(runVolclip(dir, "info damaged"), "damaged/DICOMDIR: names a file",
                       "(1 of 25 image files it names)");
    // A tree without any image.
    fs::create_directories(dir / "empty" / "sub");
    std::ofstream(dir / "empty" / "sub" / "readme.txt") << "no images here\n";
    expectOneLineError(runVolclip(dir, "info empty"), "empty: a directory without DICOM files",
                       "1 other files");
}

TEST(CliTest, BenchTimesTheDicomScanOfATree)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree-bench");
    ASSERT_TRUE(writeTree(dir, "cd"));
    const CliRun run = runVolclip(dir, "bench --dicom-scan cd --json scan.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto json = nlohmann::json::parse(test::readText(dir / "scan.json"));
    EXPECT_EQ(json["files"], 25);
    EXPECT_EQ(json["series"], 5);
    EXPECT_EQ(json["runs"].size(), 5u);
    EXPECT_GT(json["median_s"].get<double>(), 0.0);
    EXPECT_NEAR(json["files_per_s"].get<double>(), 25.0 / json["median_s"].get<double>(), 1e-6);
    EXPECT_TRUE(contains(run.out, "files/s")) << run.out;
}

// A damaged file in a tree: `info` lists the series and, under "unreadable", the file with its
// reason, in text and in JSON; a series of the tree still loads.
TEST(CliTest, InfoListsTheFilesADicomScanCouldNotRead)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree-unreadable");
    ASSERT_TRUE(writeTree(dir, "nested", "--no-dicomdir"));
    // A slice of the tree cut inside its header, under a name of its own.
    fs::path slice;
    for (const auto& entry : fs::recursive_directory_iterator(dir / "nested"))
        if (entry.is_regular_file() && entry.path().filename() != "README.txt")
            slice = entry.path();
    ASSERT_FALSE(slice.empty());
    std::string bytes = test::readText(slice);
    std::ofstream(dir / "nested" / "cut.dcm", std::ios::binary) << bytes.substr(0, 300);

    const CliRun run = runVolclip(dir, "info nested");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_EQ(run.err, "");
    EXPECT_TRUE(contains(run.out, "DICOM, 5 series")) << run.out;
    EXPECT_TRUE(contains(run.out, "\n  unreadable  1 file (in no series)\n    nested/cut.dcm: "
                                  "damaged DICOM: "))
        << run.out;
    const auto json = nlohmann::json::parse(runVolclip(dir, "info --json nested").out);
    ASSERT_EQ(json["series"].size(), 5u);
    ASSERT_EQ(json["unreadable"].size(), 1u);
    EXPECT_EQ(json["unreadable"][0]["file"], "nested/cut.dcm");
    EXPECT_EQ(json["unreadable"][0]["message"].get<std::string>().rfind("nested/cut.dcm: damaged "
                                                                        "DICOM: ",
                                                                        0),
              0u)
        << json["unreadable"];
    EXPECT_EQ(json["scan_stopped"], "");
    // One series of it, as a volume: the unreadable file is listed beside it.
    const auto t2 = nlohmann::json::parse(runVolclip(dir, "info --json --series 3 nested").out);
    EXPECT_EQ(t2["dims"], nlohmann::json({24, 20, 5}));
    EXPECT_EQ(t2["unreadable"].size(), 1u);
}

// A DICOMDIR that names a file through a symlink out of its folder (ETC -> a folder whose PASSWD
// is a FIFO): `info` lists the tree and the refusal, without blocking on the FIFO (run under a
// 30 s timeout) and without a word about what lies outside.
TEST(CliTest, ADicomdirFileOutsideItsFolderIsRefusedWithoutBlocking)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("cli-dicom-tree-outside");
    ASSERT_TRUE(writeTree(dir, "cd"));
    fs::create_directories(dir / "outside");
    ASSERT_EQ(::mkfifo((dir / "outside" / "PASSWD").c_str(), 0600), 0);
    fs::create_directory_symlink(dir / "outside", dir / "cd" / "ETC");
    ASSERT_TRUE(
        test::replaceReferencedFileId(dir / "cd" / "DICOMDIR", test::kFirstImageId, "ETC\\PASSWD"));
    const CliRun run = runVolclip(dir, "info cd", "timeout 30");
    ASSERT_EQ(run.exitCode, 0) << "exit " << run.exitCode << " (124: it blocked): " << run.err;
    EXPECT_EQ(run.err, "");
    EXPECT_TRUE(contains(run.out, "\n  unreadable  1 file (in no series)\n    cd/DICOMDIR: "
                                  "ReferencedFileID 'ETC\\PASSWD' lies outside the DICOMDIR's "
                                  "folder (refused without opening it;"))
        << run.out;
    EXPECT_FALSE(contains(run.out, "outside/PASSWD")) << run.out;
    EXPECT_FALSE(contains(run.out, "exist")) << run.out;
}
