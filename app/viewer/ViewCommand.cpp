#include "ViewCommands.h"
#include "SceneFlags.h"
#include "Viewer.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/io/OutputFiles.h"

#include <filesystem>
#include <memory>

namespace volclip::app {

CommandRunner addViewCommand(CLI::App& root)
{
    struct Options {
        SceneFlags scene;
        std::string file;
        int frames = 0;
        std::string screenshot;
        std::string savePreset;
        std::string script;
        std::string stats;
        std::string annotate = "on";
    };
    auto options = std::make_shared<Options>();
    CLI::App* command =
        root.add_subcommand("view", "Open the interactive viewer (needs a display)");
    command->add_option("FILE", options->file,
                        "MR volume (a file, or a DICOM folder); default: the demo volume");
    addSceneFlags(*command, options->scene);
    command
        ->add_option("--annotate", options->annotate,
                     "on: patient, study, series, window and slice text on the views (default); "
                     "off: none; anonymous: without the patient's name, ID and dates")
        ->check(CLI::IsMember({"on", "off", "anonymous"}));
    command->add_option("--frames", options->frames, "quit after N frames (scripted runs)")
        ->check(nonNegativeNumber());
    command->add_option("--screenshot", options->screenshot, "save the last frame as PNG on quit");
    command->add_option("--save-preset", options->savePreset,
                        "save the scene, with the camera as left, as a preset on quit");
    command->add_option("--stats", options->stats,
                        "write one record per interface frame to FILE.json on quit (docs/cli.md)");
    command
        ->add_option("--script", options->script,
                     "run the viewer actions in FILE, one per line, then quit (docs/viewer.md)")
        ->check(CLI::ExistingFile);
    return [options] {
        ViewerOptions viewer;
        // A DICOM folder of several series, none chosen: the viewer lists them (the Data
        // panel) with empty views until the user picks one. A bad folder is refused here.
        // (The scan reads headers only; the viewer's worker reads them again for its listing.)
        const std::filesystem::path file = options->file;
        std::error_code error;
        const bool dicomTree = std::filesystem::is_directory(file, error) ||
                               file.filename() == "DICOMDIR" || file.filename() == "dicomdir";
        if (!file.empty() && options->scene.spec.series.empty() && dicomTree &&
            io::listDicomSeries(file).size() > 1) {
            viewer.openAtStart = {file};
            viewer.chooseSeries = true;
        } else if (!file.empty())
            options->scene.spec.volume = file;
        viewer.maxFrames = options->frames;
        viewer.annotate = annotateModeNamed(options->annotate, "--annotate");
        if (!options->screenshot.empty()) viewer.screenshotOnExit = options->screenshot;
        if (!options->savePreset.empty()) {
            io::checkOutputPath(options->savePreset, {".json"}, "--save-preset");
            viewer.presetOnExit = options->savePreset;
        }
        if (!options->script.empty()) viewer.script = options->script;
        // Before the window opens: a path that cannot be written ends here.
        if (!options->stats.empty()) {
            io::checkWritableOutput(options->stats, {".json"}, "--stats");
            viewer.statsFile = options->stats;
        }
        viewer.builder = std::make_shared<scene::SceneBuilder>();
        Scene scene = buildScene(options->scene.finish(), &options->scene, viewer.builder.get());
        viewer.spec = scene.spec; // its label names resolved
        return runViewer(std::move(scene), viewer);
    };
}

} // namespace volclip::app
