// Specs <-> preset JSON: a spec saved as a preset loads back to an equal spec (operator==), the
// shipped presets included, and a preset laid over a spec replaces only the keys it names.

#include "SceneTestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/scene/Preset.h"
#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

/// `spec` saved at `file` and loaded again.
scene::SceneSpec savedAndLoaded(const scene::SceneSpec& spec, const fs::path& file)
{
    scene::savePreset(spec, file);
    return scene::loadPreset(file);
}

/// A spec with every field away from its default: what a round trip can lose shows.
scene::SceneSpec everyFieldSet(const fs::path& dir)
{
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    segmentation::Shape cube;
    cube.kind = segmentation::Shape::Kind::Box;
    cube.boxMin = glm::dvec3(-10.0);
    cube.boxMax = glm::dvec3(10.0);
    io::writeMesh(cube.mesh(), dir / "cube.stl");

    scene::SceneSpec spec;
    spec.volume = files.volume;
    spec.frame = 0;
    spec.series = std::to_string(2);
    spec.labels = files.labels;
    spec.labelTable = dir / "labels.nii.txt";
    fs::create_directories(dir / "more");
    fs::copy_file(files.labels, dir / "more" / "lesions.nii.gz",
                  fs::copy_options::overwrite_existing);
    spec.moreLabels = {dir / "more" / "lesions.nii.gz", files.labels};
    spec.tf.preset = render::TfPreset::MrBrain;
    spec.tf.window = 640.0;
    spec.tf.level = 310.5;
    spec.render = {{320, 200}, 0.25f, false, {0.5f, 0.25f, 0.125f}};
    spec.camera = {35.5, -20.0, 1.75, {0.0, 1.0, 1.0}, glm::dvec3(1.0, -2.0, 3.5)};
    scene::ClipSpec& clip = spec.clip;
    clip.objects = {
        scene::ClipObjectSpec::ofLabels({8, 9}), scene::ClipObjectSpec::ofMesh(dir / "cube.stl"),
        scene::ClipObjectSpec::ofShape(segmentation::Shape::parse("cylinder:1,2,3,4.5,x"))};
    clip.objects[1].operation = render::ClipOperation::Difference;
    clip.objects[1].technique = render::ClipTechnique::VoxelBinary;
    clip.objects[2].operation = render::ClipOperation::Intersection;
    clip.planes = {{{0.0, 1.0, 2.0}, {-1.0, 0.0, 0.5}}};
    clip.technique = render::ClipTechnique::DepthPair;
    clip.mode = render::ClipMode::Probe;
    clip.translateMm = {1.0, -2.0, 3.25};
    clip.rotateDeg = {10.0, 20.0, -30.0};
    clip.scale = 1.5;
    clip.resolution = 64;
    clip.peelLayers = 8;
    clip.surfaceShading = false;
    clip.overlay = scene::OverlayStyle::Wireframe;
    clip.overlayOpacity = 0.6f;
    clip.decimate = 0.5;
    scene::TagSpec& tags = spec.tags;
    tags.enabled = true;
    tags.labels = {1, 2, 3, 8, 9};
    tags.untagged = scene::Untagged::Hidden;
    tags.boundaries = scene::TagBoundaries::Nearest;
    tags.unclipped = {8};
    tags.opacity = 0.75f;
    scene::TagStyleSpec style;
    style.labels = {1, 2, 3};
    style.colour = glm::vec3(0.0f, 1.0f, 0.5f);
    style.opacity = 0.5f;
    style.visible = false;
    style.clipped = false;
    style.tf.emplace();
    style.tf->points =
        render::TransferFunction{{{100.0, {1.0, 0.5, 0.25}, 0.0}, {900.0, {0.5, 0.5, 1.0}, 0.5}},
                                 render::RenderMode::MaximumIntensity};
    tags.styles = {style, scene::TagStyleSpec{{9}, glm::vec3(1.0f, 0.0f, 0.0f)}};
    spec.fade = {{8, 9}, 6.5f, 0.25f, 64};
    spec.render.colourBar = true;
    std::ofstream(dir / "map.csv") << "0,#000000\n1,#ffffff\n";
    scene::OverlaySpec overlay;
    overlay.file = files.volume;
    overlay.frame = 0;
    overlay.colours = (dir / "map.csv").string();
    overlay.negativeColours = "grey";
    overlay.low = 10.5f;
    overlay.high = 200.0f;
    overlay.opacity = 0.75f;
    overlay.mode = render::OverlayMode::OnTop;
    overlay.clipped = false;
    spec.overlays = {overlay, scene::OverlaySpec{files.labels}};
    scene::MovieSpec& movie = spec.movie;
    movie.durationS = 4.5;
    movie.fps = 24;
    movie.turntableDeg = -180.0;
    movie.sweepPlane = scene::PlaneSweepSpec{{{1.0, 2.0, 3.0}, {0.0, 0.0, -1.0}}, -40.0, 25.5};
    movie.sweepTranslateMm = glm::dvec3(0.0, 12.0, -3.5);
    movie.fadeInTags = true;
    movie.interpolation = scene::Interpolation::Linear;
    scene::KeyframeSpec first;
    first.azimuthDeg = 10.0;
    first.elevationDeg = -15.0;
    first.zoom = 1.25;
    first.targetMm = glm::dvec3(1.0, 2.0, 3.0);
    first.translateMm = glm::dvec3(4.0, 5.0, 6.0);
    first.rotateDeg = glm::dvec3(0.0, 90.0, 0.0);
    first.scale = 0.5;
    first.tagOpacity = 0.25;
    scene::KeyframeSpec second;
    second.timeS = 2.5;
    second.azimuthDeg = 350.0;
    movie.keyframes = {first, second};
    return spec;
}

TEST(PresetSpecTest, ASpecWithEveryFieldSetSurvivesSaveAndLoad)
{
    const fs::path dir = test::scratchDir("PresetSpecTest-every-field");
    const scene::SceneSpec spec = everyFieldSet(dir);
    const scene::SceneSpec loaded = savedAndLoaded(spec, dir / "saved.json");
    EXPECT_EQ(loaded.clip, spec.clip);
    EXPECT_EQ(loaded.tags, spec.tags);
    EXPECT_EQ(loaded.camera, spec.camera);
    EXPECT_EQ(loaded.render, spec.render);
    EXPECT_EQ(loaded.tf, spec.tf);
    EXPECT_EQ(loaded.fade, spec.fade);
    EXPECT_EQ(loaded.volume, spec.volume);
    EXPECT_EQ(loaded.overlays, spec.overlays);
    EXPECT_EQ(loaded.movie, spec.movie);
    EXPECT_EQ(loaded, spec);
    // A preset of control points instead of a preset name, and the defaults.
    scene::SceneSpec points;
    points.tf.points =
        render::TransferFunction{{{0.0, {0.0, 0.0, 0.0}, 0.0}, {500.0, {1.0, 1.0, 1.0}, 0.25}}};
    EXPECT_EQ(savedAndLoaded(points, dir / "points.json"), points);
    EXPECT_EQ(savedAndLoaded(scene::SceneSpec{}, dir / "defaults.json"), scene::SceneSpec{});
}

TEST(PresetSpecTest, MoreLabelsArePathsRelativeToThePreset)
{
    const fs::path dir = test::scratchDir("PresetSpecTest-more-labels");
    const scene::SceneSpec spec = everyFieldSet(dir);
    const nlohmann::json saved = nlohmann::json::parse(scene::presetText(spec, dir / "saved.json"));
    EXPECT_EQ(saved["more_labels"], nlohmann::json({"more/lesions.nii.gz", "labels.nii.gz"}));
    EXPECT_FALSE(nlohmann::json::parse(scene::presetText(scene::SceneSpec{}, dir / "none.json"))
                     .contains("more_labels"))
        << "an optional key, left out when empty";
    std::ofstream(dir / "missing.json") << R"({"volclip_preset": 1, "labels": "labels.nii.gz",
              "more_labels": ["more/lesions.nii.gz", "more/absent.nii.gz"]})";
    try {
        scene::loadPreset(dir / "missing.json");
        FAIL() << "accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("more_labels[1]: more/absent.nii.gz not found"),
                  std::string::npos)
            << e.what();
    }
    std::ofstream(dir / "string.json")
        << R"({"volclip_preset": 1, "more_labels": "more/lesions.nii.gz"})";
    EXPECT_THROW(scene::loadPreset(dir / "string.json"), Error);
}

TEST(PresetSpecTest, EveryShippedPresetSurvivesSaveAndLoad)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("PresetSpecTest-shipped");
    const std::vector<std::string> names = scene::shippedPresetNames();
    EXPECT_GE(names.size(), 4u);
    for (const std::string& name : names) {
        const scene::SceneSpec shipped = scene::loadPreset(scene::findPreset(name));
        EXPECT_EQ(savedAndLoaded(shipped, dir / (name + ".json")), shipped) << name;
        EXPECT_TRUE(shipped.clip.any() || shipped.tags.enabled || !shipped.fade.labels.empty())
            << name << ": a shipped preset shows what clipping, tags or fading do";
    }
}

TEST(PresetSpecTest, APresetReplacesOnlyTheKeysItNames)
{
    const fs::path dir = test::scratchDir("PresetSpecTest-over");
    std::ofstream(dir / "camera.json") << R"({"volclip_preset": 1, "camera": {"azimuth": 90},
                                              "clip": {"mode": "probe", "objects": [{"shape": "sphere:0,0,0,9"}]}})";
    scene::SceneSpec spec;
    spec.camera.elevationDeg = 30.0;
    spec.render.size = {64, 32};
    spec.clip.technique = render::ClipTechnique::VoxelDistance;
    scene::applyPreset(dir / "camera.json", spec);
    EXPECT_EQ(spec.camera.azimuthDeg, 90.0);
    EXPECT_EQ(spec.camera.elevationDeg, 30.0);
    EXPECT_EQ(spec.render.size, glm::ivec2(64, 32));
    EXPECT_EQ(spec.clip.technique, render::ClipTechnique::VoxelDistance);
    EXPECT_EQ(spec.clip.mode, render::ClipMode::Probe);
    ASSERT_EQ(spec.clip.objects.size(), 1u);
    EXPECT_EQ(spec.clip.objects[0].source, scene::ClipSource::Shape);
    EXPECT_EQ(spec.clip.objects[0].shape.radiusMm, 9.0);
}

TEST(PresetSpecTest, AnEnumKeyOfAnotherNameListsTheNames)
{
    const fs::path dir = test::scratchDir("PresetSpecTest-enum");
    std::ofstream(dir / "bad.json") << R"({"volclip_preset": 1, "tags": {"untagged": "dimmed"}})";
    try {
        scene::loadPreset(dir / "bad.json");
        FAIL() << "accepted";
    } catch (const Error& e) {
        EXPECT_NE(
            std::string(e.what()).find("tags.untagged: \"dimmed\" is not one of shown, hidden"),
            std::string::npos)
            << e.what();
    }
}

} // namespace
