// The spec layer: label selections (IDs, ranges, names) parsed without a file and resolved
// against the scene's label table, and validate(), which names the spec field of each problem.

#include "SceneTestData.h"

#include "volclip/io/Phantom.h"
#include "volclip/scene/LabelSelection.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"

#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

// The phantom's labels (labels.nii.txt beside its label map).
constexpr std::uint16_t kSkin = 1;
constexpr std::uint16_t kHippocampusL = 8;
constexpr std::uint16_t kHippocampusR = 9;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

io::LabelTable phantomTable()
{
    return io::makePhantom(16).table;
}

/// The SpecError `run` throws.
template <class Run>
scene::SpecError specErrorOf(Run run)
{
    try {
        run();
    } catch (const scene::SpecError& e) {
        return e;
    }
    ADD_FAILURE() << "no SpecError";
    return scene::SpecError("", "");
}

TEST(LabelSelectionTest, IdsRangesAndNamesAreToldApartWithoutATable)
{
    const scene::LabelSelection selection =
        scene::parseLabelSelection("41-43, Left-Hippocampus,7,3rd-Ventricle", "--clip-labels");
    EXPECT_EQ(selection.ids, (scene::LabelIds{7, 41, 42, 43}));
    EXPECT_EQ(selection.names, (std::vector<std::string>{"Left-Hippocampus", "3rd-Ventricle"}));
    EXPECT_EQ(scene::parseLabelSelection("37,38", "x").names.size(), 0u);
    // Malformed IDs and empty names name what was given.
    try {
        scene::parseLabelSelection("5-2", "--clip-labels");
        ADD_FAILURE() << "a backward range parsed";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("--clip-labels 5-2"), std::string::npos) << e.what();
    }
    EXPECT_THROW(scene::parseLabelSelection("Skin,,Skull", "--tag-labels"), Error);
}

TEST(LabelSelectionTest, NamesResolveAgainstTheTableWithSuggestionsForMisspellings)
{
    const io::LabelTable table = phantomTable();
    EXPECT_EQ(scene::resolveLabels({{1}, {"hippocampus_r", "Hippocampus_L"}}, &table, "f", "m"),
              (scene::LabelIds{1, kHippocampusL, kHippocampusR}));
    const scene::SpecError misspelt = specErrorOf([&] {
        scene::resolveLabels({{}, {"Hipocampus_L"}}, &table, "clip.objects[0].labels", "m");
    });
    EXPECT_EQ(misspelt.field(), "clip.objects[0].labels");
    EXPECT_NE(misspelt.problem().find("closest: Hippocampus_L"), std::string::npos)
        << misspelt.problem();
    const scene::SpecError noTable = specErrorOf([&] {
        scene::resolveLabels({{}, {"Skin"}}, nullptr, "tags.labels", "lab.nii.gz");
    });
    EXPECT_EQ(noTable.field(), "tags.labels");
    EXPECT_NE(noTable.problem().find("no label table beside lab.nii.gz"), std::string::npos);
}

TEST(ValidateTest, EachProblemNamesItsField)
{
    scene::SceneSpec spec;
    spec.clip.objects.push_back(scene::ClipObjectSpec::ofLabels({3}));
    scene::SpecError e = specErrorOf([&] { scene::validate(spec, false); });
    EXPECT_EQ(e.field(), "clip.objects[0].labels");
    EXPECT_EQ(e.needed(), "labels");
    EXPECT_NO_THROW(scene::validate(spec, true));

    spec.clip.objects.assign(
        render::kMaxClipObjects + 1,
        scene::ClipObjectSpec::ofShape(segmentation::Shape::parse("sphere:0,0,0,5")));
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, true); }).field(), "clip.objects");

    spec = {};
    spec.clip.planes.push_back({{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}});
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, true); }).field(), "clip.planes[0]");

    spec = {};
    spec.tags.enabled = true;
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, false); }).field(), "tags");
    spec = {};
    spec.fade.labels = {2};
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, false); }).field(), "fade.labels");
    spec = {};
    spec.moreLabels = {"lesion.nii.gz"};
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, false); }).field(), "more_labels");
    spec = {};
    spec.tf.points = render::TransferFunction{};
    spec.tf.window = 100.0;
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, true); }).field(),
              "transfer_function.window");
    spec.tf.window.reset();
    spec.tf.level = 50.0;
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, true); }).field(), "transfer_function.level")
        << "the field given is the one named";
}

TEST(ValidateTest, EverySpecItAcceptsAtTheBoundsSavesAndLoadsBackEqual)
{
    // The bounds of validate are a preset's: what a front end accepts, a preset holds.
    const fs::path file = test::scratchDir("SpecBounds") / "bounds.json";
    // Overlays name a file that a preset finds.
    const fs::path overlayFile = file.parent_path() / "overlay.nii.gz";
    test::writeLabelMapFile(io::makePhantom(8).labels, overlayFile);
    const auto overlay = [&](scene::SceneSpec& s) -> scene::OverlaySpec& {
        s.overlays.push_back(scene::OverlaySpec{overlayFile});
        return s.overlays.back();
    };
    const std::vector<std::function<void(scene::SceneSpec&)>> cases = {
        [](scene::SceneSpec& s) { s.render.stepVoxels = 0.01f; },
        [](scene::SceneSpec& s) { s.render.stepVoxels = 8.0f; },
        [](scene::SceneSpec& s) { s.camera.azimuthDeg = -3600.0; },
        [](scene::SceneSpec& s) { s.camera.zoom = 1e-3; },
        [](scene::SceneSpec& s) { s.camera.zoom = 1e3; },
        [](scene::SceneSpec& s) { s.tf.window = 1e-9; },
        [](scene::SceneSpec& s) { s.tf.level = -1e30; },
        [](scene::SceneSpec& s) {
            s.clip.objects = {scene::ClipObjectSpec::ofShape(
                volclip::segmentation::Shape::parse("sphere:0,0,0,5"))};
            s.clip.overlayOpacity = 0.01f;
        },
        [&](scene::SceneSpec& s) {
            scene::OverlaySpec& o = overlay(s);
            o.low = 0.0f;
            o.high = 0.0f;
        },
        [&](scene::SceneSpec& s) {
            scene::OverlaySpec& o = overlay(s);
            o.low = 1e30f;
            o.high = 1e30f;
        },
        [&](scene::SceneSpec& s) {
            scene::OverlaySpec& o = overlay(s);
            o.low = 0.01f;
            o.high = 0.01f;
            o.opacity = 0.0f;
            o.frame = std::numeric_limits<int>::max();
        },
        [&](scene::SceneSpec& s) {
            for (int i = 0; i < render::kMaxOverlays; ++i) overlay(s).opacity = 1.0f;
            s.render.colourBar = true;
        },
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        scene::SceneSpec spec;
        cases[i](spec);
        ASSERT_NO_THROW(scene::validate(spec, false)) << "case " << i;
        scene::savePreset(spec, file);
        scene::SceneSpec loaded;
        ASSERT_NO_THROW(loaded = scene::loadPreset(file)) << "case " << i;
        EXPECT_TRUE(loaded.render == spec.render && loaded.camera == spec.camera &&
                    loaded.tf == spec.tf &&
                    loaded.clip.overlayOpacity == spec.clip.overlayOpacity &&
                    loaded.overlays == spec.overlays)
            << "case " << i;
    }
}

TEST(ValidateTest, ValuesOutOfRangeNameTheirPresetKeys)
{
    // Each change of a valid spec, and the field it must be refused for.
    const std::vector<std::pair<std::string, std::function<void(scene::SceneSpec&)>>> cases = {
        {"transfer_function.window", [](scene::SceneSpec& s) { s.tf.window = 0.0; }},
        {"transfer_function.window", [](scene::SceneSpec& s) { s.tf.window = -40.0; }},
        {"transfer_function.window", [](scene::SceneSpec& s) { s.tf.window = kInfinity; }},
        {"transfer_function.level", [](scene::SceneSpec& s) { s.tf.level = kNaN; }},
        {"render.step", [](scene::SceneSpec& s) { s.render.stepVoxels = 0.005f; }},
        {"render.step", [](scene::SceneSpec& s) { s.render.stepVoxels = 9.0f; }},
        {"render.step", [](scene::SceneSpec& s) { s.render.stepVoxels = float(kNaN); }},
        {"camera.azimuth", [](scene::SceneSpec& s) { s.camera.azimuthDeg = kNaN; }},
        {"camera.azimuth", [](scene::SceneSpec& s) { s.camera.azimuthDeg = 4000.0; }},
        {"camera.elevation", [](scene::SceneSpec& s) { s.camera.elevationDeg = 120.0; }},
        {"camera.zoom", [](scene::SceneSpec& s) { s.camera.zoom = 0.0; }},
        {"camera.zoom", [](scene::SceneSpec& s) { s.camera.zoom = 2000.0; }},
        {"clip.resolution", [](scene::SceneSpec& s) { s.clip.resolution = 2048; }},
        {"clip.smooth_iterations", [](scene::SceneSpec& s) { s.clip.smoothIterations = -1; }},
        {"clip.decimate", [](scene::SceneSpec& s) { s.clip.decimate = 0.0001; }},
        {"clip.decimate", [](scene::SceneSpec& s) { s.clip.decimate = 1.5; }},
        {"clip.peel_layers", [](scene::SceneSpec& s) { s.clip.peelLayers = 1; }},
        {"fade.width_mm", [](scene::SceneSpec& s) { s.fade.widthMm = 5.0f; }},
        {"fade.context", [](scene::SceneSpec& s) { s.fade.context = 0.5f; }},
        {"fade.resolution", [](scene::SceneSpec& s) { s.fade.resolution = 64; }},
    };
    EXPECT_NO_THROW(scene::validate(scene::SceneSpec{}, false));
    for (const auto& [field, change] : cases) {
        scene::SceneSpec spec;
        change(spec);
        const scene::SpecError e = specErrorOf([&] { scene::validate(spec, true); });
        EXPECT_EQ(e.field(), field) << e.what();
        EXPECT_FALSE(e.problem().empty()) << field;
    }
    // Fading's options need its labels, which the error names as needed; with labels they are
    // fine.
    scene::SceneSpec fade;
    fade.fade.widthMm = 5.0f;
    EXPECT_EQ(specErrorOf([&] { scene::validate(fade, true); }).needed(), "fade.labels");
    fade.fade.labels = {2};
    EXPECT_NO_THROW(scene::validate(fade, true));

    // The bounds themselves are in, as a preset or a flag gives them (the step is a float).
    scene::SceneSpec bounds;
    bounds.render.stepVoxels = float(0.01);
    bounds.camera.elevationDeg = -90.0;
    bounds.clip.resolution = 1024;
    bounds.clip.decimate = 0.001;
    bounds.clip.peelLayers = 64;
    bounds.tf.window = 1e-9;
    bounds.tf.level = -1e30;
    EXPECT_NO_THROW(scene::validate(bounds, false));
    bounds.render.stepVoxels = 8.0f;
    bounds.clip.smoothIterations = 1000;
    bounds.clip.decimate = 0.0;
    bounds.clip.peelLayers = 2;
    EXPECT_NO_THROW(scene::validate(bounds, false));
    // The value shows in the message as it was written.
    scene::SceneSpec step;
    step.render.stepVoxels = 0.005f;
    EXPECT_NE(std::string(specErrorOf([&] { scene::validate(step, false); }).what())
                  .find("0.005 is outside 0.01 .. 8"),
              std::string::npos);
}

TEST(ValidateTest, TheBuilderRefusesWhatValidateRefuses)
{
    const fs::path dir = test::scratchDir("ValidateBuildTest");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    scene::SceneSpec spec;
    spec.volume = files.volume;
    spec.render.size = {16, 16};
    spec.clip.peelLayers = 100;
    EXPECT_EQ(specErrorOf([&] { scene::build(spec); }).field(), "clip.peel_layers");
}

TEST(SpecLayerBuildTest, TheBuilderResolvesNamesAndKeepsTheResolvedSpec)
{
    const fs::path dir = test::scratchDir("SpecLayerBuildTest");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    scene::SceneSpec byName;
    byName.volume = files.volume;
    byName.labels = files.labels;
    byName.render.size = {32, 32};
    byName.clip.objects.push_back(scene::ClipObjectSpec::ofLabels({}));
    byName.clip.objects.back().labelNames = {"Hippocampus_L"};
    byName.tags.enabled = true;
    byName.tags.labels = {kSkin};
    byName.tags.labelNames = {"hippocampus_r"};

    scene::SceneBuilder builder;
    const scene::Scene built = builder.build(byName);
    EXPECT_EQ(built.spec.clip.objects[0].labels, scene::LabelIds{kHippocampusL});
    EXPECT_TRUE(built.spec.clip.objects[0].labelNames.empty());
    EXPECT_EQ(built.spec.tags.labels, (scene::LabelIds{kSkin, kHippocampusR}));
    ASSERT_EQ(built.tags.styles.size(), 2u);
    EXPECT_EQ(built.tags.styles[1].name, "Hippocampus_R");

    // The same labels by ID build the same objects, and re-use what was built.
    const scene::SceneBuilder::Counts before = builder.counts();
    const scene::Scene byId = builder.build(built.spec);
    EXPECT_EQ(builder.counts().clipBuilds, before.clipBuilds);
    EXPECT_EQ(builder.counts().tagBuilds, before.tagBuilds);
    EXPECT_EQ(byId.clips.objects[0].mesh, built.clips.objects[0].mesh);

    // A name the table lacks: the field and the closest names.
    scene::SceneSpec misspelt = byName;
    misspelt.clip.objects[0].labelNames = {"Hipocampus_L"};
    const scene::SpecError e = specErrorOf([&] { builder.build(misspelt); });
    EXPECT_EQ(e.field(), "clip.objects[0].labels");
    EXPECT_NE(e.problem().find("Hippocampus_L"), std::string::npos) << e.problem();
}

TEST(SpecLayerPresetTest, LabelNamesRoundTripThroughAPreset)
{
    const fs::path dir = test::scratchDir("SpecLayerPresetTest");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    scene::SceneSpec spec;
    spec.volume = files.volume;
    spec.labels = files.labels;
    spec.clip.objects.push_back(scene::ClipObjectSpec::ofLabels({3}));
    spec.clip.objects.back().labelNames = {"Hippocampus_L", "3rd-Ventricle"};
    spec.tags.enabled = true;
    spec.tags.labelNames = {"Skin"};
    const fs::path preset = dir / "names.json";
    scene::savePreset(spec, preset);
    EXPECT_EQ(scene::formatLabelSelection({{3}, {"Hippocampus_L", "3rd-Ventricle"}}),
              "3,Hippocampus_L,3rd-Ventricle");
    const scene::SceneSpec loaded = scene::loadPreset(preset);
    EXPECT_EQ(loaded.clip.objects, spec.clip.objects);
    EXPECT_EQ(loaded.tags, spec.tags);
}

} // namespace
