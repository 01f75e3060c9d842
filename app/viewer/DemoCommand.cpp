#include "ViewCommands.h"
#include "SceneFlags.h"
#include "Viewer.h"

#include "volclip/gl/Context.h"
#include "volclip/io/Image.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/SceneGpu.h"

#include <algorithm>
#include <cstdio>
#include <memory>

namespace volclip::app {

namespace {

struct DemoView {
    const char* file;
    const char* tf;
    double azimuthDeg;
    double elevationDeg;
};

// The head from the front and the side, the brain through the scalp, and a MIP.
constexpr DemoView kDemoViews[] = {
    {"demo-anterior.png", "mr-default", 0.0, 0.0},
    {"demo-left.png", "mr-default", 90.0, 10.0},
    {"demo-oblique.png", "mr-default", 35.0, 25.0},
    {"demo-translucent.png", "mr-translucent", 30.0, 15.0},
    {"demo-mip.png", "mip", 90.0, 0.0},
};

constexpr const char* kViewerPreset = "left-hemisphere-cut";

int renderDemoPictures(const std::filesystem::path& folder)
{
    std::filesystem::create_directories(folder);
    const Scene base = buildScene({});
    std::fprintf(stderr, "volclip demo: no display; rendering %s to %s/\n", base.volumeName.c_str(),
                 folder.string().c_str());
    const auto context = gl::createHeadlessContext();
    render::RayCaster rayCaster(*base.volume);
    for (const DemoView& view : kDemoViews) {
        Scene scene = base;
        scene.tf = render::transferFunctionPreset(view.tf, scene.window);
        scene.settings.shading = scene.tf.shading;
        scene.camera.azimuthDeg = view.azimuthDeg;
        scene.camera.elevationDeg = view.elevationDeg;
        rayCaster.setTransferFunction(scene.tf);
        const auto path = folder / view.file;
        io::writePng(rayCaster.render(scene.camera, scene.settings), path);
        std::printf("%s\n", path.string().c_str());
    }

    // The upper right quarter of the head cut away (exact depth-peel clipping of a box), the
    // cut face lit with the box's normal.
    Scene cut = base;
    const glm::dvec3 centre = base.volume->grid.centreWorld();
    const double reach = 2.0 * render::boundingRadiusMm(base.volume->grid);
    segmentation::Shape box;
    box.kind = segmentation::Shape::Kind::Box;
    box.boxMin = {centre.x, centre.y - reach, centre.z};
    box.boxMax = centre + reach;
    scene::ClipSpec clip;
    clip.objects = {scene::ClipObjectSpec::ofShape(box)};
    rayCaster.setTransferFunction(cut.tf);
    rayCaster.setClipSet(scene::buildClipSet(clip, *cut.volume, {}));
    cut.camera.azimuthDeg = -50.0;
    cut.camera.elevationDeg = 25.0;
    const auto path = folder / "demo-cutaway.png";
    io::writePng(rayCaster.render(cut.camera, cut.settings), path);
    std::printf("%s\n", path.string().c_str());

    // The shipped presets show what the tool is for; they need the atlas data.
    if (base.volumeName == "phantom") {
        std::fprintf(stderr, "volclip demo: mricron-data is not installed; skipping the presets\n");
        return 0;
    }
    for (const std::string& name : scene::shippedPresetNames()) {
        const Scene scene = buildScene(scene::loadPreset(scene::findPreset(name)));
        render::RayCaster presetCaster(*scene.volume);
        scene::uploadScene(presetCaster, scene);
        const auto presetPath = folder / ("preset-" + name + ".png");
        io::writePng(presetCaster.render(scene.camera, scene.settings), presetPath);
        std::printf("%s\n", presetPath.string().c_str());
    }
    return 0;
}

/// The scene the viewer opens on: a shipped preset with the demo data, else the phantom's
/// defaults.
scene::SceneSpec demoSceneSpec()
{
    const std::vector<std::string> names = scene::shippedPresetNames();
    const bool shipped = std::find(names.begin(), names.end(), kViewerPreset) != names.end();
    if (!scene::demoVolumePath().empty() && shipped)
        return scene::loadPreset(scene::findPreset(kViewerPreset));
    return {};
}

} // namespace

CommandRunner addDemoCommand(CLI::App& root)
{
    struct Options {
        std::string output = "out";
        bool headless = false;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand(
        "demo", "Viewer on the demo data; without a display, demo pictures under out/");
    command->add_option("--output", options->output, "folder for the pictures (default out)");
    command->add_flag("--headless", options->headless, "render the pictures even with a display");
    return [options] {
        if (displayAvailable() && !options->headless) {
            ViewerOptions viewer;
            viewer.spec = demoSceneSpec();
            viewer.builder = std::make_shared<scene::SceneBuilder>();
            return runViewer(buildScene(viewer.spec, nullptr, viewer.builder.get()), viewer);
        }
        return renderDemoPictures(options->output);
    };
}

} // namespace volclip::app
