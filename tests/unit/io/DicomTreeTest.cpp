// DICOM trees as they come off a scanner, a PACS or a CD: a DICOMDIR and nested folders, several
// patients, studies and series, a localizer among them. The trees are written by
// tests/support/make_dicom_tree.py (pydicom); what the tests expect of them is the script's
// documented layout, restated in kTree below.

#include "DicomTree.h"
#include "DicomWriter.h"
#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/core/Error.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/ReadLimits.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <future>
#include <map>
#include <optional>
#include <set>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;
using test::expectError;

namespace {

/// One series of the script's tree, in volclip's listing order (make_dicom_tree.py's table).
struct ExpectedSeries {
    int number;
    std::string patientName, patientId, studyDate, studyDescription, description;
    int seriesNumber; // -1: none
    int columns, rows, slices;
    bool localizer;
};

const std::vector<ExpectedSeries> kTree = {
    {1, "DOE^JANE", "12345", "20240301", "Brain MRI", "localizer", 1, 32, 32, 3, true},
    {2, "DOE^JANE", "12345", "20240301", "Brain MRI", "T1 axial", 2, 16, 16, 6, false},
    {3, "DOE^JANE", "12345", "20240415", "Follow-up", "T2 axial", 1, 24, 20, 5, false},
    {4, "ROE^RICHARD", "67890", "20230110", "Knee", "PD sag", 3, 32, 32, 4, false},
    {5, "ROE^RICHARD", "67890", "20230110", "Knee", "PD cor", -1, 20, 24, 7, false},
};

/// A fresh tree of the script in a scratch folder named `name`; empty when the script failed
/// (the test has then failed).
fs::path writeTree(const std::string& name, const std::string& options = "")
{
    const fs::path dir = test::scratchDir(name) / "tree";
    const test::ScriptRun run = test::makeDicomTree(dir, options);
    EXPECT_EQ(run.exitCode, 0) << run.out;
    return run.exitCode == 0 ? dir : fs::path();
}

void expectTheScriptsTree(const std::vector<io::DicomSeries>& list)
{
    ASSERT_EQ(list.size(), kTree.size());
    std::set<std::string> patients, studies, uids;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const io::DicomSeries& s = list[i];
        const ExpectedSeries& e = kTree[i];
        SCOPED_TRACE("series " + std::to_string(e.number) + " " + e.description);
        EXPECT_EQ(s.number, e.number);
        EXPECT_EQ(s.patientName, e.patientName);
        EXPECT_EQ(s.patientId, e.patientId);
        EXPECT_EQ(s.studyDate, e.studyDate);
        EXPECT_EQ(s.studyDescription, e.studyDescription);
        EXPECT_EQ(s.seriesDate, e.studyDate);
        EXPECT_EQ(s.description, e.description);
        EXPECT_EQ(s.modality, "MR");
        EXPECT_EQ(s.seriesNumber, e.seriesNumber);
        EXPECT_EQ(s.columns, e.columns);
        EXPECT_EQ(s.rows, e.rows);
        EXPECT_EQ(s.slices, e.slices);
        if (e.localizer)
            EXPECT_EQ(s.notVolume, "localizer (slices in 3 orientations)");
        else
            EXPECT_EQ(s.notVolume, "");
        EXPECT_TRUE(fs::is_regular_file(s.middleFile)) << s.middleFile;
        patients.insert(s.patientId);
        studies.insert(s.studyUid);
        uids.insert(s.uid);
    }
    EXPECT_EQ(patients.size(), 2u);
    EXPECT_EQ(studies.size(), 3u);
    EXPECT_EQ(uids.size(), 5u);
}

/// Every file and folder below `dir` renamed to lower case, as a copy of a CD often has them.
void lowerCaseNames(const fs::path& dir)
{
    std::vector<fs::path> paths;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) paths.push_back(entry.path());
    // Deepest first, so that a folder is renamed after what it holds.
    std::sort(paths.begin(), paths.end(), [](const fs::path& a, const fs::path& b) {
        return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
    });
    for (const fs::path& path : paths) {
        std::string name = path.filename().string();
        std::transform(name.begin(), name.end(), name.begin(),
                       [](unsigned char c) { return char(std::tolower(c)); });
        fs::rename(path, path.parent_path() / name);
    }
}

} // namespace

TEST(DicomTreeTest, ADicomdirTreeListsItsPatientsStudiesAndSeriesInOrder)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree");
    ASSERT_FALSE(dir.empty());
    ASSERT_TRUE(fs::exists(dir / "DICOMDIR"));
    // pydicom names the files as a File-set does: no extensions, nested folders.
    ASSERT_TRUE(fs::is_directory(dir / "PT000000" / "ST000000" / "SE000000"));
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
    expectTheScriptsTree(list);
    // The DICOMDIR itself as the path: its folder's tree.
    const std::vector<io::DicomSeries> again = io::listDicomSeries(dir / "DICOMDIR");
    ASSERT_EQ(again.size(), list.size());
    for (std::size_t i = 0; i < list.size(); ++i) EXPECT_EQ(again[i].uid, list[i].uid);
}

TEST(DicomTreeTest, TheTreeListingIndentsSeriesUnderTheirStudyAndPatient)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-text");
    ASSERT_FALSE(dir.empty());
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
    ASSERT_EQ(list.size(), 5u);
    const std::string uid = list[0].uid;
    const std::string expected =
        "Patient DOE^JANE (ID 12345)\n"
        "  Study 2024-03-01 \"Brain MRI\" (2 series)\n"
        "    1: MR \"localizer\" 3 slices, 32x32, 2024-03-01, UID " +
        list[0].uid + " - not one volume: localizer (slices in 3 orientations)\n" +
        "    2: MR \"T1 axial\" 6 slices, 16x16, 2024-03-01, UID " + list[1].uid + "\n" +
        "  Study 2024-04-15 \"Follow-up\" (1 series)\n" +
        "    3: MR \"T2 axial\" 5 slices, 24x20, 2024-04-15, UID " + list[2].uid + "\n" +
        "Patient ROE^RICHARD (ID 67890)\n" + "  Study 2023-01-10 \"Knee\" (2 series)\n" +
        "    4: MR \"PD sag\" 4 slices, 32x32, 2023-01-10, UID " + list[3].uid + "\n" +
        "    5: MR \"PD cor\" 7 slices, 20x24, 2023-01-10, UID " + list[4].uid + "\n";
    EXPECT_EQ(io::describeSeriesTree(list), expected);
    // describeSeries, which messages use, is as before.
    EXPECT_EQ(io::describeSeries(list[2]), "3: " + list[2].uid + " \"T2 axial\" (MR, 5 slices)");
}

TEST(DicomTreeTest, NestedFoldersWithoutDicomdirListTheSameTree)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path withDicomdir = writeTree("dicom-tree-both");
    const fs::path nested = writeTree("dicom-tree-nested", "--no-dicomdir");
    ASSERT_FALSE(withDicomdir.empty());
    ASSERT_FALSE(nested.empty());
    ASSERT_FALSE(fs::exists(nested / "DICOMDIR"));
    ASSERT_TRUE(fs::exists(nested / "README.txt"));
    const std::vector<io::DicomSeries> a = io::listDicomSeries(withDicomdir);
    const std::vector<io::DicomSeries> b = io::listDicomSeries(nested);
    expectTheScriptsTree(b);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].uid, b[i].uid);
        EXPECT_EQ(a[i].studyUid, b[i].studyUid);
        EXPECT_EQ(a[i].number, b[i].number);
    }
}

TEST(DicomTreeTest, EachSeriesLoadsByItsNumberOverTheWholeTree)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    for (const std::string options : {"", "--no-dicomdir"}) {
        SCOPED_TRACE("make_dicom_tree.py " + options);
        const fs::path dir = writeTree("dicom-tree-load", options);
        ASSERT_FALSE(dir.empty());
        for (const ExpectedSeries& e : kTree) {
            if (e.localizer) continue;
            SCOPED_TRACE("series " + std::to_string(e.number));
            const io::RawImage raw = io::readImage(dir, {0, std::to_string(e.number)});
            ASSERT_EQ(raw.grid.dims, glm::ivec3(e.columns, e.rows, e.slices));
            ASSERT_TRUE(raw.series);
            EXPECT_EQ(raw.series->description, e.description);
            // The script's voxels: 100 * number + z, 50 more in the right half; z along the
            // normal (the files were written shuffled).
            for (int z = 0; z < e.slices; ++z) {
                EXPECT_EQ(raw.storedValue(raw.grid.index(0, e.rows - 1, z)), 100.0 * e.number + z);
                EXPECT_EQ(raw.storedValue(raw.grid.index(e.columns - 1, 0, z)),
                          100.0 * e.number + z + 50);
            }
            // Slices 2 mm apart along +z (LPS and RAS alike).
            EXPECT_NEAR(raw.grid.worldFromVoxel[2][2], 2.0, 1e-9);
            // The same series by its UID.
            EXPECT_EQ(io::readImage(dir, {0, raw.series->uid}).bytes, raw.bytes);
        }
    }
}

TEST(DicomTreeTest, ALocalizerAskedForIsRefusedNamingTheFolderTheSeriesAndWhy)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-localizer");
    ASSERT_FALSE(dir.empty());
    try {
        io::readImage(dir, {0, "1"});
        ADD_FAILURE() << "the localizer loaded";
    } catch (const volclip::Error& e) {
        const std::string message = e.what();
        EXPECT_EQ(message.rfind(dir.string() + ": series 1 (\"localizer\"", 0), 0u) << message;
        EXPECT_NE(message.find("is not one volume: localizer (slices in 3 orientations)"),
                  std::string::npos)
            << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
    // Without a choice, the five are listed.
    expectError([&] { io::readImage(dir); }, "5 DICOM series here", "5: ");
}

TEST(DicomTreeTest, ADicomdirNamingAMissingFileIsRefusedNamingBoth)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = test::scratchDir("dicom-tree-missing") / "tree";
    const test::ScriptRun run = test::makeDicomTree(dir, "--missing");
    ASSERT_EQ(run.exitCode, 0) << run.out;
    // The script prints the file it deleted, relative to the tree; the DICOMDIR names it with
    // backslashes.
    std::string deleted = run.out.substr(0, run.out.find('\n'));
    ASSERT_FALSE(deleted.empty());
    ASSERT_FALSE(fs::exists(dir / deleted));
    std::replace(deleted.begin(), deleted.end(), '/', '\\');
    const std::string prefix = (dir / "DICOMDIR").string() + ": names a file that does not exist: ";
    try {
        io::listDicomSeries(dir);
        ADD_FAILURE() << "a DICOMDIR with a missing file was read";
    } catch (const volclip::Error& e) {
        EXPECT_EQ(std::string(e.what()), prefix + deleted + " (1 of 25 image files it names)");
    }
}

TEST(DicomTreeTest, ADicomdirIsFollowedCaseInsensitivelyAndOnlyItsFilesAreRead)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-case");
    ASSERT_FALSE(dir.empty());
    // A series the DICOMDIR does not name, beside those it does.
    test::DicomSeriesSpec extra;
    extra.dims = {4, 4, 2};
    extra.stored.assign(32, 1);
    extra.seriesUid = "1.2.826.0.1.3680043.9.7433.21.1";
    fs::create_directories(dir / "EXTRA");
    test::writeDicomSeries(dir / "EXTRA", extra);
    expectTheScriptsTree(io::listDicomSeries(dir));
    // Names in lower case (the DICOMDIR's are upper case), the DICOMDIR's own included.
    lowerCaseNames(dir);
    ASSERT_TRUE(fs::exists(dir / "dicomdir"));
    ASSERT_TRUE(fs::exists(dir / "pt000000" / "st000000"));
    expectTheScriptsTree(io::listDicomSeries(dir));
    EXPECT_EQ(io::readImage(dir, {0, "3"}).grid.dims, glm::ivec3(24, 20, 5));
    // Without the DICOMDIR the folder is scanned: the extra series shows too.
    fs::remove(dir / "dicomdir");
    const std::vector<io::DicomSeries> scanned = io::listDicomSeries(dir);
    ASSERT_EQ(scanned.size(), 6u);
    EXPECT_TRUE(std::any_of(scanned.begin(), scanned.end(),
                            [&](const io::DicomSeries& s) { return s.uid == extra.seriesUid; }));
}

TEST(DicomTreeTest, AFolderWithoutImagesIsRefusedNamingIt)
{
    const fs::path dir = test::scratchDir("dicom-tree-empty");
    fs::create_directories(dir / "a" / "b");
    test::writeText(dir / "a" / "b" / "notes.txt", "no images");
    test::writeText(dir / "readme", "none here either");
    expectError([&] { io::listDicomSeries(dir); },
                dir.string() + ": a directory without DICOM files", "2 other files");
}

TEST(DicomTreeTest, TheScanReportsProgressAndStopsWhenCancelled)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-progress", "--bench 300 --no-dicomdir");
    ASSERT_FALSE(dir.empty());
    std::vector<std::pair<std::size_t, std::size_t>> reports;
    io::DicomScanProgress progress;
    progress.report = [&](std::size_t done, std::size_t total) {
        reports.emplace_back(done, total);
    };
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir, progress);
    EXPECT_EQ(list.size(), 10u);
    int slices = 0;
    for (const io::DicomSeries& s : list) slices += s.slices;
    EXPECT_EQ(slices, 300);
    // 300 slices and the README.
    ASSERT_GE(reports.size(), 2u);
    EXPECT_EQ(reports.front(), std::make_pair(std::size_t(0), std::size_t(301)));
    EXPECT_EQ(reports.back(), std::make_pair(std::size_t(301), std::size_t(301)));
    for (std::size_t i = 1; i < reports.size(); ++i) {
        EXPECT_GT(reports[i].first, reports[i - 1].first);
        EXPECT_EQ(reports[i].second, 301u);
    }

    // Cancelled once a third is read: it stops before reading the rest.
    std::size_t lastDone = 0;
    progress.report = [&](std::size_t done, std::size_t) { lastDone = done; };
    progress.cancelled = [&] { return lastDone >= 100; };
    EXPECT_THROW(io::listDicomSeries(dir, progress), io::DicomScanCancelled);
    EXPECT_GE(lastDone, 100u);
    EXPECT_LT(lastDone, 301u);
}

TEST(DicomTreeTest, TheThumbnailIsTheMiddleSliceWindowedWithItsPixelAspect)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-thumbnail");
    ASSERT_FALSE(dir.empty());
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
    ASSERT_EQ(list.size(), 5u);
    const io::DicomSeries& cor = list[4]; // 20 columns x 24 rows, PixelSpacing 1 (rows) \ 2
    ASSERT_EQ(cor.description, "PD cor");
    // The middle of 7 slices is z = 3: value 503 (553 in the right half).
    const io::RawImage middle = io::readImage(cor.middleFile);
    EXPECT_EQ(middle.storedValue(0), 503.0);
    // 40 mm wide, 24 mm high: at most 24 pixels (its rows) on the longer side, 14 high.
    const io::Image large = io::dicomThumbnail(cor);
    EXPECT_EQ(large.width, 24);
    EXPECT_EQ(large.height, 14);
    const io::Image small = io::dicomThumbnail(cor, 8);
    ASSERT_EQ(small.width, 8);
    ASSERT_EQ(small.height, 5); // 8 * 24 / 40 = 4.8
    // Windowed over its own 503..553: the left half black, the right half white; opaque grey.
    for (int y = 0; y < small.height; ++y)
        for (int x = 0; x < small.width; ++x) {
            const std::uint8_t* p = small.pixel(x, y);
            EXPECT_EQ(int(p[0]), x < 4 ? 0 : 255) << x << "," << y;
            EXPECT_EQ(p[0], p[1]);
            EXPECT_EQ(p[0], p[2]);
            EXPECT_EQ(int(p[3]), 255);
        }
    // A series whose middle file has gone: Error naming it.
    io::DicomSeries gone = cor;
    gone.middleFile = dir / "nothere";
    expectError([&] { io::dicomThumbnail(gone); }, (dir / "nothere").string(), "no such file");
}

TEST(DicomTreeTest, SeriesThatAreNotOneVolumeAreListedWithTheirReason)
{
    const fs::path root = test::scratchDir("dicom-tree-not-volume");
    test::DicomSeriesSpec good;
    good.dims = {6, 5, 3};
    good.worldFromVoxel[2] = glm::dvec4(0, 0, 2, 0);
    good.stored.assign(90, 100);
    good.seriesUid = "1.2.826.0.1.3680043.9.7433.22.1";
    good.seriesNumber = 1;
    test::DicomSeriesSpec mixed = good;
    mixed.seriesUid = "1.2.826.0.1.3680043.9.7433.22.2";
    mixed.seriesNumber = 2;
    test::DicomSeriesSpec wider = mixed;
    wider.dims = {7, 5, 1};
    wider.stored.assign(35, 1);
    wider.worldFromVoxel[3] = glm::dvec4(0, 0, 10, 1);
    fs::create_directories(root / "good");
    fs::create_directories(root / "mixed" / "deeper");
    test::writeDicomSeries(root / "good", good);
    test::writeDicomSeries(root / "mixed", mixed, "a");
    test::writeDicomSeries(root / "mixed" / "deeper", wider, "b");
    const std::vector<io::DicomSeries> list = io::listDicomSeries(root);
    ASSERT_EQ(list.size(), 2u);
    EXPECT_EQ(list[0].notVolume, "");
    EXPECT_EQ(list[1].slices, 4);
    EXPECT_EQ(list[1].notVolume,
              "mixed/deeper/b000.dcm: image size 7x5 differs from a000.dcm's in the same series "
              "(mixed series?)");
    expectError(
        [&] {
            io::readImage(root, {0, "2"});
        },
        root.string() + ": series 2 (\"test series\", MR, 4 slices) is not one volume: ",
        "image size 7x5");
    EXPECT_EQ(io::readImage(root, {0, "1"}).grid.dims, glm::ivec3(6, 5, 3));
}

namespace {

const fs::path kPydicomFiles = "/usr/lib/python3/dist-packages/pydicom/data/test_files";

} // namespace

TEST(DicomTreeTest, PydicomsDicomdirsOfDcmtkAndTheirVariantsAreFollowed)
{
    const fs::path source = kPydicomFiles / "dicomdirtests";
    VOLCLIP_REQUIRE_FILE(source / "DICOMDIR", "python3-pydicom");
    const fs::path dir = test::scratchDir("dicom-tree-dcmtk");
    for (const char* patient : {"77654033", "98892001", "98892003"})
        fs::copy(source / patient, dir / patient, fs::copy_options::recursive);
    // dcmmkdir's DICOMDIR and pydicom's variants of it (README.txt there): as pydicom 2.3.1
    // reads each, 31 IMAGE records under 13 SERIES, 6 STUDY and 2 PATIENT records (the three
    // folders hold two patients).
    for (const char* variant :
         {"DICOMDIR", "DICOMDIR-implicit", "DICOMDIR-bigEnd", "DICOMDIR-reordered"}) {
        SCOPED_TRACE(variant);
        fs::copy_file(source / variant, dir / "DICOMDIR", fs::copy_options::overwrite_existing);
        const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
        EXPECT_EQ(list.size(), 13u);
        int slices = 0;
        std::set<std::string> patients, studies;
        for (const io::DicomSeries& s : list) {
            slices += s.slices;
            patients.insert(s.patientId);
            studies.insert(s.studyUid);
        }
        EXPECT_EQ(slices, 31);
        EXPECT_EQ(patients, std::set<std::string>({"77654033", "98890234"}));
        EXPECT_EQ(studies.size(), 6u);
    }
    // Its last record's item says 248 bytes where 224 are left (GDCM asserts on it): refused,
    // naming the DICOMDIR.
    fs::copy_file(source / "DICOMDIR-nooffset", dir / "DICOMDIR",
                  fs::copy_options::overwrite_existing);
    expectError([&] { io::listDicomSeries(dir); }, (dir / "DICOMDIR").string() + ": damaged DICOM",
                "(fffe,e000) says 248 bytes");
}

TEST(DicomTreeTest, FilesVolclipDoesNotLoadAreListedAsSeriesWithTheirReason)
{
    VOLCLIP_REQUIRE_FILE(kPydicomFiles / "rtdose_1frame.dcm", "python3-pydicom");
    const fs::path dir = test::scratchDir("dicom-tree-unsupported");
    fs::create_directories(dir / "a" / "b");
    fs::copy_file(kPydicomFiles / "MR_small.dcm", dir / "a" / "mr");
    fs::copy_file(kPydicomFiles / "rtdose_1frame.dcm", dir / "a" / "b" / "dose.dcm");
    fs::copy_file(kPydicomFiles / "SC_rgb_small_odd.dcm", dir / "rgb.dcm");
    const std::vector<io::DicomSeries> list = io::listDicomSeries(dir);
    ASSERT_EQ(list.size(), 3u);
    std::map<std::string, std::string> reasons; // modality -> notVolume
    for (const io::DicomSeries& s : list) reasons[s.modality] = s.notVolume;
    EXPECT_EQ(reasons["MR"], "");
    EXPECT_EQ(reasons["RTDOSE"].rfind("a/b/dose.dcm: RT Dose (SOP class", 0), 0u)
        << reasons["RTDOSE"];
    EXPECT_EQ(reasons["OT"].rfind("rgb.dcm: colour image (PhotometricInterpretation RGB", 0), 0u)
        << reasons["OT"];
    // The MR slice loads by its number; the others are refused naming the folder.
    for (const io::DicomSeries& s : list) {
        if (s.modality == "MR")
            EXPECT_EQ(io::readImage(dir, {0, std::to_string(s.number)}).grid.dims,
                      glm::ivec3(64, 64, 1));
        else
            expectError(
                [&] {
                    io::readImage(dir, {0, std::to_string(s.number)});
                },
                dir.string() + ": series " + std::to_string(s.number) + " (",
                "is not one volume: " + s.notVolume);
    }
    // The one file alone is refused as before, naming it.
    expectError([&] { io::readImage(dir / "a" / "b" / "dose.dcm"); }, "dose.dcm: RT Dose",
                "not supported");
}

namespace {

/// A file cut inside its header, and a text file named .dcm: what a folder of real data may hold
/// beside its series.
void writeDamagedFiles(const fs::path& dir, const fs::path& aSlice)
{
    const test::Bytes bytes = test::readBytes(aSlice);
    test::writeBytes(dir / "cut.dcm", test::Bytes(bytes.begin(), bytes.begin() + 300));
    test::writeText(dir / "notes.dcm", "not a DICOM file at all, only named like one");
}

/// Whether `message` is one line that starts with `file`.
bool namesFileOnOneLine(const std::string& message, const fs::path& file)
{
    return message.rfind(file.string() + ": ", 0) == 0 && message.find('\n') == std::string::npos;
}

} // namespace

// A scan lists what it cannot read and goes on: the damaged files beside a series are named with
// their reasons, the series is listed and loads.
TEST(DicomTreeTest, DamagedFilesAmongGoodOnesAreListedAsUnreadableAndTheScanGoesOn)
{
    const fs::path dir = test::scratchDir("dicom-tree-damaged");
    test::DicomSeriesSpec spec;
    spec.dims = {6, 5, 3};
    spec.worldFromVoxel[2] = glm::dvec4(0, 0, 2, 0);
    spec.stored.assign(90, 40);
    fs::create_directories(dir / "series");
    const auto files = test::writeDicomSeries(dir / "series", spec);
    writeDamagedFiles(dir, files[0]);
    const io::DicomScan scan = io::scanDicomSeries(dir);
    ASSERT_EQ(scan.series.size(), 1u);
    EXPECT_EQ(scan.series[0].slices, 3);
    EXPECT_EQ(scan.stopped, "");
    ASSERT_EQ(scan.unreadable.size(), 2u);
    EXPECT_EQ(scan.unreadable[0].file, dir / "cut.dcm");
    EXPECT_TRUE(namesFileOnOneLine(scan.unreadable[0].message, dir / "cut.dcm"))
        << scan.unreadable[0].message;
    EXPECT_NE(scan.unreadable[0].message.find("damaged DICOM"), std::string::npos)
        << scan.unreadable[0].message;
    EXPECT_EQ(scan.unreadable[1].file, dir / "notes.dcm");
    EXPECT_TRUE(namesFileOnOneLine(scan.unreadable[1].message, dir / "notes.dcm"))
        << scan.unreadable[1].message;
    EXPECT_NE(scan.unreadable[1].message.find("not a DICOM file"), std::string::npos)
        << scan.unreadable[1].message;
    EXPECT_EQ(io::readImage(dir).grid.dims, glm::ivec3(6, 5, 3));
    // A slice of the series cut in its pixel data still belongs to it: loading refuses it.
    fs::resize_file(files[1], fs::file_size(files[1]) - 10);
    expectError([&] { io::readImage(dir); }, files[1].string() + ": truncated", "pixel data");
}

TEST(DicomTreeTest, AFolderOfDamagedFilesOnlyIsRefusedNamingItAndTheFirstReason)
{
    const fs::path dir = test::scratchDir("dicom-tree-all-damaged");
    test::DicomSeriesSpec spec;
    spec.dims = {6, 5, 1};
    spec.stored.assign(30, 40);
    const auto files = test::writeDicomSeries(dir, spec);
    writeDamagedFiles(dir, files[0]);
    fs::remove(files[0]);
    expectError([&] { io::listDicomSeries(dir); },
                dir.string() +
                    ": a directory without readable DICOM images (2 files could not be "
                    "read, the first: " +
                    (dir / "cut.dcm").string() + ": damaged DICOM",
                "");
}

namespace {

/// scanDicomSeries(tree), failing the test (and not hanging it) when it takes more than 20 s:
/// a scan that opens `fifo` blocks until a writer comes, which this then provides.
std::optional<io::DicomScan> scanWithin20Seconds(const fs::path& tree, const fs::path& fifo)
{
    auto scan = std::async(std::launch::async, [&] { return io::scanDicomSeries(tree); });
    if (scan.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
        ADD_FAILURE() << "the scan blocked: it opened " << fifo;
        const int writer = ::open(fifo.c_str(), O_RDWR | O_NONBLOCK);
        scan.wait();
        if (writer >= 0) ::close(writer);
        return std::nullopt;
    }
    return scan.get();
}

} // namespace

// A DICOMDIR names a file through a symlink that leads out of its folder (ETC -> a folder
// outside, ETC\PASSWD): the file is refused without being opened (it is a FIFO, which an open
// would block on) or looked at (the message is the same whether it exists or not), and the scan
// goes on. readLimits().allowOutsideData lets it be read.
TEST(DicomTreeTest, ADicomdirFileOutsideItsFolderIsRefusedWithoutBeingOpened)
{
    VOLCLIP_REQUIRE_PYDICOM_FILESET();
    const fs::path dir = writeTree("dicom-tree-outside");
    ASSERT_FALSE(dir.empty());
    const fs::path outside = test::scratchDir("dicom-tree-outside-target");
    ASSERT_EQ(::mkfifo((outside / "PASSWD").c_str(), 0600), 0);
    fs::create_directory_symlink(outside, dir / "ETC");
    ASSERT_TRUE(
        test::replaceReferencedFileId(dir / "DICOMDIR", test::kFirstImageId, "ETC\\PASSWD"));
    const fs::path replaced = dir / "PT000000" / "ST000000" / "SE000000" / "IM000000";

    const std::optional<io::DicomScan> scan = scanWithin20Seconds(dir, outside / "PASSWD");
    ASSERT_TRUE(scan);
    int slices = 0;
    for (const io::DicomSeries& s : scan->series) slices += s.slices;
    EXPECT_EQ(slices, 24); // of the tree's 25
    ASSERT_EQ(scan->unreadable.size(), 1u);
    const std::string message = scan->unreadable[0].message;
    EXPECT_EQ(message, (dir / "DICOMDIR").string() +
                           ": ReferencedFileID 'ETC\\PASSWD' lies outside the DICOMDIR's folder "
                           "(refused without opening it; --allow-outside-data or "
                           "allow_outside_data=True permits it)");
    // Pointing at a folder where nothing of that name exists, or at /etc, changes nothing.
    fs::remove(dir / "ETC");
    fs::create_directory_symlink(test::scratchDir("dicom-tree-outside-empty"), dir / "ETC");
    EXPECT_EQ(io::scanDicomSeries(dir).unreadable.at(0).message, message);
    fs::remove(dir / "ETC");
    fs::create_directory_symlink("/etc", dir / "ETC");
    ASSERT_TRUE(test::replaceReferencedFileId(dir / "DICOMDIR", "ETC\\PASSWD", "ETC\\passwd"));
    const io::DicomScan etc = io::scanDicomSeries(dir);
    ASSERT_EQ(etc.unreadable.size(), 1u);
    EXPECT_EQ(etc.unreadable[0].message.find("does not exist"), std::string::npos);

    // Allowed: the file outside is read like the others (a copy of the image it stands for).
    const fs::path copy = test::scratchDir("dicom-tree-outside-copy");
    fs::copy_file(replaced, copy / "passwd");
    fs::remove(dir / "ETC");
    fs::create_directory_symlink(copy, dir / "ETC");
    io::ReadLimits limits = io::readLimits();
    limits.allowOutsideData = true;
    const io::ScopedReadLimits allow(limits);
    const io::DicomScan allowed = io::scanDicomSeries(dir);
    EXPECT_TRUE(allowed.unreadable.empty());
    slices = 0;
    for (const io::DicomSeries& s : allowed.series) slices += s.slices;
    EXPECT_EQ(slices, 25);
}

// A folder scan follows symlinks that stay inside the folder (reading each file once) and not
// those that lead out of it, to a folder or to a file, unless readLimits().allowOutsideData.
TEST(DicomTreeTest, AFolderScanDoesNotFollowSymlinksOutOfTheFolder)
{
    const fs::path root = test::scratchDir("dicom-tree-links") / "scanned";
    const fs::path outside = test::scratchDir("dicom-tree-links-outside");
    test::DicomSeriesSpec spec;
    spec.dims = {4, 4, 2};
    spec.worldFromVoxel[2] = glm::dvec4(0, 0, 2, 0);
    spec.stored.assign(32, 3);
    spec.seriesUid = "1.2.826.0.1.3680043.9.7433.27.1";
    fs::create_directories(root / "inside");
    test::writeDicomSeries(root / "inside", spec);
    spec.seriesUid = "1.2.826.0.1.3680043.9.7433.27.2";
    fs::create_directories(outside / "folder");
    test::writeDicomSeries(outside / "folder", spec);
    spec.seriesUid = "1.2.826.0.1.3680043.9.7433.27.3";
    spec.dims.z = 1;
    spec.stored.resize(16);
    test::writeDicomSeries(outside, spec, "single");
    fs::create_directory_symlink(outside / "folder", root / "folder-link");
    fs::create_symlink(outside / "single000.dcm", root / "file-link.dcm");
    fs::create_directory_symlink(root / "inside", root / "inside-again");

    const io::DicomScan scan = io::scanDicomSeries(root);
    ASSERT_EQ(scan.series.size(), 1u);
    EXPECT_EQ(scan.series[0].uid, "1.2.826.0.1.3680043.9.7433.27.1");
    EXPECT_EQ(scan.series[0].slices, 2); // not 4: the link inside reads the same files
    EXPECT_TRUE(scan.unreadable.empty());

    io::ReadLimits limits = io::readLimits();
    limits.allowOutsideData = true;
    const io::ScopedReadLimits allow(limits);
    const io::DicomScan all = io::scanDicomSeries(root);
    ASSERT_EQ(all.series.size(), 3u);
    std::set<std::string> uids;
    for (const io::DicomSeries& s : all.series) uids.insert(s.uid);
    EXPECT_TRUE(uids.count("1.2.826.0.1.3680043.9.7433.27.2"));
    EXPECT_TRUE(uids.count("1.2.826.0.1.3680043.9.7433.27.3"));
}

// A scan enters folders at most 10 levels below the one scanned and looks at most at 100 000
// files, and says so; what it found before is listed.
TEST(DicomTreeTest, TheScanStopsAtItsDepthAndFileLimitsAndSaysSo)
{
    const fs::path root = test::scratchDir("dicom-tree-limits");
    test::DicomSeriesSpec spec;
    spec.dims = {4, 4, 1};
    spec.stored.assign(16, 3);
    fs::path deep = root;
    for (int level = 1; level <= io::kMaxDicomScanDepth + 1; ++level) {
        char name[16];
        std::snprintf(name, sizeof name, "l%d", level);
        deep /= name;
        fs::create_directories(deep);
        spec.seriesUid = "1.2.826.0.1.3680043.9.7433.28." + std::to_string(level);
        test::writeDicomSeries(deep, spec);
    }
    const io::DicomScan scan = io::scanDicomSeries(root);
    EXPECT_EQ(scan.series.size(), std::size_t(io::kMaxDicomScanDepth)); // l1 .. l10
    for (const io::DicomSeries& s : scan.series)
        EXPECT_NE(s.uid, "1.2.826.0.1.3680043.9.7433.28.11");
    EXPECT_EQ(scan.stopped, "folders more than 10 levels below it were not scanned");

    // 100 001 files of another format's name (counted, never opened) below one series.
    const fs::path many = test::scratchDir("dicom-tree-many");
    test::writeDicomSeries(many, spec);
    fs::create_directories(many / "raw");
    for (std::size_t i = 0; i <= io::kMaxDicomScanFiles; ++i) {
        char name[32];
        std::snprintf(name, sizeof name, "f%zu.raw", i);
        std::ofstream(many / "raw" / name);
    }
    const io::DicomScan stopped = io::scanDicomSeries(many);
    EXPECT_EQ(stopped.series.size(), 1u);
    EXPECT_EQ(stopped.stopped,
              "the scan stopped at 100000 files (its limit); the rest of the folder was not "
              "looked at");
    fs::remove_all(many);
}
