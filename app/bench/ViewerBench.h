#pragma once

#include <glm/glm.hpp>

#include <string>

namespace volclip::app {

/// `volclip bench --viewer`: the viewer (this program's `view`) on the left-hemisphere-cut
/// preset at a `viewSize` 3D view, under Xvfb when no display is set (or the display given),
/// runs a scripted drag of the mouse: an orbit, a drag of the clip object, a drag of a transfer
/// function point, each `dragSeconds` long. From its --stats records it prints and writes as
/// JSON: the interface frame time (between frames, median and p95, overall and while a full
/// frame renders), the interface frames' own time, drag frames per second and their cost, full
/// frames per second, and the time from each release to the full picture (docs/viewer.md).
int runViewerBench(glm::ivec2 viewSize, double dragSeconds, const std::string& jsonPath);

} // namespace volclip::app
