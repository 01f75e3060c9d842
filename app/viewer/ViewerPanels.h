#pragma once

#include "ViewerSession.h"

#include <imgui.h>

#include <string>
#include <vector>

namespace volclip::app {

/// What the side panel keeps between frames: the choices that are not scene options, text
/// being typed, and requests the viewer carries out after the panel is drawn.
struct PanelState {
    bool overlayOn = true;   // label overlay on the slices
    bool clipOutline = true; // clip objects' cross-sections on the slices
    int screenshotMultiplier = 1;
    std::string lastScreenshot;
    bool screenshotRequested = false;
    std::string windowScreenshot; // a window screenshot to take after this frame
    char presetFile[512] = "";
    char savePresetFile[512] = "volclip-preset.json";
    char shape[256] = "sphere:0,0,0,30";
    ImGuiTextFilter labelFilter;
    std::string message;
    // Opacity curve editor.
    int histogramScene = -1;      // the session's sceneVersion() it was made for
    std::vector<float> histogram; // log counts, 0..1
    double curveMaxOpacity = 0.0;
    int draggedPoint = -1;
};

/// The side panel (data, transfer function, labels, clip, presets, screenshot) at `origin`.
/// Every change goes through `session`.
void drawPanels(ViewerSession& session, PanelState& panel, ImVec2 origin, ImVec2 size,
                glm::ivec2 viewSize);

} // namespace volclip::app
