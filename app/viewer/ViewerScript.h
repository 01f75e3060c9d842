#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace volclip::app {

/// One line of a viewer script: a verb and its words.
struct ScriptStep {
    int line = 0;
    std::string verb;
    std::vector<std::string> args;
};

/// A scripted viewer session (`volclip view --script FILE`): one action per line, `#` starts a
/// comment. The verbs are the viewer's own actions (docs/viewer.md lists them):
///   preset NAME|FILE, technique NAME, mode probe|cut, clipping on|off, clip-label ID on|off,
///   clip-translate X,Y,Z, clip-rotate AX,AY,AZ, clip-scale S, drag-clip DX DY (pixels, as a
///   Ctrl+left drag in the 3D view), orbit DX DY, pan DX DY, zoom F, view SIDE, reset,
///   tf NAME, window WIDTH LEVEL, tags on|off, label ID shown|hidden|tagged|untagged|kept|clipped,
///   crosshair X,Y,Z, screenshot FILE.png [MULTIPLIER], window-screenshot FILE.png,
///   save-preset FILE.json, frames N, quit; opening data: drop PATH... (as a drop on the
///   window), open-series N (of the DICOM folder listed), panel-state FILE.json (what the Data
///   panel shows), hold-worker on|off (the worker waits: what the viewer shows while it loads);
///   overlays (N counts from 1): overlay FILE, overlay-threshold N LOW [HIGH],
///   overlay-colours N MAP [NEGATIVE_MAP], overlay-opacity N A, overlay-style N blend|on-top,
///   overlay-clipped N on|off, overlay-remove N, colour-bar on|off; movies (the Movie panel):
///   keyframe [T] (the camera and clip transform now, at T seconds; the movie becomes one of
///   keyframes), keyframe-remove N,
///   movie-mode turntable [DEGREES]|sweep [X,Y,Z,NX,NY,NZ:A:B]|keyframes, movie-length SECONDS
///   [FPS], movie-size WxH, scrub T, movie FILE [SECONDS] (written before the next step; SECONDS
///   for this movie only), movie-start FILE [SECONDS], movie-cancel, movie-wait, movie-state
///   FILE.json (what the Movie panel shows).
struct ViewerScript {
    std::filesystem::path file;
    std::vector<ScriptStep> steps;
    /// "FILE:LINE: " for messages about a step.
    std::string where(const ScriptStep& step) const;
};

/// Read and check a script (verbs and the number of their words) before any window opens.
/// Throws Error "FILE:LINE: problem".
ViewerScript readViewerScript(const std::filesystem::path& file);

} // namespace volclip::app
