#pragma once

#include "Annotation.h"
#include "volclip/scene/Scene.h"

#include <filesystem>
#include <optional>
#include <vector>

namespace volclip::app {

struct ViewerOptions {
    /// Quit after this many frames (scripted runs and tests); 0 runs until the window closes.
    int maxFrames = 0;
    /// Save the 3D view here before quitting.
    std::optional<std::filesystem::path> screenshotOnExit;
    /// The spec the scene came from: the session edits it, P saves it with the current camera
    /// as a preset (volclip-preset-N.json in the current folder), and so does quitting to
    /// `presetOnExit`.
    scene::SceneSpec spec;
    /// The builder that built the scene, which the viewer's own builds go on with (re-using the
    /// volume and label maps it read); none: a new one.
    std::shared_ptr<scene::SceneBuilder> builder;
    std::optional<std::filesystem::path> presetOnExit;
    /// A script of viewer actions (ViewerScript.h) run one per frame; the viewer quits after
    /// its last step.
    std::optional<std::filesystem::path> script;
    /// Files and folders to open once the window is up, as if dropped on it.
    std::vector<std::filesystem::path> openAtStart;
    /// openAtStart is a DICOM folder of several series: the views stay empty, saying "choose a
    /// series", until one opens (the scene given is only a placeholder).
    bool chooseSeries = false;
    /// What the views carry beside the pictures (`view --annotate`): the patient, study and
    /// series text, window and slice position ("on"); none of it ("off"); or all but the
    /// patient's name, ID and the dates, for teaching ("anonymous"). The title follows it.
    AnnotateMode annotate = AnnotateMode::On;
    /// One record per interface frame, written here on quit (docs/cli.md, `view --stats`).
    std::optional<std::filesystem::path> statsFile;
};

/// The interactive viewer: a GLFW window with Dear ImGui panels (data, transfer function,
/// labels, clip, presets, screenshot), the 3D view and three slice views (docs/viewer.md).
/// 3D view: left drag orbits, Shift+left or middle drag pans, right drag or the wheel zooms,
/// Ctrl+left drag moves the clip object. Keys: R reset, 1-6 standard views, S screenshot,
/// P save preset, Q or Esc quit. Throws Error when no window can be opened or a script is bad.
int runViewer(scene::Scene scene, const ViewerOptions& options);

} // namespace volclip::app
