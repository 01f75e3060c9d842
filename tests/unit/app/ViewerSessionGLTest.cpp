#include "ImageCompare.h"
#include "OverlayTestData.h"
#include "TestData.h"
#include "Tolerances.h"

#include "MovieExport.h"
#include "ViewerSession.h"

#include "volclip/gl/Context.h"
#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/NiftiWriter.h"
#include "volclip/io/Phantom.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/SceneGpu.h"

#include <epoxy/gl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <cstring>
#include <fstream>
#include <set>
#include <thread>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;
using namespace volclip::app;
namespace scene = volclip::scene;
using scene::ClipObjectSpec;
using scene::LabelIds;
using volclip::segmentation::Shape;

namespace {

constexpr std::uint16_t kVentricleL = 6;
constexpr std::uint16_t kHippocampusL = 8;
constexpr std::uint16_t kHippocampusR = 9;

template <class T>
io::RawImage rawOf(const io::Grid& grid, const std::vector<T>& values)
{
    io::RawImage raw;
    raw.grid = grid;
    raw.type = io::ScalarType::UInt16;
    raw.bytes.resize(values.size() * sizeof(T));
    std::memcpy(raw.bytes.data(), values.data(), raw.bytes.size());
    return raw;
}

/// The 64^3 phantom as files (volume, label map, label table beside it), seen from the
/// front-left, 128 x 128, cut by the left hippocampus.
class ViewerSessionGLTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        context_ = volclip::gl::createHeadlessContext();
        dir_ = test::scratchDir(::testing::UnitTest::GetInstance()->current_test_info()->name());
        const io::Phantom phantom = io::makePhantom(64);
        io::RawImage volume = rawOf(phantom.volume.grid, phantom.volume.stored);
        volume.slope = phantom.volume.scale;
        volume.intercept = phantom.volume.offset;
        io::writeNifti(volume, dir_ / "phantom.nii.gz");
        io::writeNifti(rawOf(phantom.labels.grid, phantom.labels.labels), dir_ / "labels.nii.gz");
        std::ofstream table(dir_ / "labels.nii.txt");
        for (const auto& [id, entry] : phantom.table.entries)
            table << id << " " << entry.name << "\n";
        options_.volume = dir_ / "phantom.nii.gz";
        options_.labels = dir_ / "labels.nii.gz";
        options_.clip.objects = {ClipObjectSpec::ofLabels({kHippocampusL})};
        options_.clip.mode = volclip::render::ClipMode::Probe;
        options_.render.size = {128, 128};
        options_.camera.azimuthDeg = 35.0;
        options_.camera.elevationDeg = 25.0;
    }

    std::unique_ptr<ViewerSession> open()
    {
        return std::make_unique<ViewerSession>(options_, scene::build(options_));
    }

    /// The 32^3 phantom's volume: other data to open.
    static void writeSmallVolume(const fs::path& path)
    {
        const io::Phantom small = io::makePhantom(32);
        io::RawImage volume = rawOf(small.volume.grid, small.volume.stored);
        volume.slope = small.volume.scale;
        volume.intercept = small.volume.offset;
        io::writeNifti(volume, path);
    }

    /// A second label map on the phantom's grid: label 40 in its first two slices.
    static void writeMoreLabels(const fs::path& path)
    {
        const io::Phantom phantom = io::makePhantom(64);
        std::vector<std::uint16_t> more(phantom.labels.labels.size(), 0);
        std::fill(more.begin(), more.begin() + 64 * 64 * 2, std::uint16_t(40));
        io::writeNifti(rawOf(phantom.labels.grid, more), path);
    }

    /// What `volclip render` makes of the session's spec: the same picture when the spec is the
    /// truth.
    io::Image renderedFromOptions(const scene::SceneSpec& options)
    {
        const scene::Scene scene = scene::build(options);
        volclip::render::RayCaster rayCaster(*scene.volume);
        scene::uploadScene(rayCaster, scene);
        return rayCaster.render(scene.camera, scene.settings);
    }

    std::unique_ptr<volclip::gl::Context> context_;
    fs::path dir_;
    scene::SceneSpec options_;
    const glm::ivec2 size_{128, 128};
};

TEST_F(ViewerSessionGLTest, DraggingTheClipMovesItInThePictureAndReRendersOnly)
{
    options_.clip.objects = {ClipObjectSpec::ofShape(Shape::parse("sphere:0,0,0,18"))};
    auto session = open();
    const io::Image before = session->render3D(size_, false);
    session->dragClip({30.0, 0.0}, size_.y);
    EXPECT_FALSE(session->busy()) << "a move must not rebuild the clip geometry";
    // 30 px to the right of the picture; at azimuth 35 the picture's right is mostly -x.
    const volclip::render::OrbitCamera& camera = session->camera();
    const double mmPerPixel = 2.0 * camera.distanceMm *
                              std::tan(glm::radians(0.5 * camera.effectiveViewAngleDeg())) /
                              size_.y;
    const glm::dvec3 forward = glm::normalize(camera.target - camera.eyeWorld());
    const glm::dvec3 right = glm::normalize(glm::cross(forward, camera.upWorld()));
    const glm::dvec3 moved = session->clipTranslate();
    EXPECT_NEAR(glm::length(moved), 30.0 * mmPerPixel, 1e-6);
    EXPECT_NEAR(glm::dot(moved, right), 30.0 * mmPerPixel, 1e-6);
    EXPECT_LT(right.x, 0.0);
    const io::Image after = session->render3D(size_, false);
    EXPECT_GT(test::compareImages(after, before, 8).failingFraction, 0.9); // measured 0.996
    // The moved clip is what the options say: a render of them shows the same.
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-drag", after, renderedFromOptions(session->currentSpec()),
                                test::kSameScene);
}

TEST_F(ViewerSessionGLTest, NewClipLabelsAreBuiltOnTheWorkerWhileTheOldClipStaysOnScreen)
{
    auto session = open();
    const io::Image hippocampus = session->render3D(size_, false);
    session->setLabelClips(kHippocampusR, true);
    EXPECT_TRUE(session->busy());
    EXPECT_EQ(session->spec().clip.objects.at(0).labels, (LabelIds{8, 9}));
    // Until the worker's result is applied, the old clip object is what renders.
    const io::Image meanwhile = session->render3D(size_, false);
    EXPECT_EQ(test::compareImages(meanwhile, hippocampus, 0).maxChannelDelta, 0);
    session->waitIdle();
    EXPECT_FALSE(session->busy());
    EXPECT_TRUE(session->lastError().empty()) << session->lastError();
    EXPECT_TRUE(session->labelClips(kHippocampusR));
    const io::Image both = session->render3D(size_, false);
    EXPECT_GT(test::coverage(both), test::coverage(hippocampus) * 1.5);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-labels", both, renderedFromOptions(session->currentSpec()),
                                test::kSameScene);
    // Taking both out leaves no clip object, and an unclipped phantom.
    session->setLabelClips(kHippocampusL, false);
    session->setLabelClips(kHippocampusR, false);
    session->waitIdle();
    EXPECT_TRUE(session->clipObjects().empty());
    EXPECT_TRUE(session->scene().clips.empty());
}

TEST_F(ViewerSessionGLTest, DepthTechniquesSwitchAtOnceAndVoxelTechniquesOnTheWorker)
{
    auto session = open();
    const io::Image peel = session->render3D(size_, false);
    session->setTechnique("depth-pair");
    EXPECT_FALSE(session->busy());
    EXPECT_EQ(session->scene().clips.objects.at(0).technique,
              volclip::render::ClipTechnique::DepthPair);
    session->setTechnique("voxel-distance");
    EXPECT_TRUE(session->busy());
    session->waitIdle();
    ASSERT_TRUE(session->scene().clips.objects.at(0).volume);
    // Same object, another technique: what the options say, and the same pixels covered but for
    // the rim (the distance field rounds the small hippocampus).
    const io::Image voxel = session->render3D(size_, false);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-technique", voxel,
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
    std::cout << "[ overlap  ] depth-peel and voxel-distance probes: "
              << test::coverageOverlap(voxel, peel) << "\n";
    EXPECT_GT(test::coverageOverlap(voxel, peel), 0.85); // measured 0.94
    session->setMode("cut");
    const io::Image cut = session->render3D(size_, false);
    EXPECT_GT(test::coverage(cut), 2.0 * test::coverage(peel));
    EXPECT_THROW(session->setTechnique("voxel-magic"), volclip::Error);
}

TEST_F(ViewerSessionGLTest, LabelPanelChoicesBecomeTagOptionsThatRenderTheSame)
{
    options_.clip.objects.clear();
    auto session = open();
    ASSERT_EQ(session->labels().size(), 9u);
    EXPECT_EQ(session->labels()[kHippocampusL - 1].name, "Hippocampus_L");
    const io::Image plain = session->render3D(size_, false);
    // Hiding the skin (label 1) shows what is under it.
    LabelState skin = session->labels()[0];
    skin.shown = false;
    session->setLabel(skin);
    session->waitIdle();
    EXPECT_EQ(session->spec().tags.enabled, true);
    EXPECT_EQ(session->spec().tags.labels, (LabelIds{1}));
    const io::Image hidden = session->render3D(size_, false);
    EXPECT_GT(test::compareImages(hidden, plain, 8).failingFraction, 0.8); // measured 0.94
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-tags", hidden, renderedFromOptions(session->currentSpec()),
                                test::kSameScene);
    // Kept in a cut: a tag that clipping leaves alone.
    LabelState ventricle = session->labels()[kVentricleL - 1];
    ventricle.keptInCut = true;
    session->setLabel(ventricle);
    session->waitIdle();
    EXPECT_EQ(session->spec().tags.unclipped, (LabelIds{6}));
    EXPECT_EQ(session->spec().tags.labels, (LabelIds{1, 6}));
}

TEST_F(ViewerSessionGLTest, StandardViewsLookFromTheirSide)
{
    auto session = open();
    const auto eyeDirection = [&] {
        return glm::normalize(session->camera().eyeWorld() - session->camera().target);
    };
    // RAS: the patient's left is -x, anterior +y, superior +z.
    const std::pair<StandardView, glm::dvec3> sides[] = {
        {StandardView::Anterior, {0, 1, 0}}, {StandardView::Posterior, {0, -1, 0}},
        {StandardView::Left, {-1, 0, 0}},    {StandardView::Right, {1, 0, 0}},
        {StandardView::Superior, {0, 0, 1}}, {StandardView::Inferior, {0, 0, -1}}};
    for (const auto& [view, direction] : sides) {
        session->showStandardView(view);
        EXPECT_GT(glm::dot(eyeDirection(), direction), 0.999) << standardViewNames()[int(view)];
    }
    EXPECT_EQ(parseStandardView("left"), StandardView::Left);
    EXPECT_THROW(parseStandardView("lateral"), volclip::Error);
}

TEST_F(ViewerSessionGLTest, ScreenshotsAtAMultiplierCarryASidecarThatRendersTheSame)
{
    auto session = open();
    session->orbit({40.0, -10.0});
    const fs::path png = dir_ / "shot.png";
    session->saveScreenshot(png, {64, 48}, 2);
    const io::Image shot = io::readPng(png);
    EXPECT_EQ(shot.width, 128);
    EXPECT_EQ(shot.height, 96);
    std::ifstream in(dir_ / "shot.json");
    const nlohmann::json sidecar = nlohmann::json::parse(in);
    EXPECT_EQ(sidecar["multiplier"], 2);
    EXPECT_EQ(sidecar["size"][0], 128);
    EXPECT_NEAR(sidecar["scene"]["camera"]["azimuth"].get<double>(), 35.0 - 20.0, 1e-9);
    // The sidecar's scene is a preset: rendered at the screenshot's size it gives the shot.
    std::ofstream(dir_ / "scene.json") << sidecar["scene"].dump();
    scene::SceneSpec options;
    scene::applyPreset(dir_ / "scene.json", options);
    options.render.size = {128, 96};
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-sidecar", shot, renderedFromOptions(options),
                                test::kSameScene);
    // A screenshot that cannot be written leaves nothing behind.
    EXPECT_THROW(session->saveScreenshot(dir_ / "missing" / "shot.png", {64, 48}, 1),
                 volclip::Error);
    EXPECT_THROW(session->saveScreenshot(dir_ / "big.png", {64, 48}, 9), volclip::Error);
    EXPECT_FALSE(fs::exists(dir_ / "big.png"));
}

TEST_F(ViewerSessionGLTest, AnUnreadablePresetKeepsTheSceneAndReportsWhy)
{
    auto session = open();
    std::ofstream(dir_ / "bad.json") << R"({"volclip_preset": 1, "camera": {"azimut": 3}})";
    session->loadPreset((dir_ / "bad.json").string());
    session->waitIdle();
    EXPECT_NE(session->lastError().find("camera.azimut"), std::string::npos)
        << session->lastError();
    EXPECT_EQ(session->spec().volume, options_.volume);
    EXPECT_THROW(session->loadPreset((dir_ / "absent.json").string()), volclip::Error);
}

TEST_F(ViewerSessionGLTest, APresetBuildReportsHowFarItIsAndANewerOneSupersedesIt)
{
    auto session = open();
    // Slow enough to watch: a fine distance volume of the labels.
    scene::SceneSpec slow = options_;
    slow.clip.technique = volclip::render::ClipTechnique::VoxelDistance;
    slow.clip.resolution = 192;
    ViewerSession(options_, scene::build(options_)).savePreset(dir_ / "fast.json");
    scene::savePreset(slow, dir_ / "slow.json");
    session->loadPreset((dir_ / "slow.json").string());
    std::vector<double> fractions;
    std::set<std::string> stages;
    while (session->busy()) {
        const double fraction = session->busyFraction();
        if (fraction >= 0.0) fractions.push_back(fraction);
        if (!session->busyStage().empty()) stages.insert(session->busyStage());
        session->poll();
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_FALSE(fractions.empty()) << "the bar can fill: the build reports a fraction";
    for (std::size_t i = 1; i < fractions.size(); ++i) EXPECT_GE(fractions[i], fractions[i - 1]);
    EXPECT_LE(fractions.back(), 1.0);
    EXPECT_TRUE(stages.count("clip object 1 of 1") || stages.count("building the clip objects"))
        << "the stage is the builder's";
    EXPECT_EQ(session->spec().clip.resolution, 192);
    // A preset asked for while another builds: the newer one is the scene, with no error.
    session->loadPreset((dir_ / "slow.json").string());
    session->loadPreset((dir_ / "fast.json").string());
    session->waitIdle();
    EXPECT_TRUE(session->lastError().empty()) << session->lastError();
    EXPECT_EQ(session->spec().clip.resolution, 0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-superseded", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
    // A preset that fails does not stop the clip build before it: the spec says what is shown.
    std::ofstream(dir_ / "bad.json") << R"({"volclip_preset": 1, "camera": {"azimut": 30}})";
    session->setTechnique("voxel-distance");
    session->loadPreset((dir_ / "bad.json").string());
    session->waitIdle();
    EXPECT_NE(session->lastError().find("camera.azimut"), std::string::npos)
        << session->lastError();
    EXPECT_EQ(session->spec().clip.technique, volclip::render::ClipTechnique::VoxelDistance);
    ASSERT_FALSE(session->scene().clips.empty());
    EXPECT_EQ(session->scene().clips.objects[0].technique,
              volclip::render::ClipTechnique::VoxelDistance);
}

// Requests racing the worker, and a spec that must keep saying what the viewer shows.

TEST_F(ViewerSessionGLTest, RequestsDuringABuildEndAsTheOptionsSay)
{
    auto session = open();
    // A mode change while a voxel technique builds is not undone by the build.
    session->setTechnique("voxel-distance");
    session->setMode("cut");
    session->waitIdle();
    EXPECT_EQ(session->scene().clips.mode, volclip::render::ClipMode::Cut);
    // A fast switch between depth techniques while a build runs: the build makes way for it.
    session->setTechnique("voxel-binary");
    session->setTechnique("depth-single");
    session->waitIdle();
    EXPECT_EQ(session->scene().clips.objects.at(0).technique,
              volclip::render::ClipTechnique::DepthSingle);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-race-technique", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
    // A clip request made while a preset loads belongs to the old scene and is dropped.
    scene::SceneSpec sphere = options_;
    sphere.clip.objects = {ClipObjectSpec::ofShape(Shape::parse("sphere:0,0,0,20"))};
    ViewerSession(sphere, scene::build(sphere)).savePreset(dir_ / "sphere.json");
    session->loadPreset((dir_ / "sphere.json").string());
    session->setLabelClips(kHippocampusR, true);
    session->waitIdle();
    ASSERT_EQ(session->clipObjects().size(), 1u);
    EXPECT_EQ(session->clipObjects()[0].shape.text(), "sphere:0,0,0,20");
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-race-preset", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
}

TEST_F(ViewerSessionGLTest, ABadClipObjectIsRefusedAndAFailedBuildRollsTheOptionsBack)
{
    auto session = open();
    const auto before = session->clipObjects();
    std::vector<ClipObjectSpec> objects = before;
    // A malformed shape is refused as it is read (the panel's "add"); an object of no labels by
    // the session.
    EXPECT_THROW(Shape::parse("sphere:0,0"), volclip::Error);
    objects.push_back(ClipObjectSpec::ofLabels({}));
    EXPECT_THROW(session->setClipObjects(objects), volclip::Error);
    EXPECT_EQ(session->clipObjects().size(), before.size());
    // A file that exists but is no mesh fails on the worker: the options go back.
    std::ofstream(dir_ / "not-a-mesh.stl") << "solid nothing\nendsolid\n";
    objects = before;
    objects.push_back(ClipObjectSpec::ofMesh(dir_ / "not-a-mesh.stl"));
    session->setClipObjects(objects);
    session->waitIdle();
    EXPECT_FALSE(session->lastError().empty());
    EXPECT_EQ(session->clipObjects().size(), before.size());
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-rollback", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);

    // The geometry goes back; the look, changed while the failing build ran, stays (applied to
    // the scene without a build, it is what the view shows).
    ASSERT_TRUE(session->currentSpec().clip.surfaceShading);
    session->setClipObjects(objects);
    session->setClipSurface(false, true);
    session->waitIdle();
    EXPECT_EQ(session->clipObjects().size(), before.size());
    EXPECT_FALSE(session->currentSpec().clip.surfaceShading);
    EXPECT_NE(session->currentSpec().clip.overlay, scene::OverlayStyle::Off);
}

TEST_F(ViewerSessionGLTest, AnUndoWhoseBuildFailsLeavesTheSceneAsTheSpecSays)
{
    auto session = open();
    session->commitStep();
    // Step 1: a mesh object more, its surface unshaded. Step 2: without it, shaded again.
    const fs::path mesh = dir_ / "ball.stl";
    io::writeMesh(Shape::parse("sphere:0,0,0,15").mesh(48), mesh);
    std::vector<ClipObjectSpec> objects = session->clipObjects();
    objects.push_back(ClipObjectSpec::ofMesh(mesh));
    session->setClipObjects(objects);
    session->setClipSurface(false, false);
    session->waitIdle();
    session->commitStep();
    objects.pop_back();
    session->setClipObjects(objects);
    session->setClipSurface(true, false);
    session->waitIdle();
    session->commitStep();
    ASSERT_TRUE(session->lastError().empty()) << session->lastError();
    // The mesh file spoilt since: the undo's build of step 1's objects fails. The objects stay
    // as built; the look is step 1's, in the spec and in the scene alike.
    std::ofstream(mesh) << "solid nothing\nendsolid\n";
    ASSERT_TRUE(session->undo());
    session->waitIdle();
    EXPECT_FALSE(session->lastError().empty());
    EXPECT_EQ(session->clipObjects().size(), objects.size());
    EXPECT_FALSE(session->currentSpec().clip.surfaceShading);
    EXPECT_EQ(session->scene().clips.surfaceShadingVoxels, 0.0f);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-undo-rollback", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
}

TEST_F(ViewerSessionGLTest, APresetTheGpuRefusesLeavesTheSceneWorking)
{
    auto session = open();
    const io::Image before = session->render3D(size_, false);
    // More tags than the GPU's array textures have layers: the scene builds on the worker, and
    // the GPU refuses it at upload. (A volume too long for a 3D texture does not: it is
    // downsampled when loaded.)
    GLint maxLayers = 0;
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
    ASSERT_LT(maxLayers, 65000);
    const io::Phantom phantom = io::makePhantom(64);
    std::vector<std::uint16_t> many(phantom.labels.labels.size());
    for (std::size_t i = 0; i < many.size(); ++i)
        many[i] = std::uint16_t(1 + i % std::size_t(maxLayers + 10));
    io::writeNifti(rawOf(phantom.labels.grid, many), dir_ / "many.nii.gz");
    std::ofstream(dir_ / "many.json") << R"({"volclip_preset": 1, "volume": "phantom.nii.gz", )"
                                      << R"("labels": "many.nii.gz", "tags": {}})";
    session->loadPreset((dir_ / "many.json").string());
    session->waitIdle();
    EXPECT_NE(session->lastError().find("more than this GPU can hold"), std::string::npos)
        << session->lastError();
    EXPECT_EQ(session->spec().labels, options_.labels);
    EXPECT_EQ(test::compareImages(session->render3D(size_, false), before, 0).maxChannelDelta, 0);
}

TEST_F(ViewerSessionGLTest, PanClippingOffAndUntaggingAreWhatASavedPresetShows)
{
    auto session = open();
    session->pan({25.0, -10.0}, size_.y);
    EXPECT_TRUE(session->currentSpec().camera.targetMm.has_value());
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-pan", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
    session->setClipEnabled(false);
    EXPECT_TRUE(session->currentSpec().clip.objects.empty());
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-clipping-off", session->render3D(size_, false),
                                renderedFromOptions(session->currentSpec()), test::kSameScene);
    // A label with its own opacity, untagged again, looks as the base transfer function says.
    LabelState skin = session->labels()[0];
    skin.opacity = 0.3f;
    session->setLabel(skin);
    EXPECT_TRUE(session->labels()[0].tagged);
    skin = session->labels()[0];
    skin.tagged = false;
    session->setLabel(skin);
    session->waitIdle();
    EXPECT_FALSE(session->labels()[0].tagged);
    EXPECT_EQ(session->labels()[0].opacity, 1.0f);
    EXPECT_EQ(session->spec().tags.enabled, false);
}

} // namespace

// Undo and redo ---------------------------------------------------------------------------------

TEST_F(ViewerSessionGLTest, TwentyRandomEditsUndoToEachEarlierSpecAndPictureAndRedoBack)
{
    auto session = open();
    std::mt19937 random(29);
    const auto uniform = [&](double low, double high) {
        return std::uniform_real_distribution<double>(low, high)(random);
    };
    const std::vector<std::string> presets = volclip::render::transferFunctionPresetNames();
    const std::vector<std::function<void()>> edits = {
        [&] {
            session->orbit({uniform(-80, 80), uniform(-40, 40)});
        },
        [&] { session->zoomBy(uniform(0.7, 1.4)); },
        [&] { session->setTfPreset(presets[random() % presets.size()]); },
        [&] { session->setWindow(uniform(200, 900), uniform(100, 600)); },
        [&] {
            session->setClipTranslate({uniform(-10, 10), uniform(-10, 10), uniform(-5, 5)});
        },
        [&] { session->setClipScale(uniform(0.6, 1.6)); },
        [&] {
            session->setMode(session->spec().clip.mode == volclip::render::ClipMode::Cut
                                 ? volclip::render::ClipMode::Probe
                                 : volclip::render::ClipMode::Cut);
        },
        [&] {
            static const volclip::render::ClipTechnique techniques[] = {
                volclip::render::ClipTechnique::DepthPeel,
                volclip::render::ClipTechnique::DepthPair,
                volclip::render::ClipTechnique::VoxelDistance};
            session->setTechnique(techniques[random() % 3]);
        },
        [&] {
            LabelState label = session->labels().at(random() % session->labels().size());
            label.tagged = !label.tagged;
            label.opacity = label.tagged ? float(uniform(0.2, 1.0)) : 1.0f;
            session->setLabel(label);
        },
        [&] {
            session->setClipObjects(
                {ClipObjectSpec::ofLabels({kHippocampusL}),
                 ClipObjectSpec::ofShape(Shape::parse("sphere:" + std::to_string(uniform(-10, 10)) +
                                                      ",0,0," + std::to_string(uniform(8, 16))))});
        },
        [&] { session->setClipEnabled(!session->clipEnabled()); },
    };
    session->commitStep();
    std::vector<scene::SceneSpec> specs{session->currentSpec()};
    std::vector<io::Image> pictures{session->render3D(size_, false)};
    while (specs.size() < 21) {
        edits[random() % edits.size()]();
        session->waitIdle();
        ASSERT_TRUE(session->lastError().empty()) << session->lastError();
        const std::size_t before = session->undoSteps();
        session->commitStep();
        if (session->undoSteps() == before) continue; // an edit that changed nothing
        specs.push_back(session->currentSpec());
        pictures.push_back(session->render3D(size_, false));
    }
    ASSERT_EQ(session->undoSteps(), 20u);
    for (std::size_t step = 20; step > 0; --step) {
        ASSERT_TRUE(session->undo());
        // The spec at once, the picture once the worker has built what the step needs.
        EXPECT_TRUE(session->currentSpec() == specs[step - 1]) << "undo to step " << step - 1;
        session->waitIdle();
        ASSERT_TRUE(session->lastError().empty()) << session->lastError();
        EXPECT_TRUE(session->currentSpec() == specs[step - 1]) << "undo to step " << step - 1;
        EXPECT_EQ(test::compareImages(session->render3D(size_, false), pictures[step - 1], 0)
                      .maxChannelDelta,
                  0)
            << "undo to step " << step - 1;
    }
    EXPECT_FALSE(session->undo()) << "nothing before the first step";
    for (std::size_t step = 1; step <= 20; ++step) {
        ASSERT_TRUE(session->redo());
        session->waitIdle();
        EXPECT_TRUE(session->currentSpec() == specs[step]) << "redo to step " << step;
        EXPECT_EQ(
            test::compareImages(session->render3D(size_, false), pictures[step], 0).maxChannelDelta,
            0)
            << "redo to step " << step;
    }
    EXPECT_FALSE(session->redo());
    // A new edit after undoing drops what could have been redone.
    ASSERT_TRUE(session->undo());
    session->waitIdle();
    session->zoomBy(1.3);
    session->commitStep();
    EXPECT_EQ(session->redoSteps(), 0u);
}

TEST_F(ViewerSessionGLTest, ADragIsOneStepAndUndoRestoresThePictureByteForByte)
{
    auto session = open();
    session->commitStep();
    const io::Image before = session->render3D(size_, false);
    const scene::SceneSpec spec = session->currentSpec();
    // A drag: one call a frame, committed when the button is released.
    for (int frame = 0; frame < 30; ++frame) session->orbit({3.0, 1.0});
    std::vector<volclip::render::TfPoint> points = session->scene().tf.points;
    ASSERT_GE(points.size(), 2u);
    for (int frame = 0; frame < 10; ++frame) {
        points.back().opacity = std::max(0.0, points.back().opacity - 0.05);
        session->setTfPoints(points);
    }
    session->commitStep();
    EXPECT_EQ(session->undoSteps(), 1u);
    EXPECT_GT(test::compareImages(session->render3D(size_, false), before, 8).failingFraction, 0.1);
    ASSERT_TRUE(session->undo());
    EXPECT_FALSE(session->busy()) << "a camera and transfer function step needs no build";
    EXPECT_TRUE(session->currentSpec() == spec);
    EXPECT_EQ(test::compareImages(session->render3D(size_, false), before, 0).maxChannelDelta, 0);
}

TEST_F(ViewerSessionGLTest, OpeningOtherDataIsAStepThatUndoReopensTheDataBefore)
{
    writeSmallVolume(dir_ / "small.nii.gz");
    auto session = open();
    session->commitStep();
    const scene::SceneSpec spec = session->currentSpec();
    const io::Image before = session->render3D(size_, false);
    session->open({dir_ / "small.nii.gz"});
    session->waitIdle();
    ASSERT_TRUE(session->openError().empty()) << session->openError();
    session->commitStep();
    ASSERT_EQ(session->spec().volume, dir_ / "small.nii.gz");
    ASSERT_TRUE(session->undo());
    // The viewer commits every idle frame, also while the step's data is being built: that
    // makes no step, and a second undo meanwhile waits for it.
    session->commitStep();
    EXPECT_FALSE(session->undo());
    session->commitStep();
    session->waitIdle();
    ASSERT_TRUE(session->lastError().empty()) << session->lastError();
    EXPECT_EQ(session->spec().volume, options_.volume);
    EXPECT_TRUE(session->currentSpec() == spec);
    EXPECT_EQ(test::compareImages(session->render3D(size_, false), before, 0).maxChannelDelta, 0);
    EXPECT_EQ(session->undoSteps(), 0u);
    EXPECT_EQ(session->redoSteps(), 1u);
    // And back to the small volume.
    ASSERT_TRUE(session->redo());
    session->commitStep();
    session->waitIdle();
    EXPECT_EQ(session->spec().volume, dir_ / "small.nii.gz");
    EXPECT_EQ(session->undoSteps(), 1u);
    EXPECT_EQ(session->redoSteps(), 0u);
}

TEST_F(ViewerSessionGLTest, DataOpenedWhileAnUndoBuildsItsSceneLeavesUndoAndRedoWorking)
{
    writeSmallVolume(dir_ / "small.nii.gz");
    fs::copy_file(dir_ / "small.nii.gz", dir_ / "third.nii.gz");
    auto session = open();
    session->commitStep();
    session->open({dir_ / "small.nii.gz"});
    session->waitIdle();
    session->commitStep();
    // The undo's scene (the first volume) waits on the held worker; the third volume is asked
    // for meanwhile and replaces it.
    session->holdWorker(true);
    ASSERT_TRUE(session->undo());
    session->open({dir_ / "third.nii.gz"});
    session->holdWorker(false);
    session->waitIdle();
    ASSERT_TRUE(session->openError().empty()) << session->openError();
    ASSERT_EQ(session->spec().volume, dir_ / "third.nii.gz");
    // The undo never showed: undo goes on from the third volume, to the small one, then the
    // first.
    session->commitStep();
    EXPECT_EQ(session->undoSteps(), 2u);
    ASSERT_TRUE(session->undo());
    session->waitIdle();
    session->commitStep();
    EXPECT_EQ(session->spec().volume, dir_ / "small.nii.gz");
    ASSERT_TRUE(session->undo());
    session->waitIdle();
    EXPECT_EQ(session->spec().volume, options_.volume);
    ASSERT_TRUE(session->redo());
    session->waitIdle();
    EXPECT_EQ(session->spec().volume, dir_ / "small.nii.gz");
}

TEST_F(ViewerSessionGLTest, EveryBuildGoesThroughTheBuilderOfTheSceneAndReusesWhatItRead)
{
    auto builder = std::make_shared<scene::SceneBuilder>();
    ViewerSession session(options_, builder->build(options_), builder);
    const auto counts = [&] {
        session.waitIdle();
        EXPECT_TRUE(session.lastError().empty()) << session.lastError();
        return session.buildCounts();
    };
    ASSERT_EQ(counts().volumeReads, 1);
    ASSERT_EQ(counts().clipBuilds, 1);
    // Between depth techniques nothing is built, and a tag build then keeps the meshes.
    session.setTechnique("depth-pair");
    EXPECT_FALSE(session.busy());
    session.setTagsOn(true);
    EXPECT_EQ(counts().tagBuilds, 1);
    EXPECT_EQ(counts().clipBuilds, 1);
    // New clip geometry: only the clip objects are built again.
    session.setTechnique("voxel-distance");
    EXPECT_EQ(counts().clipBuilds, 2);
    EXPECT_EQ(counts().volumeReads, 1);
    EXPECT_EQ(counts().labelReads, 1);
    EXPECT_EQ(counts().tagBuilds, 1);
    // A second label map opened onto the volume shown reads that map alone.
    writeMoreLabels(dir_ / "more.nii.gz");
    session.commitStep();
    session.openAs(dir_ / "more.nii.gz", DataKind::LabelMap);
    session.waitIdle();
    ASSERT_TRUE(session.openError().empty()) << session.openError();
    EXPECT_EQ(session.labelMapFiles().size(), 2u);
    EXPECT_EQ(counts().volumeReads, 1);
    EXPECT_EQ(counts().labelReads, 2);
    // Undo to one label map: the builder has both maps already.
    session.commitStep();
    ASSERT_TRUE(session.undo());
    EXPECT_EQ(counts().volumeReads, 1);
    EXPECT_EQ(counts().labelReads, 2);
    EXPECT_EQ(session.labelMapFiles().size(), 1u);
}

TEST_F(ViewerSessionGLTest, AScenesBuildThatIsNotShownLeavesTheBuilderWithTheSceneShown)
{
    writeSmallVolume(dir_ / "small.nii.gz");
    auto builder = std::make_shared<scene::SceneBuilder>();
    ViewerSession session(options_, builder->build(options_), builder);
    // The GPU refuses the 32^3 volume's scene.
    session.setRenderer([](const ViewFrameRequest&) { return io::Image{}; },
                        [](const ViewFrameRequest& request) {
                            if (request.scene && request.scene->volume->grid.dims.x == 32)
                                throw volclip::Error("the GPU refuses it");
                        });
    session.open({dir_ / "small.nii.gz"});
    session.waitIdle();
    ASSERT_FALSE(session.openError().empty());
    ASSERT_EQ(session.spec().volume, options_.volume);
    const int reads = session.buildCounts().volumeReads;
    // The volume shown is not read again: gone from disk meanwhile, a tag toggle still works.
    fs::remove(options_.volume);
    session.setTagsOn(true);
    session.waitIdle();
    EXPECT_TRUE(session.lastError().empty()) << session.lastError();
    EXPECT_EQ(session.buildCounts().volumeReads, reads);
    EXPECT_TRUE(session.tagsOn());
}

TEST_F(ViewerSessionGLTest, APresetAskedForJustAfterTheRunningOneEndedIsNotLost)
{
    scene::SceneSpec probe = options_;
    probe.clip.mode = volclip::render::ClipMode::Probe;
    scene::SceneSpec cut = options_;
    cut.clip.mode = volclip::render::ClipMode::Cut;
    ViewerSession(probe, scene::build(probe)).savePreset(dir_ / "probe.json");
    ViewerSession(cut, scene::build(cut)).savePreset(dir_ / "cut.json");
    auto session = open();
    session->loadPreset((dir_ / "probe.json").string());
    // The first build ends (as it can within a frame of the viewer) before the next poll.
    for (int i = 0; i < 200 && session->busyFraction() < 1.0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    session->loadPreset((dir_ / "cut.json").string());
    session->waitIdle();
    EXPECT_TRUE(session->lastError().empty()) << session->lastError();
    EXPECT_EQ(session->spec().clip.mode, volclip::render::ClipMode::Cut);
}

TEST_F(ViewerSessionGLTest, APartsBuildRepeatsNoWarningOfTheSceneShown)
{
    options_.clip.objects = {ClipObjectSpec::ofShape(Shape::parse("sphere:500,0,0,5"))};
    auto builder = std::make_shared<scene::SceneBuilder>();
    scene::Scene first = builder->build(options_);
    ASSERT_FALSE(first.warnings.empty()) << "the sphere lies outside the volume";
    ViewerSession session(options_, std::move(first), builder);
    ::testing::internal::CaptureStderr();
    session.setTagsOn(true);
    session.waitIdle();
    const std::string printed = ::testing::internal::GetCapturedStderr();
    EXPECT_TRUE(session.lastError().empty()) << session.lastError();
    EXPECT_EQ(printed, "");
}

TEST_F(ViewerSessionGLTest, OpeningALabelMapOntoTheVolumeShownKeepsTheWindowShown)
{
    auto builder = std::make_shared<scene::SceneBuilder>();
    ViewerSession session(options_, builder->build(options_), builder);
    session.setWindow(300.0, 400.0);
    // The opacity curve editor's points replace the spec's window.
    session.setTfPoints(session.scene().tf.points);
    session.waitIdle();
    const volclip::render::Window shown = session.window();
    writeMoreLabels(dir_ / "more.nii.gz");
    session.openAs(dir_ / "more.nii.gz", DataKind::LabelMap);
    session.waitIdle();
    ASSERT_TRUE(session.openError().empty()) << session.openError();
    EXPECT_EQ(session.labelMapFiles().size(), 2u);
    EXPECT_TRUE(session.window() == shown) << session.window().low << ".." << session.window().high
                                           << " was " << shown.low << ".." << shown.high;
}

TEST_F(ViewerSessionGLTest, ATagBuildLaysTheTagsOverTheWindowShownNotTheSpecs)
{
    // A tag whose transfer function is a preset: its points follow the window it lies over.
    options_.tags.enabled = true;
    options_.tags.labels = {kHippocampusL};
    scene::TagStyleSpec style;
    style.labels = {kHippocampusL};
    style.tf = scene::TransferFunctionSpec{volclip::render::TfPreset::MrBrain};
    options_.tags.styles = {style};
    auto builder = std::make_shared<scene::SceneBuilder>();
    ViewerSession session(options_, builder->build(options_), builder);
    const auto tagPoints = [&] {
        session.waitIdle();
        EXPECT_TRUE(session.lastError().empty()) << session.lastError();
        const std::vector<volclip::render::TagStyle>& styles = session.scene().tags.styles;
        EXPECT_EQ(styles.size(), 1u);
        return styles.empty() || !styles.front().tf ? std::vector<volclip::render::TfPoint>{}
                                                    : styles.front().tf->points;
    };
    const std::vector<volclip::render::TfPoint> overDefault = tagPoints();
    session.setWindow(300.0, 400.0);
    const std::vector<volclip::render::TfPoint> overShown = tagPoints();
    ASSERT_FALSE(overShown.empty());
    ASSERT_FALSE(overShown == overDefault);
    // The opacity curve editor's points replace the spec's window; the window shown stays.
    session.setTfPoints(session.scene().tf.points);
    ASSERT_FALSE(session.spec().tf.window.has_value());
    // A new tag build (the label's opacity) lies over the window shown, as the one before did.
    LabelState label = session.labels().front();
    for (const LabelState& l : session.labels())
        if (l.id == kHippocampusL) label = l;
    label.opacity = 0.5f;
    session.setLabel(label);
    EXPECT_TRUE(tagPoints() == overShown);
    EXPECT_EQ(session.buildCounts().tagBuilds, 3);
}

TEST_F(ViewerSessionGLTest, AClipScaleThatCannotBeMeantIsRefusedAndTheSceneStays)
{
    auto session = open();
    const scene::SceneSpec spec = session->currentSpec();
    for (double scale : {1e30, 0.0, -1.0, 1e-4, 2000.0, std::nan("")}) {
        try {
            session->setClipScale(scale);
            ADD_FAILURE() << "clip scale " << scale << " accepted";
        } catch (const volclip::Error& e) {
            EXPECT_NE(std::string(e.what()).find("expected 0.001 to 1000"), std::string::npos)
                << e.what();
        }
    }
    EXPECT_TRUE(session->currentSpec() == spec);
    session->setClipScale(1e3);
    session->setClipScale(1e-3);
    EXPECT_EQ(session->spec().clip.scale, 1e-3);
}

TEST_F(ViewerSessionGLTest, EachLabelShowsItsVolumeAndALabelClipObjectTheirSum)
{
    auto session = open();
    const io::Phantom phantom = io::makePhantom(64);
    const double voxelMl = phantom.labels.grid.voxelVolumeMm3() / 1000.0;
    std::map<std::uint16_t, std::size_t> counts;
    for (std::uint16_t id : phantom.labels.labels) ++counts[id];
    ASSERT_FALSE(session->labels().empty());
    for (const LabelState& label : session->labels())
        EXPECT_NEAR(label.millilitres, double(counts[label.id]) * voxelMl, 1e-9) << label.name;
    EXPECT_NEAR(session->labelsMillilitres({kHippocampusL, kHippocampusR}),
                double(counts[kHippocampusL] + counts[kHippocampusR]) * voxelMl, 1e-9);
    EXPECT_GT(counts[kHippocampusL], 0u);
}

TEST_F(ViewerSessionGLTest,
       MeasurementsAreCheckedKeptInTheSpecAndAPresetOutsideTheVolumeKeepsTheScene)
{
    auto session = open();
    scene::MeasurementSpec distance;
    distance.pointsMm = {{-15.0, -10.0, 0.0}, {15.0, 30.0, 0.0}};
    session->addMeasurement(distance);
    ASSERT_EQ(session->measurements().size(), 1u);
    EXPECT_DOUBLE_EQ(session->measurements()[0].value(), 50.0);
    scene::MeasurementSpec angle;
    angle.kind = scene::MeasurementKind::Angle;
    angle.pointsMm = {{10.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 10.0, 0.0}};
    session->addMeasurement(angle);
    EXPECT_NEAR(session->measurements()[1].value(), 90.0, 1e-12);
    // A point outside the volume's box, or too few points: refused, the list as it was.
    scene::MeasurementSpec outside = distance;
    outside.pointsMm[1].z = 1000.0;
    EXPECT_THROW(session->addMeasurement(outside), volclip::Error);
    scene::MeasurementSpec short_ = angle;
    short_.pointsMm.pop_back();
    EXPECT_THROW(session->addMeasurement(short_), volclip::Error);
    EXPECT_EQ(session->measurements().size(), 2u);
    // Saved with the slices' window and crosshair, and loaded back.
    session->crosshairWorld = {3.0, -4.0, 5.0};
    session->sliceWindow = volclip::render::Window::fromWidthLevel(300.0, 500.0);
    session->savePreset(dir_ / "measured.json");
    auto again = open();
    again->loadPreset((dir_ / "measured.json").string());
    again->waitIdle();
    ASSERT_TRUE(again->lastError().empty()) << again->lastError();
    EXPECT_EQ(again->measurements(), session->measurements());
    EXPECT_EQ(again->crosshairWorld, glm::dvec3(3.0, -4.0, 5.0));
    EXPECT_NEAR(again->sliceWindow.low, 350.0, 1e-9);
    EXPECT_NEAR(again->sliceWindow.high, 650.0, 1e-9);
    // Undone, a measurement goes; redone, it comes back.
    session->commitStep();
    session->removeMeasurement(0);
    ASSERT_TRUE(session->undo());
    EXPECT_EQ(session->measurements().size(), 2u);
    // A preset whose measurement lies outside the volume: the message names the key, the scene
    // stays.
    std::ifstream saved(dir_ / "measured.json");
    nlohmann::json preset = nlohmann::json::parse(saved);
    preset["measurements"][0]["points"][1] = {0.0, 0.0, 900.0};
    std::ofstream(dir_ / "outside.json") << preset.dump();
    const scene::SceneSpec before = again->currentSpec();
    again->loadPreset((dir_ / "outside.json").string());
    again->waitIdle();
    EXPECT_NE(again->lastError().find("measurements[0].points[1]"), std::string::npos)
        << again->lastError();
    EXPECT_TRUE(again->currentSpec() == before);
}

TEST_F(ViewerSessionGLTest, ABoxAroundLabelsHoldsTheirVoxelsWithTheMarginAndClipsLikeATypedOne)
{
    auto session = open();
    const std::size_t before = session->clipObjects().size();
    session->addBoxAroundLabels({kHippocampusL, kHippocampusR}, 5.0);
    session->waitIdle();
    ASSERT_TRUE(session->lastError().empty()) << session->lastError();
    ASSERT_EQ(session->clipObjects().size(), before + 1);
    const scene::ClipObjectSpec& added = session->clipObjects().back();
    ASSERT_EQ(added.source, scene::ClipSource::Shape);
    ASSERT_EQ(added.shape.kind, Shape::Kind::Box);
    // The truth: the voxel cubes of both hippocampi, counted here, 5 mm beyond on every side.
    const io::Phantom phantom = io::makePhantom(64);
    const io::Grid& grid = phantom.labels.grid;
    glm::dvec3 low(1e300), high(-1e300);
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j)
            for (int i = 0; i < grid.dims.x; ++i) {
                const std::uint16_t id = phantom.labels.labels[grid.index(i, j, k)];
                if (id != kHippocampusL && id != kHippocampusR) continue;
                for (int corner = 0; corner < 8; ++corner) {
                    const glm::dvec3 voxel(i + ((corner & 1) ? 0.5 : -0.5),
                                           j + ((corner & 2) ? 0.5 : -0.5),
                                           k + ((corner & 4) ? 0.5 : -0.5));
                    const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
                    low = glm::min(low, world);
                    high = glm::max(high, world);
                }
            }
    for (int axis = 0; axis < 3; ++axis) {
        EXPECT_NEAR(added.shape.boxMin[axis], low[axis] - 5.0, 1e-9) << axis;
        EXPECT_NEAR(added.shape.boxMax[axis], high[axis] + 5.0, 1e-9) << axis;
    }
    // Labels that are not there, or no label at all: refused, the clip objects as they were.
    EXPECT_THROW(session->addBoxAroundLabels({999}, 5.0), volclip::Error);
    EXPECT_THROW(session->addBoxAroundLabels({}, 5.0), volclip::Error);
    EXPECT_EQ(session->clipObjects().size(), before + 1);
}

TEST_F(ViewerSessionGLTest, AHandleDragOfOneShapeUnderATurnedAndScaledClipLeavesTheOthersInPlace)
{
    // A box, a sphere beside it and a label surface, turned and scaled about their common
    // centre: pulling the box's right face moves that centre, and the translation makes up for
    // it.
    options_.clip.objects = {ClipObjectSpec::ofShape(Shape::parse("box:-20,-15,-10,10,15,20")),
                             ClipObjectSpec::ofShape(Shape::parse("sphere:25,5,0,8")),
                             ClipObjectSpec::ofLabels({kHippocampusL})};
    options_.clip.rotateDeg = {10.0, 0.0, 35.0};
    options_.clip.scale = 1.4;
    auto session = open();
    const glm::dmat4 before = session->scene().clips.objects[1].worldFromObject;
    EXPECT_LT(glm::length(glm::dvec3(session->clipWorldFromObject()[3] - before[3])), 1e-9)
        << "the handles' transform is the one the objects are drawn with";
    const glm::dvec3 leftFace = glm::dvec3(before * glm::dvec4(-20.0, 0.0, 5.0, 1.0));
    Shape box = session->clipObjects()[0].shape;
    box.boxMax.x = 28.0;
    session->setClipShape(0, box);
    session->waitIdle();
    const glm::dmat4 after = session->scene().clips.objects[1].worldFromObject;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(after[c][r], before[c][r], 1e-9) << c << "," << r;
    EXPECT_NEAR(glm::length(glm::dvec3(after * glm::dvec4(-20.0, 0.0, 5.0, 1.0)) - leftFace), 0.0,
                1e-9);
    EXPECT_EQ(session->currentSpec().clip.objects[0].shape.boxMax.x, 28.0);
    // A shape of no extent, and an object that is not a shape, are refused.
    box.boxMin.x = 40.0;
    EXPECT_THROW(session->setClipShape(0, box), volclip::Error);
    EXPECT_THROW(session->setClipShape(2, box), volclip::Error) << "labels are not a shape";
    EXPECT_THROW(session->setClipShape(3, box), volclip::Error) << "no such object";
    EXPECT_EQ(session->currentSpec().clip.objects[0].shape.boxMax.x, 28.0);
}

// Overlays ---------------------------------------------------------------------------------------

namespace {

/// An overlay on a grid of its own (half the phantom's resolution): x - 16 at voxel x, so
/// -16..15, with values below 0.
std::shared_ptr<const volclip::render::OverlayVolume> gradientOverlay()
{
    auto volume = std::make_shared<volclip::render::OverlayVolume>();
    volume->grid.dims = {32, 32, 32};
    volume->grid.worldFromVoxel =
        io::makePhantom(64).volume.grid.worldFromVoxel * glm::dmat4(glm::dmat3(2.0));
    volume->values.resize(volume->grid.voxelCount());
    for (int z = 0; z < 32; ++z)
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x)
                volume->values[volume->grid.index(x, y, z)] = float(x - 16);
    volclip::render::summarize(*volume);
    return volume;
}

} // namespace

TEST_F(ViewerSessionGLTest, AnOverlaysLookAppliesAtOnceWithoutABuildAndUndoes)
{
    // The scene's overlays made here, as the scene builder would make them of the spec's data.
    scene::OverlaySpec spec;
    spec.file = "gradient";
    spec.data = gradientOverlay();
    options_.overlays = {spec};
    scene::Scene built = scene::build(options_);
    volclip::render::Overlay overlay;
    overlay.volume = spec.data;
    overlay.low = 8.0f; // the defaults over |value| up to 16
    overlay.high = 16.0f;
    built.overlays.overlays = {overlay};
    ViewerSession session(options_, std::move(built));
    session.commitStep();
    EXPECT_EQ(session.overlayThresholds(0), std::make_pair(8.0f, 16.0f));

    const int slices = session.sliceVersion();
    const std::uint64_t version = session.frameRequest(size_, false).overlayVersion;
    scene::OverlaySpec edited = session.overlays()[0];
    edited.low = 3.0f;
    edited.high = 9.0f;
    edited.colours = "viridis";
    edited.opacity = 0.8f;
    edited.mode = volclip::render::OverlayMode::OnTop;
    edited.clipped = false;
    session.setOverlay(0, edited);
    EXPECT_FALSE(session.busy()) << "a look needs no build";
    const volclip::render::Overlay& shown = session.scene().overlays.overlays.at(0);
    EXPECT_FLOAT_EQ(shown.low, 3.0f);
    EXPECT_FLOAT_EQ(shown.high, 9.0f);
    EXPECT_EQ(shown.positive,
              volclip::render::builtinColourMap(volclip::render::ColourMapName::Viridis));
    EXPECT_FLOAT_EQ(shown.opacity, 0.8f);
    EXPECT_EQ(shown.mode, volclip::render::OverlayMode::OnTop);
    EXPECT_FALSE(shown.clipped);
    EXPECT_EQ(shown.volume, spec.data) << "the same values, not read again";
    EXPECT_GT(session.sliceVersion(), slices) << "the slices draw it";
    const ViewFrameRequest request = session.frameRequest(size_, false);
    EXPECT_GT(request.overlayVersion, version) << "the 3D view uploads it";
    ASSERT_EQ(request.overlays.overlays.size(), 1u);
    EXPECT_FLOAT_EQ(request.overlays.overlays[0].low, 3.0f);
    EXPECT_EQ(session.currentSpec().overlays[0], edited) << "the spec is the truth";

    session.commitStep();
    ASSERT_TRUE(session.undo());
    EXPECT_FALSE(session.busy());
    EXPECT_FLOAT_EQ(session.scene().overlays.overlays[0].low, 8.0f);
    EXPECT_EQ(session.scene().overlays.overlays[0].positive,
              volclip::render::builtinColourMap(volclip::render::ColourMapName::Hot));
    EXPECT_EQ(session.overlays()[0], spec);
    ASSERT_TRUE(session.redo());
    EXPECT_FLOAT_EQ(session.scene().overlays.overlays[0].high, 9.0f);
}

TEST_F(ViewerSessionGLTest, BadOverlayValuesAreRefusedAndTheOverlayStaysAsItWas)
{
    scene::OverlaySpec spec;
    spec.file = "gradient";
    spec.data = gradientOverlay();
    options_.overlays = {spec};
    scene::Scene built = scene::build(options_);
    volclip::render::Overlay overlay;
    overlay.volume = spec.data;
    built.overlays.overlays = {overlay};
    ViewerSession session(options_, std::move(built));
    const auto refused = [&](const std::function<void(scene::OverlaySpec&)>& change,
                             const std::string& part) {
        scene::OverlaySpec bad = spec;
        change(bad);
        try {
            session.setOverlay(0, bad);
            ADD_FAILURE() << "accepted: " << part;
        } catch (const volclip::Error& e) {
            EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
        }
        EXPECT_EQ(session.overlays()[0], spec);
    };
    refused([](scene::OverlaySpec& o) { o.low = 5.0f, o.high = 4.0f; }, "low above high");
    refused([](scene::OverlaySpec& o) { o.low = std::nanf(""); }, "threshold");
    refused([](scene::OverlaySpec& o) { o.opacity = 1.5f; }, "opacity");
    refused([](scene::OverlaySpec& o) { o.colours = "no-such-map"; }, "no-such-map");
    EXPECT_THROW(session.setOverlay(1, spec), volclip::Error);
    EXPECT_THROW(session.removeOverlay(3), volclip::Error);
    EXPECT_THROW(session.addOverlay(dir_ / "missing.nii.gz"), volclip::Error);
    EXPECT_EQ(session.overlays().size(), 1u);
}

TEST_F(ViewerSessionGLTest, RemovingAnOverlayDropsItAtOnceAndUndoBringsItBackIntoTheSpec)
{
    scene::OverlaySpec first, second;
    first.file = "first";
    first.data = gradientOverlay();
    second.file = "second";
    second.data = gradientOverlay();
    second.colours = "cool";
    options_.overlays = {first, second};
    scene::Scene built = scene::build(options_);
    volclip::render::Overlay a, b;
    a.volume = first.data;
    b.volume = second.data;
    b.positive = volclip::render::builtinColourMap(volclip::render::ColourMapName::Cool);
    built.overlays.overlays = {a, b};
    ViewerSession session(options_, std::move(built));
    session.commitStep();
    session.removeOverlay(0);
    EXPECT_FALSE(session.busy());
    ASSERT_EQ(session.scene().overlays.overlays.size(), 1u);
    EXPECT_EQ(session.scene().overlays.overlays[0].volume, second.data) << "the other stays";
    EXPECT_EQ(session.overlays(), std::vector<scene::OverlaySpec>{second});
    session.commitStep();
    ASSERT_TRUE(session.undo());
    session.waitIdle();
    EXPECT_EQ(session.overlays(), (std::vector<scene::OverlaySpec>{first, second}));
    EXPECT_TRUE(session.lastError().empty()) << session.lastError();
}

TEST_F(ViewerSessionGLTest, AnAddedOverlayIsInTheSpecAndTheColourBarIsAStep)
{
    ViewerSession session(options_, scene::build(options_));
    session.commitStep();
    test::writeZMapFile(dir_ / "z.nii.gz");
    session.addOverlay(dir_ / "z.nii.gz");
    session.waitIdle();
    EXPECT_TRUE(session.lastError().empty()) << session.lastError();
    session.commitStep();
    ASSERT_EQ(session.overlays().size(), 1u);
    EXPECT_EQ(session.overlays()[0].file, dir_ / "z.nii.gz");
    EXPECT_EQ(session.overlays()[0].colours, "hot") << "the default look";
    session.setColourBar(true);
    EXPECT_TRUE(session.currentSpec().render.colourBar);
    session.commitStep();
    ASSERT_TRUE(session.undo());
    EXPECT_FALSE(session.colourBar());
    ASSERT_TRUE(session.undo());
    session.waitIdle();
    EXPECT_TRUE(session.overlays().empty());
}

// Movies ----------------------------------------------------------------------------------------

namespace {

/// A headless context for a movie's thread, released (MovieExport makes it current there), and
/// the test's own made current again.
std::unique_ptr<volclip::gl::Context> contextForMovie(volclip::gl::Context& mine)
{
    auto context = volclip::gl::createHeadlessContext();
    context->releaseCurrent();
    mine.makeCurrent();
    return context;
}

} // namespace

TEST_F(ViewerSessionGLTest, KeyframesUndoAndThePreviewStartsWhereTheMovieStarts)
{
    auto session = open();
    scene::MovieSpec movie;
    movie.turntableDeg = 90.0;
    movie.durationS = 1.0;
    movie.fps = 4;
    session->setMovie(movie);
    // The preview: frame 2 of 4 is half of the turn from where the view was, however often it
    // is shown; the movie starts there still.
    session->showMovieFrame(0.5);
    EXPECT_DOUBLE_EQ(session->currentSpec().camera.azimuthDeg, 35.0 + 45.0);
    session->showMovieFrame(0.5);
    EXPECT_DOUBLE_EQ(session->currentSpec().camera.azimuthDeg, 35.0 + 45.0) << "no drift";
    EXPECT_DOUBLE_EQ(session->movieScene(size_).first.camera.azimuthDeg, 35.0);
    // Other changes leave the preview's frame on screen, and the movie's start where it was.
    session->setTfPreset("mr-brain");
    session->waitIdle();
    session->showMovieFrame(0.25);
    EXPECT_DOUBLE_EQ(session->currentSpec().camera.azimuthDeg, 35.0 + 22.5);
    EXPECT_DOUBLE_EQ(session->movieScene(size_).first.camera.azimuthDeg, 35.0);
    // A camera moved otherwise is the movie's new start.
    session->orbit({40.0, 0.0});
    const double orbited = session->currentSpec().camera.azimuthDeg;
    EXPECT_NE(orbited, 35.0 + 45.0);
    EXPECT_DOUBLE_EQ(session->movieScene(size_).first.camera.azimuthDeg, orbited);
    session->commitStep();
    // Keyframes of the view as it is, in time order, one at a time replaced; undo takes them
    // back.
    session->addKeyframe(2.0);
    session->zoomBy(1.5);
    session->addKeyframe(0.0);
    session->addKeyframe(2.0);
    ASSERT_EQ(session->movie().keyframes.size(), 2u);
    EXPECT_EQ(session->movie().keyframes[0].timeS, 0.0);
    EXPECT_NEAR(*session->movie().keyframes[1].zoom, 1.5, 1e-12) << "replaced at the same time";
    session->commitStep();
    ASSERT_TRUE(session->undo());
    EXPECT_TRUE(session->movie().keyframes.empty());
    ASSERT_TRUE(session->redo());
    EXPECT_EQ(session->movie().keyframes.size(), 2u);
    // A movie the spec refuses leaves the one before.
    scene::MovieSpec bad = session->movie();
    bad.fps = 0;
    EXPECT_THROW(session->setMovie(bad), volclip::Error);
    EXPECT_EQ(session->movie().fps, 4);
}

TEST_F(ViewerSessionGLTest, AnExportedMovieIsTheCommandLinesAndACancelledOneLeavesNothing)
{
    options_.clip.mode = volclip::render::ClipMode::Cut; // the head, cut: most of the picture
    auto session = open();
    scene::MovieSpec movie;
    movie.turntableDeg = 90.0;
    movie.durationS = 0.75;
    movie.fps = 4; // 3 frames
    session->setMovie(movie);
    const auto [spec, built] = session->movieScene({64, 64});
    volclip::app::MovieExport exporter;
    exporter.start(contextForMovie(*context_), spec, built, dir_ / "frames/");
    exporter.wait();
    EXPECT_EQ(exporter.takeOutcome(), std::optional<std::string>(""));
    EXPECT_FALSE(exporter.takeOutcome()) << "the outcome is taken once";
    EXPECT_EQ(exporter.progress(), std::make_pair(3, 3));
    // Frame 1 is the scene at 30 degrees more, as `volclip render` renders it.
    scene::SceneSpec still = options_;
    still.render.size = {64, 64};
    still.camera.azimuthDeg += 30.0;
    VOLCLIP_EXPECT_IMAGES_CLOSE("movie-frame-1", io::readPng(dir_ / "frames" / "frame-00001.png"),
                                renderedFromOptions(still), test::kRoundingOnly);
    // Cancelled at once: no movie, no temporary.
    movie.durationS = 60.0;
    session->setMovie(movie);
    const auto [longSpec, longBuilt] = session->movieScene({64, 64});
    exporter.start(contextForMovie(*context_), longSpec, longBuilt, dir_ / "long.avi");
    EXPECT_THROW(exporter.start(contextForMovie(*context_), longSpec, longBuilt, dir_ / "x.avi"),
                 volclip::Error)
        << "one movie at a time";
    exporter.cancel();
    exporter.wait();
    EXPECT_EQ(exporter.takeOutcome(), std::optional<std::string>("cancelled"));
    for (const auto& entry : fs::directory_iterator(dir_))
        EXPECT_EQ(entry.path().filename().string().find("long"), std::string::npos) << entry.path();
}
