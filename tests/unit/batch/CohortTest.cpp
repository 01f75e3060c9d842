// Cohorts without GL: who the subjects are (manifests, BIDS folders), which a shard takes, the
// views, the structures of a preset and their volumes, what changes a subject's hash, and the
// records a run keeps of each subject.

#include "volclip/batch/Cohort.h"

#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/scene/Preset.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

using namespace volclip;
using batch::Subject;

namespace {

namespace fs = std::filesystem;

void touch(const fs::path& path, const std::string& text = "x")
{
    fs::create_directories(path.parent_path());
    std::ofstream(path) << text;
}

/// The message readManifest throws for `text`, "" when it reads it.
std::string manifestError(const fs::path& dir, const std::string& text)
{
    touch(dir / "m.csv", text);
    try {
        batch::readManifest(dir / "m.csv");
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

TEST(CohortTest, AManifestNamesItsColumnsAndItsPathsAreTheManifestFolders)
{
    const fs::path dir = test::scratchDir("CohortTest.Manifest");
    touch(dir / "m.csv", "\xEF\xBB\xBFsubject,labels,volume,overlay\r\n"
                         "# a comment\n"
                         "sub-01,l1.nii.gz,/abs/v1.nii.gz,\n"
                         "\"sub 02\",\"a \"\"b\"\".nii\",v2.nii,z.nii\n");
    const std::vector<Subject> subjects = batch::readManifest(dir / "m.csv");
    ASSERT_EQ(subjects.size(), 2u);
    EXPECT_EQ(subjects[0].id, "sub-01");
    EXPECT_EQ(subjects[0].volume, fs::path("/abs/v1.nii.gz"));
    EXPECT_EQ(subjects[0].labels, dir / "l1.nii.gz");
    EXPECT_TRUE(subjects[0].overlay.empty());
    EXPECT_EQ(subjects[1].id, "sub 02");
    EXPECT_EQ(subjects[1].labels, dir / "a \"b\".nii");
    EXPECT_EQ(subjects[1].overlay, dir / "z.nii");

    const std::string m = (dir / "m.csv").string();
    EXPECT_EQ(manifestError(dir, "subject,labels\ns,l\n"),
              m + ":1: the header has no volume column (expected a header such as "
                  "subject,volume,labels)");
    EXPECT_EQ(manifestError(dir, "subject,volume,colour\n"),
              m + ":1: unknown column \"colour\" (the header names subject, volume and "
                  "optionally labels, overlay, preset, label_table)");
    EXPECT_EQ(manifestError(dir, "subject,volume\na,v\na,w\n"), m + ":3: subject a given twice");
    EXPECT_EQ(manifestError(dir, "subject,volume\n../x,v\n"),
              m + ":2: subject ID ../x has a character a folder name or an ID list cannot (/, \\, "
                  "comma, control)");
    EXPECT_EQ(manifestError(dir, "subject,volume\n..,v\n"),
              m + ":2: subject ID .. names no folder");
    EXPECT_EQ(manifestError(dir, "subject,volume\n\"a,b\",v\n"),
              m + ":2: subject ID a,b has a character a folder name or an ID list cannot (/, \\, "
                  "comma, control)");
    EXPECT_EQ(manifestError(dir, "subject,volume\nindex.html,v\n"),
              m + ":2: subject ID index.html is the name of a file of the output folder");
    EXPECT_EQ(manifestError(dir, "subject,volume\na,v,w\n"), m + ":2: 3 fields, the header has 2");
    EXPECT_EQ(manifestError(dir, "subject,volume\n"), m + ": no subject after the header");
    EXPECT_EQ(manifestError(dir, "subject,volume\nb,\n"), m + ":2: subject b has no volume");
}

TEST(CohortTest, ShardsTakeEveryNthSubjectAndTogetherTakeEachOnce)
{
    std::vector<Subject> subjects(10);
    for (int i = 0; i < 10; ++i) subjects[std::size_t(i)].id = "s" + std::to_string(i);
    std::vector<std::string> all;
    for (int k = 0; k < 3; ++k)
        for (const Subject& s :
             batch::shardOf(subjects, batch::parseShard(std::to_string(k) + "/3", "--shard")))
            all.push_back(s.id);
    std::sort(all.begin(), all.end());
    std::vector<std::string> expected;
    for (const Subject& s : subjects) expected.push_back(s.id);
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(all, expected);
    EXPECT_EQ(batch::shardOf(subjects, {1, 3}).front().id, "s1");
    EXPECT_EQ(batch::shardOf(subjects, {1, 3}).size(), 3u); // s1, s4, s7
    for (const char* bad : {"3/3", "-1/3", "1", "a/b", "0/0", "1/2x"})
        EXPECT_THROW(batch::parseShard(bad, "--shard"), Error) << bad;
}

TEST(CohortTest, ViewsAreThePresetsTheSidesAndATurntable)
{
    const auto views = batch::parseViews("preset,left,superior", 4, "--views");
    ASSERT_EQ(views.size(), 7u);
    EXPECT_EQ(views[1].name, "left");
    EXPECT_EQ(views[6].name, "turntable-003");
    scene::SceneSpec spec;
    spec.camera.azimuthDeg = 30.0;
    spec.camera.elevationDeg = 10.0;
    spec.camera.zoom = 1.7;
    EXPECT_EQ(batch::viewSpec(spec, views[0]).camera, spec.camera);
    const scene::CameraSpec left = batch::viewSpec(spec, views[1]).camera;
    EXPECT_EQ(left.azimuthDeg, 90.0);
    EXPECT_EQ(left.elevationDeg, 0.0);
    EXPECT_EQ(left.zoom, 1.7); // framed as the preset frames
    EXPECT_EQ(batch::viewSpec(spec, views[2]).camera.elevationDeg, 90.0);
    EXPECT_EQ(batch::viewSpec(spec, views[5]).camera.azimuthDeg, 30.0 + 180.0);
    try {
        batch::parseViews("preset,lateral", 0, "--views");
        FAIL();
    } catch (const Error& e) {
        EXPECT_STREQ(e.what(), "--views preset,lateral: unknown view lateral (known: preset, "
                               "anterior, posterior, left, right, superior, inferior)");
    }
    EXPECT_THROW(batch::parseViews("left,left", 0, "--views"), Error);
    EXPECT_THROW(batch::parseViews("", 0, "--views"), Error);
}

TEST(CohortTest, TheStructuresAreTheLabelsThePresetNamesEachOnce)
{
    const scene::SceneSpec preset =
        scene::loadPreset(scene::findPreset("hippocampi-focus-context"));
    EXPECT_EQ(batch::structuresOf(preset),
              (std::vector<std::string>{"Hippocampus_L|Left-Hippocampus",
                                        "Hippocampus_R|Right-Hippocampus"}));

    io::LabelMap labels;
    labels.grid.dims = {4, 2, 1};
    labels.grid.worldFromVoxel = glm::dmat4(glm::dvec4(2, 0, 0, 0), glm::dvec4(0, 2, 0, 0),
                                            glm::dvec4(0, 0, 2.5, 0), glm::dvec4(0, 0, 0, 1));
    // 10 mm^3 a voxel
    labels.labels = {17, 17, 17, 53, 0, 0, 5, 5};
    io::LabelTable table;
    table.entries[17].name = "Left-Hippocampus";
    table.entries[53].name = "Right-Hippocampus";
    const auto volumes = batch::structureVolumes(
        {"Hippocampus_L|Left-Hippocampus", "Right-Hippocampus", "5", "9", "Amygdala"}, labels,
        &table);
    ASSERT_EQ(volumes.size(), 5u);
    EXPECT_DOUBLE_EQ(*volumes[0], 0.030);
    EXPECT_DOUBLE_EQ(*volumes[1], 0.010);
    EXPECT_DOUBLE_EQ(*volumes[2], 0.020);
    EXPECT_DOUBLE_EQ(*volumes[3], 0.0);   // an ID the map lacks: none of it
    EXPECT_FALSE(volumes[4].has_value()); // a name the table lacks: unknown
}

TEST(CohortTest, TheHashChangesWithEachInputAndOnlyThen)
{
    const fs::path dir = test::scratchDir("CohortTest.Hash");
    touch(dir / "v.nii", "volume");
    touch(dir / "l.nii", "labels");
    touch(dir / "l.nii.txt", "1 A\n");
    touch(dir / "p.json", "{}");
    touch(dir / "clip.stl", "solid");
    touch(dir / "map.csv", "0,#000000");
    scene::SceneSpec spec;
    spec.volume = dir / "v.nii";
    spec.labels = dir / "l.nii";
    spec.clip.objects = {scene::ClipObjectSpec::ofMesh(dir / "clip.stl")};
    spec.overlays.emplace_back();
    spec.overlays.back().file = dir / "v.nii";
    spec.overlays.back().colours = (dir / "map.csv").string();
    std::string last = batch::inputsHash(spec, dir / "p.json", "views=preset");
    EXPECT_EQ(batch::inputsHash(spec, dir / "p.json", "views=preset"), last);
    EXPECT_NE(batch::inputsHash(spec, dir / "p.json", "views=left"), last);
    // Each file the pictures are made from: the preset, the table beside the labels, the
    // volume, a clip mesh the preset names, an overlay's colour table.
    for (const auto& [file, text] :
         {std::pair{"p.json", "{ }"}, std::pair{"l.nii.txt", "1 B\n"}, std::pair{"v.nii", "volumE"},
          std::pair{"clip.stl", "solid x"}, std::pair{"map.csv", "0,#000001"}}) {
        touch(dir / file, text);
        const std::string now = batch::inputsHash(spec, dir / "p.json", "views=preset");
        EXPECT_NE(now, last) << file;
        last = now;
    }
    // Floats whose signs flip at every other place (a statistical map negated in part): the
    // sign bits are the top bits of 8-byte words.
    std::vector<float> values(64);
    for (std::size_t i = 0; i < values.size(); ++i) values[i] = float(i + 1);
    const auto writeValues = [&] {
        std::ofstream(dir / "v.nii", std::ios::binary)
            .write(reinterpret_cast<const char*>(values.data()),
                   std::streamsize(values.size() * sizeof(float)));
    };
    writeValues();
    const std::string positive = batch::inputsHash(spec, dir / "p.json", "views=preset");
    for (std::size_t i = 1; i < values.size(); i += 2) values[i] = -values[i];
    writeValues();
    EXPECT_NE(batch::inputsHash(spec, dir / "p.json", "views=preset"), positive);
}

TEST(CohortTest, RecordsReadBackAndAReportJoinsThem)
{
    const fs::path dir = test::scratchDir("CohortTest.Records");
    fs::remove_all(dir);
    batch::SubjectRecord ok;
    ok.subject = "sub-2";
    ok.ok = true;
    ok.inputsHash = "abc";
    ok.views = {"preset"};
    ok.volumesMl = {3.5, std::nullopt};
    ok.renderedAt = batch::utcNow();
    batch::writeRecord(dir, ok);
    batch::SubjectRecord failed;
    failed.subject = "sub-10";
    failed.error = "v.nii: truncated";
    failed.inputsHash = "def";
    batch::writeRecord(dir, failed);

    const auto again = batch::readRecord(dir, "sub-2");
    ASSERT_TRUE(again.has_value());
    EXPECT_TRUE(again->ok);
    EXPECT_EQ(again->views, ok.views);
    EXPECT_EQ(again->volumesMl, ok.volumesMl);
    EXPECT_EQ(again->inputsHash, "abc");
    const auto bad = batch::readRecord(dir, "sub-10");
    ASSERT_TRUE(bad.has_value());
    EXPECT_FALSE(bad->ok);
    EXPECT_EQ(bad->error, "v.nii: truncated");
    EXPECT_FALSE(batch::readRecord(dir, "sub-3").has_value());
    touch(dir / "sub-3" / "subject.json", "{ not json");
    EXPECT_FALSE(batch::readRecord(dir, "sub-3").has_value());

    EXPECT_THROW(batch::writeCohortReport(dir), Error); // no batch.json
    batch::writeBatchInfo(dir, {"p", {"preset"}, {"A", "B"}});
    EXPECT_EQ(batch::writeCohortReport(dir), 2);
    std::ifstream in(dir / "index.html");
    const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // By subject, "sub-2" before "sub-10"; the failed one with its error.
    const std::size_t two = html.find("data-subject=\"sub-2\"");
    const std::size_t ten = html.find("data-subject=\"sub-10\"");
    ASSERT_NE(two, std::string::npos);
    ASSERT_NE(ten, std::string::npos);
    EXPECT_LT(two, ten);
    EXPECT_NE(html.find("v.nii: truncated"), std::string::npos);
}

TEST(CohortTest, ABidsFolderGivesEachSubjectsT1wAndSegmentation)
{
    const fs::path dir = test::scratchDir("CohortTest.Bids");
    fs::remove_all(dir);
    touch(dir / "sub-01/anat/sub-01_desc-preproc_T1w.nii.gz");
    touch(dir / "sub-01/anat/sub-01_space-MNI_desc-preproc_T1w.nii.gz");
    touch(dir / "sub-01/anat/sub-01_space-MNI_dseg.nii.gz");
    touch(dir / "sub-01/anat/sub-01_dseg.nii.gz");
    touch(dir / "sub-02/mri/T1.mgz");
    touch(dir / "sub-02/mri/aparc+aseg.mgz");
    touch(dir / "sub-10/anat/sub-10_T1w.nii.gz");
    touch(dir / "sub-11/anat/sub-11_T1w.nii.gz");
    touch(dir / "sub-11/anat/sub-11_desc-aseg_dseg.nii.gz");
    touch(dir / "desc-aseg_dseg.tsv", "index\tname\n17\tLeft-Hippocampus\n");
    touch(dir / "dataset_description.json");
    const std::vector<Subject> subjects = batch::findBidsSubjects(dir);
    ASSERT_EQ(subjects.size(), 4u);
    EXPECT_EQ(subjects[0].id, "sub-01");
    EXPECT_EQ(subjects[0].volume.filename(), "sub-01_desc-preproc_T1w.nii.gz");
    EXPECT_EQ(subjects[0].labels.filename(), "sub-01_dseg.nii.gz");
    EXPECT_EQ(subjects[1].volume, dir / "sub-02/mri/T1.mgz");
    EXPECT_EQ(subjects[1].labels, dir / "sub-02/mri/aparc+aseg.mgz");
    EXPECT_TRUE(subjects[1].problem.empty());
    EXPECT_EQ(subjects[2].id, "sub-10");
    EXPECT_NE(subjects[2].problem.find("no segmentation"), std::string::npos);
    // The dataset's table for every subject's segmentation of that kind (BIDS inheritance).
    EXPECT_EQ(subjects[3].labelTable, dir / "desc-aseg_dseg.tsv");
    EXPECT_TRUE(subjects[0].labelTable.empty());
    EXPECT_THROW(batch::findBidsSubjects(dir / "sub-01"), Error);
}

} // namespace
