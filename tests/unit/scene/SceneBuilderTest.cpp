// Building scenes without GL: what a spec builds, the progress a build reports, cancellation,
// re-use of what did not change, and errors that name the part of the spec at fault.

#include "SceneTestData.h"

#include "volclip/io/Mesh.h"
#include "volclip/io/Phantom.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"
#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <thread>
#include <vector>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

class SceneBuilderTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = test::scratchDir(std::string("SceneBuilderTest-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        files_ = test::writePhantomFiles(dir_);
        spec_.volume = files_.volume;
        spec_.labels = files_.labels;
        spec_.render.size = {64, 64};
        spec_.clip.objects = {
            scene::ClipObjectSpec::ofLabels({8}),
            scene::ClipObjectSpec::ofShape(segmentation::Shape::parse("sphere:0,0,0,12"))};
        spec_.clip.technique = render::ClipTechnique::VoxelDistance;
        spec_.tags.enabled = true;
        spec_.tags.labels = {1, 8, 9};
        spec_.fade.labels = {9};
    }

    fs::path dir_;
    test::PhantomFiles files_;
    scene::SceneSpec spec_;
};

/// Every report a build makes.
struct Report {
    std::string stage;
    double fraction;
};

TEST_F(SceneBuilderTest, ASpecBuildsWhatItSays)
{
    const scene::Scene built = scene::build(spec_);
    ASSERT_TRUE(built.volume);
    EXPECT_EQ(built.volume->grid.dims, glm::ivec3(48));
    EXPECT_EQ(built.volumeName, files_.volume.string());
    ASSERT_EQ(built.clips.objects.size(), 2u);
    for (const render::ClipObject& object : built.clips.objects) {
        EXPECT_EQ(object.technique, render::ClipTechnique::VoxelDistance);
        ASSERT_TRUE(object.mesh);
        ASSERT_TRUE(object.volume) << "a voxel technique's object has a clip volume";
        EXPECT_TRUE(object.volume->distance);
    }
    ASSERT_TRUE(built.tags.tags);
    EXPECT_EQ(built.tags.styles.size(), 3u);
    EXPECT_EQ(built.tags.styles[1].name, "Hippocampus_L")
        << "names from the table beside the labels";
    EXPECT_FALSE(built.fade.empty());
    ASSERT_TRUE(built.labelMap);
    ASSERT_TRUE(built.labelTable);
    EXPECT_EQ(built.settings.size, glm::ivec2(64, 64));
    EXPECT_TRUE(built.warnings.empty());
}

TEST_F(SceneBuilderTest, AVolumeWithoutLabelsReportsNoStageOfReadingALabelMap)
{
    std::vector<std::string> stages;
    scene::Progress progress;
    progress.report = [&](std::string_view stage, double) { stages.emplace_back(stage); };
    scene::SceneSpec spec;
    spec.volume = spec_.volume;
    scene::build(spec, progress);
    ASSERT_FALSE(stages.empty());
    EXPECT_EQ(stages.front(), "reading the volume");
    EXPECT_EQ(std::find(stages.begin(), stages.end(), "reading the label map"), stages.end());
    EXPECT_EQ(stages.back(), "done");
}

TEST_F(SceneBuilderTest, ProgressGrowsFromZeroToOneThroughNamedStages)
{
    std::vector<Report> reports;
    scene::Progress progress;
    progress.report = [&](std::string_view stage, double fraction) {
        reports.push_back({std::string(stage), fraction});
    };
    scene::build(spec_, progress);
    ASSERT_GE(reports.size(), 6u);
    EXPECT_EQ(reports.front().stage, "reading the volume");
    EXPECT_EQ(reports.front().fraction, 0.0);
    EXPECT_EQ(reports.back().stage, "done");
    EXPECT_EQ(reports.back().fraction, 1.0);
    std::vector<std::string> stages;
    for (std::size_t i = 0; i < reports.size(); ++i) {
        stages.push_back(reports[i].stage);
        if (i > 0) {
            EXPECT_GE(reports[i].fraction, reports[i - 1].fraction) << reports[i].stage;
        }
        EXPECT_LE(reports[i].fraction, 1.0);
    }
    for (const std::string stage : {"reading the label map", "clip object 1 of 2",
                                    "clip object 2 of 2", "tagging the labels", "fading"})
        EXPECT_NE(std::find(stages.begin(), stages.end(), stage), stages.end()) << stage;
    // The clip objects' stages lie inside the clip stage's share, after the label map.
    const auto at = [&](const std::string& stage) {
        return std::find_if(reports.begin(), reports.end(),
                            [&](const Report& r) { return r.stage == stage; })
            ->fraction;
    };
    EXPECT_GT(at("clip object 2 of 2"), at("clip object 1 of 2"));
    EXPECT_GT(at("clip object 1 of 2"), at("reading the label map"));
    EXPECT_LT(at("clip object 2 of 2"), at("tagging the labels"));
}

TEST_F(SceneBuilderTest, ARebuildOfOnePartReportsItsOwnWorkFromZeroToOne)
{
    scene::SceneBuilder builder;
    builder.build(spec_);
    spec_.clip.technique = render::ClipTechnique::VoxelBinary;
    std::vector<Report> reports;
    scene::Progress progress;
    progress.report = [&](std::string_view stage, double fraction) {
        reports.push_back({std::string(stage), fraction});
    };
    builder.build(spec_, progress);
    ASSERT_GE(reports.size(), 3u);
    // Reading and merging are skipped: the bar starts with the clip objects, at 0.
    EXPECT_EQ(reports.front().stage, "building the clip objects");
    EXPECT_EQ(reports.front().fraction, 0.0);
    EXPECT_EQ(reports.back().stage, "done");
    EXPECT_EQ(reports.back().fraction, 1.0);
    for (std::size_t i = 1; i < reports.size(); ++i)
        EXPECT_GE(reports[i].fraction, reports[i - 1].fraction) << reports[i].stage;
    // The second clip object starts halfway through the work there is, not after the skipped
    // reading (0.4 of a whole build) and half the clip share.
    const auto second = std::find_if(reports.begin(), reports.end(), [](const Report& r) {
        return r.stage == "clip object 2 of 2";
    });
    ASSERT_NE(second, reports.end());
    EXPECT_LT(second->fraction, 0.5);
    EXPECT_GT(second->fraction, 0.1);
}

TEST_F(SceneBuilderTest, ClipObjectsMovedBetweenDepthTechniquesKeepTheirMeshes)
{
    scene::SceneBuilder builder;
    spec_.clip.technique = render::ClipTechnique::DepthPeel;
    const scene::Scene peel = builder.build(spec_);
    spec_.clip.technique = render::ClipTechnique::DepthPair;
    spec_.clip.objects[1].technique = render::ClipTechnique::DepthSingle;
    const scene::Scene pair = builder.build(spec_);
    EXPECT_EQ(builder.counts().clipBuilds, 1);
    ASSERT_EQ(pair.clips.objects.size(), 2u);
    EXPECT_EQ(pair.clips.objects[0].technique, render::ClipTechnique::DepthPair);
    EXPECT_EQ(pair.clips.objects[1].technique, render::ClipTechnique::DepthSingle);
    EXPECT_EQ(pair.clips.objects[0].mesh, peel.clips.objects[0].mesh);
    // A voxel technique needs clip volumes: built.
    spec_.clip.objects[1].technique = render::ClipTechnique::VoxelBinary;
    const scene::Scene voxel = builder.build(spec_);
    EXPECT_EQ(builder.counts().clipBuilds, 2);
    EXPECT_TRUE(voxel.clips.objects[1].volume);
    EXPECT_FALSE(voxel.clips.objects[0].volume);
}

TEST_F(SceneBuilderTest, AWindowGivenIsTheScenesWindowWhateverTheSpecSays)
{
    scene::SceneBuilder builder;
    spec_.tf.window = 100.0;
    spec_.tf.level = 50.0;
    scene::SceneInputs inputs;
    const scene::Scene ofSpec = builder.build(spec_);
    EXPECT_DOUBLE_EQ(ofSpec.window.high - ofSpec.window.low, 100.0);
    inputs.window = render::Window{10.0, 30.0};
    const scene::Scene given = builder.build(spec_, inputs);
    EXPECT_TRUE(given.window == *inputs.window);
    // The transfer function's preset lies over it, not over the spec's window.
    EXPECT_TRUE(given.tf.points ==
                render::transferFunctionPreset(spec_.tf.preset, *inputs.window).points);
    // Tags lie over it: they are built again, the files are not read again.
    EXPECT_EQ(builder.counts().tagBuilds, 2);
    EXPECT_EQ(builder.counts().volumeReads, 1);
}

TEST_F(SceneBuilderTest, ACancelledBuildThrowsAndLeavesTheBuilderAsItWas)
{
    scene::SceneBuilder builder;
    std::atomic<bool> cancel{false};
    scene::Progress progress;
    progress.cancel = &cancel;
    // Cancelled from another thread while the first clip object builds.
    progress.report = [&](std::string_view stage, double) {
        if (stage == "clip object 1 of 2") std::thread([&] { cancel = true; }).join();
    };
    EXPECT_THROW(builder.build(spec_, progress), scene::Cancelled);
    EXPECT_EQ(builder.counts().volumeReads, 0) << "nothing of a cancelled build is kept";
    EXPECT_EQ(builder.counts().clipBuilds, 0);
    cancel = false;
    progress.report = nullptr;
    const scene::Scene built = builder.build(spec_, progress);
    EXPECT_EQ(built.clips.objects.size(), 2u);
    EXPECT_EQ(builder.counts().volumeReads, 1);
    // Cancelled before it starts.
    cancel = true;
    EXPECT_THROW(builder.build(spec_, progress), scene::Cancelled);
    const scene::Cancelled cancelled;
    EXPECT_EQ(dynamic_cast<const Error*>(static_cast<const std::exception*>(&cancelled)), nullptr)
        << "a cancelled build is not bad input";
}

TEST_F(SceneBuilderTest, ANewCameraOrClipTransformRebuildsNothing)
{
    scene::SceneBuilder builder;
    const scene::Scene first = builder.build(spec_);
    const scene::SceneBuilder::Counts once = builder.counts();
    EXPECT_EQ(once.volumeReads, 1);
    EXPECT_EQ(once.labelReads, 1);
    EXPECT_EQ(once.clipBuilds, 1);
    EXPECT_EQ(once.tagBuilds, 1);
    EXPECT_EQ(once.fadeBuilds, 1);

    scene::SceneSpec moved = spec_;
    moved.camera.azimuthDeg = 60.0;
    moved.camera.zoom = 2.0;
    moved.render.size = {32, 48};
    moved.clip.translateMm = {5.0, 0.0, 0.0};
    moved.clip.rotateDeg = {0.0, 0.0, 45.0};
    moved.clip.mode = render::ClipMode::Probe;
    moved.clip.planes = {{{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}};
    const scene::Scene second = builder.build(moved);
    EXPECT_EQ(builder.counts().volumeReads, 1);
    EXPECT_EQ(builder.counts().clipBuilds, 1);
    EXPECT_EQ(builder.counts().tagBuilds, 1);
    EXPECT_EQ(builder.counts().fadeBuilds, 1);
    EXPECT_EQ(second.volume, first.volume) << "the same volume, not a copy";
    EXPECT_EQ(second.clips.objects[0].volume, first.clips.objects[0].volume);
    EXPECT_EQ(second.tags.tags, first.tags.tags);
    // ... and what changed is as a build from nothing makes it.
    const scene::Scene fresh = scene::build(moved);
    EXPECT_EQ(second.camera.azimuthDeg, 60.0);
    EXPECT_EQ(second.settings.size, glm::ivec2(32, 48));
    EXPECT_EQ(second.clips.mode, render::ClipMode::Probe);
    EXPECT_EQ(second.clips.planes, fresh.clips.planes);
    EXPECT_EQ(second.clips.objects[0].worldFromObject, fresh.clips.objects[0].worldFromObject);
    EXPECT_NE(second.clips.objects[0].worldFromObject, first.clips.objects[0].worldFromObject);
    EXPECT_EQ(second.camera.eyeWorld(), fresh.camera.eyeWorld());
}

TEST_F(SceneBuilderTest, EachPartIsRebuiltWhenWhatItIsMadeOfChanges)
{
    scene::SceneBuilder builder;
    builder.build(spec_);
    scene::SceneSpec next = spec_;
    next.clip.technique = render::ClipTechnique::DepthPeel;
    const scene::Scene depth = builder.build(next);
    EXPECT_EQ(builder.counts().clipBuilds, 2);
    EXPECT_EQ(builder.counts().tagBuilds, 1) << "tags do not depend on the clip technique";
    EXPECT_FALSE(depth.clips.objects[0].volume) << "depth-peel needs no clip volume";

    next.tags.labels = {1, 9};
    EXPECT_EQ(builder.build(next).tags.styles.size(), 2u);
    EXPECT_EQ(builder.counts().tagBuilds, 2);
    EXPECT_EQ(builder.counts().clipBuilds, 2);

    next.fade.widthMm = 4.0f;
    builder.build(next);
    EXPECT_EQ(builder.counts().fadeBuilds, 2);
    EXPECT_EQ(builder.counts().tagBuilds, 2);

    // The window changes the tags' preset transfer functions: they are rebuilt.
    next.tf.window = 300.0;
    builder.build(next);
    EXPECT_EQ(builder.counts().tagBuilds, 3);
    EXPECT_EQ(builder.counts().clipBuilds, 2);

    // Another volume: everything.
    fs::create_directories(dir_ / "other");
    const test::PhantomFiles other = test::writePhantomFiles(dir_ / "other");
    next.volume = other.volume;
    builder.build(next);
    EXPECT_EQ(builder.counts().volumeReads, 2);
    EXPECT_EQ(builder.counts().clipBuilds, 3);
    EXPECT_EQ(builder.counts().tagBuilds, 4);
    EXPECT_EQ(builder.counts().fadeBuilds, 3);
}

TEST_F(SceneBuilderTest, ErrorsNameThePartOfTheSpec)
{
    const auto fieldOf = [](const scene::SceneSpec& spec) -> std::string {
        try {
            scene::build(spec);
        } catch (const scene::SpecError& e) {
            return e.field();
        } catch (const std::exception& e) {
            return std::string("not a SpecError: ") + e.what();
        }
        return "accepted";
    };
    scene::SceneSpec noLabels = spec_;
    noLabels.labels.clear();
    noLabels.tags = {};
    noLabels.fade = {};
    EXPECT_EQ(fieldOf(noLabels), "clip.objects[0].labels");
    scene::SceneSpec untagged = spec_;
    untagged.tags.unclipped = {2};
    EXPECT_EQ(fieldOf(untagged), "tags.unclipped");
    scene::SceneSpec styled = spec_;
    styled.tags.styles = {scene::TagStyleSpec{{1}}, scene::TagStyleSpec{{4}}};
    EXPECT_EQ(fieldOf(styled), "tags.styles[1]");
    scene::SceneSpec up = spec_;
    up.camera.viewUp = {0.0, 2.0, 0.0};
    EXPECT_EQ(fieldOf(up), "camera.view_up");
    scene::SceneSpec planes = spec_;
    planes.clip.planes.assign(render::kMaxClipPlanes + 1, render::ClipPlane{});
    EXPECT_EQ(fieldOf(planes), "clip.planes");
    scene::SceneSpec windowed = spec_;
    windowed.tf.points = render::TransferFunction{{{0.0, glm::dvec3(1.0), 0.5}}};
    windowed.tf.window = 100.0;
    EXPECT_EQ(fieldOf(windowed), "transfer_function.window");
    // Bad files stay plain errors naming the file.
    scene::SceneSpec missing = spec_;
    missing.volume = dir_ / "absent.nii.gz";
    try {
        scene::build(missing);
        FAIL() << "accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("absent.nii.gz"), std::string::npos) << e.what();
    }
}

TEST_F(SceneBuilderTest, AClipObjectOutsideTheVolumeIsAWarning)
{
    spec_.clip.objects = {
        scene::ClipObjectSpec::ofShape(segmentation::Shape::parse("sphere:900,900,900,5"))};
    scene::SceneBuilder builder;
    const scene::Scene built = builder.build(spec_);
    ASSERT_EQ(built.warnings.size(), 1u);
    EXPECT_EQ(built.warnings[0], "clip object shape sphere:900,900,900,5 lies outside the volume");
    // Moved into the volume without a rebuild: no warning; moved out again: the warning again.
    spec_.clip.translateMm = glm::dvec3(-900.0);
    EXPECT_TRUE(builder.build(spec_).warnings.empty());
    spec_.clip.translateMm = glm::dvec3(0.0);
    EXPECT_EQ(builder.build(spec_).warnings.size(), 1u);
    EXPECT_EQ(builder.counts().clipBuilds, 1);
}

} // namespace

TEST_F(SceneBuilderTest, DataInMemoryStandsForTheFilesAndIsReused)
{
    // The phantom's volume and labels as objects, the spec's paths pointing nowhere.
    const io::Phantom phantom = io::makePhantom(48);
    scene::SceneInputs inputs;
    inputs.volume = std::make_shared<const io::Volume>(io::readVolume(files_.volume));
    inputs.volumeName = "my volume";
    inputs.labels = std::make_shared<const io::LabelMap>(io::readLabelMap(files_.labels));
    inputs.labelTable = phantom.table;
    scene::SceneSpec spec = spec_;
    spec.volume = dir_ / "not-there.nii.gz";
    spec.labels = dir_ / "not-there-either.nii.gz";
    scene::SceneBuilder builder;
    const scene::Scene fromMemory = builder.build(spec, inputs);
    const scene::Scene fromFiles = scene::build(spec_);
    EXPECT_EQ(fromMemory.volume, inputs.volume) << "the object itself, not a copy";
    EXPECT_EQ(fromMemory.volumeName, "my volume");
    EXPECT_EQ(fromMemory.labelMap, inputs.labels);
    EXPECT_EQ(fromMemory.window.low, fromFiles.window.low);
    EXPECT_EQ(fromMemory.window.high, fromFiles.window.high);
    ASSERT_EQ(fromMemory.clips.objects.size(), fromFiles.clips.objects.size());
    EXPECT_EQ(fromMemory.clips.objects[0].volume->values,
              fromFiles.clips.objects[0].volume->values);
    EXPECT_EQ(fromMemory.tags.styles[1].name, "Hippocampus_L") << "names from the given table";
    EXPECT_EQ(builder.counts().volumeReads, 0);
    EXPECT_EQ(builder.counts().labelReads, 0);
    // The same objects again: nothing rebuilt; another volume object: rebuilt.
    spec.camera.azimuthDeg = 40.0;
    builder.build(spec, inputs);
    EXPECT_EQ(builder.counts().clipBuilds, 1);
    EXPECT_EQ(builder.counts().tagBuilds, 1);
    inputs.volume = std::make_shared<const io::Volume>(*inputs.volume);
    builder.build(spec, inputs);
    EXPECT_EQ(builder.counts().clipBuilds, 2);
    // Without the label map in memory, the spec's (missing) file is read: an error naming it.
    inputs.labels.reset();
    EXPECT_THROW(builder.build(spec, inputs), Error);
}

TEST_F(SceneBuilderTest, AMeshInMemoryClipsLikeItsFileAndCannotBeSaved)
{
    const segmentation::Shape sphere = segmentation::Shape::parse("sphere:0,0,0,12");
    const auto mesh = std::make_shared<const io::Mesh>(sphere.mesh(48));
    const fs::path file = dir_ / "sphere.ply";
    io::writeMesh(*mesh, file);
    scene::SceneSpec spec = spec_;
    spec.clip.objects = {scene::ClipObjectSpec::ofMesh(mesh, "mesh array")};
    scene::SceneBuilder builder;
    const scene::Scene fromMemory = builder.build(spec);
    ASSERT_EQ(fromMemory.clips.objects.size(), 1u);
    EXPECT_EQ(fromMemory.clips.objects[0].mesh, mesh) << "the object itself, not a copy";
    EXPECT_EQ(spec.clip.objects[0].describe(), "mesh mesh array");

    spec.clip.objects = {scene::ClipObjectSpec::ofMesh(file)};
    const scene::Scene fromFile = scene::build(spec);
    EXPECT_EQ(fromMemory.clips.objects[0].volume->values, fromFile.clips.objects[0].volume->values)
        << "the same clip volume as the mesh read from its file";

    // The same mesh object again rebuilds nothing; a new one (even equal) rebuilds.
    spec.clip.objects = {scene::ClipObjectSpec::ofMesh(mesh, "mesh array")};
    builder.build(spec);
    EXPECT_EQ(builder.counts().clipBuilds, 1);
    spec.clip.objects = {
        scene::ClipObjectSpec::ofMesh(std::make_shared<const io::Mesh>(*mesh), "mesh array")};
    builder.build(spec);
    EXPECT_EQ(builder.counts().clipBuilds, 2);
    EXPECT_THROW(scene::presetText(spec, dir_ / "saved.json"), Error)
        << "a preset cannot name a mesh in memory";

    // A mesh with a hole is refused, naming it.
    io::Mesh open = *mesh;
    open.triangles.pop_back();
    spec.clip.objects = {
        scene::ClipObjectSpec::ofMesh(std::make_shared<const io::Mesh>(open), "open mesh")};
    try {
        builder.build(spec);
        FAIL() << "an open mesh clipped";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("open mesh"), std::string::npos) << e.what();
    }
}

TEST(SceneBuilderInputsTest, ALongVolumeInMemoryIsDownsampledAsAFileIs)
{
    // 2100 voxels along x: more than the 2048 every GPU's 3D textures hold.
    auto volume = std::make_shared<io::Volume>();
    volume->grid.dims = glm::ivec3(2100, 3, 3);
    volume->stored.assign(std::size_t(2100) * 9, 1000);
    volume->maxValue = 1000.0;
    scene::SceneInputs inputs;
    inputs.volume = volume;
    inputs.volumeName = "long array";
    scene::SceneSpec spec;
    spec.render.size = {8, 8};
    scene::SceneBuilder builder;
    const scene::Scene built = builder.build(spec, inputs);
    EXPECT_LE(built.volume->grid.dims.x, scene::kMaxVolumeSide);
    EXPECT_EQ(volume->grid.dims.x, 2100) << "the volume given is left as it is";
    ASSERT_EQ(built.warnings.size(), 1u);
    EXPECT_NE(built.warnings[0].find("long array has 2100x3x3 voxels"), std::string::npos)
        << built.warnings[0];
}
