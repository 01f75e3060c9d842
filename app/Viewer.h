#pragma once

#include "Scene.h"

#include <filesystem>
#include <optional>

namespace volclip::app {

struct ViewerOptions {
    /// Quit after this many frames (scripted runs and tests); 0 runs until the window closes.
    int maxFrames = 0;
    /// Save the last frame here before quitting.
    std::optional<std::filesystem::path> screenshotOnExit;
    /// The options the scene came from: P saves them, with the current camera, as a preset
    /// (volclip-preset-N.json in the current folder), and so does quitting to `presetOnExit`.
    std::optional<SceneOptions> sceneOptions;
    std::optional<std::filesystem::path> presetOnExit;
};

/// The interactive viewer: a GLFW window showing the volume. Left drag orbits, wheel or right
/// drag zooms, R resets the camera, S saves a screenshot (PNG in the current folder), P saves
/// the scene as a preset, Q or Esc quits. While the user drags, the step doubles so the picture follows the mouse; the next
/// still frame is full quality. Throws Error when no window can be opened.
int runViewer(Scene scene, const ViewerOptions& options);

} // namespace volclip::app
