#include "Commands.h"
#include "Annotation.h"
#include "JsonFile.h"
#include "SceneFlags.h"
#include "Timing.h"

#include "volclip/gl/Context.h"
#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/io/Image.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/SceneGpu.h"
#include "volclip/segmentation/LabelSelection.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

namespace volclip::app {

namespace {

/// The scene's spec as --save-preset saves it; portable: its labels named by the label table,
/// the names given kept as given (`given`: finish()'s spec).
scene::SceneSpec presetSpecOf(const Scene& scene, const scene::SceneSpec& given, bool portable)
{
    if (!portable) return scene.spec;
    if (!scene.labelTable)
        throw Error("--portable: " +
                    (scene.spec.labels.empty()
                         ? std::string("there is no label map")
                         : scene.spec.labels.string() + " has no label table") +
                    " to name the labels by (--label-table gives one)");
    const std::string tableName = scene.spec.labelTable.empty()
                                      ? "the label table of " + scene.spec.labels.string()
                                      : scene.spec.labelTable.string();
    return scene::portableSpec(scene.spec, *scene.labelTable, tableName, &given);
}

} // namespace

CommandRunner addRenderCommand(CLI::App& root)
{
    struct Options {
        SceneFlags scene;
        std::string output;
        std::string renderer = "gpu";
        std::string compositor = "raycast";
        std::string stats;
        std::string savePreset;
        std::string annotate = "off";
        bool portable = false;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand("render", "Render a volume to a PNG, headless");
    addSceneFlags(*command, options->scene);
    command->add_option("--output", options->output, "PNG file to write")->required();
    command->add_option("--renderer", options->renderer, "gpu (default) or reference (CPU)")
        ->check(CLI::IsMember({"gpu", "reference"}));
    command
        ->add_option("--compositor", options->compositor,
                     "raycast (default) or slices: the paper's view-aligned 3D-texture slicing "
                     "(GPU only; MIP is always ray cast)")
        ->check(CLI::IsMember({"raycast", "slices"}));
    command->add_option("--stats", options->stats, "JSON file with timings and settings");
    command->add_option("--save-preset", options->savePreset,
                        "also write the scene as a preset (JSON) to load with --preset");
    command->add_flag("--portable", options->portable,
                      "with --save-preset: name the labels by their names in the label table "
                      "instead of their IDs, so that the preset fits any subject whose label "
                      "table has those names");
    command
        ->add_option("--annotate", options->annotate,
                     "off (default): the picture alone; on: the orientation cube, the legend of "
                     "the tags and the patient, study and series text burnt in; anonymous: the "
                     "same without the patient's name, ID and dates")
        ->check(CLI::IsMember({"on", "off", "anonymous"}));

    return [options] {
        io::checkOutputPath(options->output, {".png"}, "--output");
        if (!options->stats.empty()) io::checkOutputPath(options->stats, {".json"}, "--stats");
        if (!options->savePreset.empty())
            io::checkOutputPath(options->savePreset, {".json"}, "--save-preset");
        if (options->portable && options->savePreset.empty())
            throw Error("--portable needs --save-preset");
        const auto loadStart = Clock::now();
        if (options->compositor == "slices" && options->renderer == "reference")
            throw Error("--compositor slices: the reference renderer casts rays only");
        const scene::SceneSpec spec = options->scene.finish();
        Scene scene = buildScene(spec, &options->scene);
        // Before anything is written: a label without a name refuses --portable.
        const scene::SceneSpec presetSpec = presetSpecOf(scene, spec, options->portable);
        if (options->compositor == "slices") scene.settings.compositor = render::Compositor::Slices;
        const double loadSeconds = secondsSince(loadStart);

        double prepareSeconds = 0.0;
        double renderSeconds = 0.0;
        std::string rendererName = "reference (CPU)";
        io::Image image;
        std::vector<int> clipLayers;
        if (options->renderer == "gpu") {
            const auto prepareStart = Clock::now();
            const auto context = gl::createHeadlessContext();
            rendererName = context->description();
            render::RayCaster rayCaster(*scene.volume);
            for (const std::string& warning : rayCaster.warnings()) warn(warning);
            scene::uploadScene(rayCaster, scene);
            prepareSeconds = secondsSince(prepareStart);
            const auto renderStart = Clock::now();
            image = rayCaster.render(scene.camera, scene.settings);
            renderSeconds = secondsSince(renderStart);
            clipLayers = rayCaster.clipLayerCounts();
            if (rayCaster.clipPeelCapReached())
                warn("depth-peel stopped at its cap of " +
                     std::to_string(scene.clips.maxPeelLayers) +
                     " layers; raise --clip-peel-layers for exact clipping");
        } else {
            const auto renderStart = Clock::now();
            image = reference::renderReference(
                {*scene.volume, scene.tf, scene.camera, scene.settings, scene.clips, scene.tags,
                 scene.fade, reference::ReferenceClipping::AsTechniques, scene.overlays});
            renderSeconds = secondsSince(renderStart);
        }
        const AnnotateMode annotate = annotateModeNamed(options->annotate, "--annotate");
        const ViewAnnotations annotations = sceneAnnotations(scene, scene.camera, annotate);
        // The colour bar is the spec's (--colour-bar), burnt in with --annotate off too.
        const bool burnIn = annotate != AnnotateMode::Off || !annotations.colourBars.empty();
        if (burnIn) annotateImage(image, annotations);
        io::writePng(image, options->output);
        std::cout << options->output << '\n';
        if (!options->savePreset.empty()) scene::savePreset(presetSpec, options->savePreset);

        if (!options->stats.empty()) {
            nlohmann::json stats = {
                {"volume", scene.volumeName},
                {"preset", options->scene.presetPath},
                {"dims",
                 {scene.volume->grid.dims.x, scene.volume->grid.dims.y, scene.volume->grid.dims.z}},
                {"renderer", rendererName},
                {"compositor", options->compositor},
                {"tf", spec.tf.points ? "custom" : nameOf(spec.tf.preset)},
                {"window", {scene.window.low, scene.window.high}},
                {"size", {scene.settings.size.x, scene.settings.size.y}},
                {"step_voxels", scene.settings.stepVoxels},
                {"shading", scene.settings.shading},
                {"background",
                 {scene.settings.background.r, scene.settings.background.g,
                  scene.settings.background.b}},
                {"azimuth", scene.camera.azimuthDeg},
                {"elevation", scene.camera.elevationDeg},
                {"zoom", scene.camera.zoom},
                {"load_s", loadSeconds},
                {"prepare_s", prepareSeconds},
                {"render_s", renderSeconds},
            };
            if (burnIn) stats["annotations"] = annotationsJson(annotations);
            if (!scene.clips.empty()) {
                stats["clip"] = {
                    {"objects", scene.clips.objects.size()},
                    {"technique", render::clipTechniqueName(scene.clips.objects[0].technique)},
                    {"mode", nameOf(scene.clips.mode)},
                    {"depth_layers", clipLayers},
                };
            }
            if (!scene.tags.empty())
                stats["tags"] = {
                    {"count", scene.tags.styles.size()},
                    {"boundaries", scene.tags.smoothBoundaries ? "smooth" : "nearest"}};
            if (!scene.fade.empty())
                stats["fade"] = {
                    {"labels", segmentation::formatLabelIds(scene.spec.fade.labels)},
                    {"width_mm", spec.fade.widthMm},
                    {"context", spec.fade.context},
                    {"dims",
                     {scene.fade.grid.dims.x, scene.fade.grid.dims.y, scene.fade.grid.dims.z}}};
            writeJsonFile(options->stats, stats);
        }
        return 0;
    };
}

bool displayAvailable()
{
    const char* x = std::getenv("DISPLAY");
    const char* wayland = std::getenv("WAYLAND_DISPLAY");
    return (x && *x) || (wayland && *wayland);
}

} // namespace volclip::app
