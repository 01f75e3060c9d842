#pragma once

#include "volclip/io/Image.h"
#include "volclip/render/Tags.h"
#include "volclip/scene/Scene.h"

#include <glm/glm.hpp>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace volclip::app {

/// What a 3D view carries beside its picture (`--annotate`): on (the default of the viewer), off
/// (the default of `render`), or anonymous (for teaching: no patient name, ID or dates).
enum class AnnotateMode { On, Off, Anonymous };

/// "on", "off", "anonymous" -> the mode; throws Error naming `flag` for anything else.
AnnotateMode annotateModeNamed(const std::string& name, const std::string& flag);

/// The lines at a 3D view's top right, as PACS viewers show them: patient (name, ID), study
/// (date, description), series; for a file that is not DICOM, its name. Anonymous: no name, ID
/// or date.
std::vector<std::string> cornerLines(const scene::Scene& scene, bool anonymous);

/// The window's title: the patient (name, ID) and series of a DICOM volume, else the file.
std::string windowTitle(const scene::Scene& scene, bool anonymous);

/// The letters of the orientation cube's faces turned to the camera, the most frontal first.
std::vector<std::string> cubeFacesTowardCamera(const glm::dmat3& viewRotation);

/// One tagged structure in the legend.
struct LegendEntry {
    std::string name;
    glm::u8vec3 colour{255};
};

/// The legend of a tag set: each visible tag with some opacity, in tag order.
std::vector<LegendEntry> tagLegend(const render::TagSet& tags);

/// The annotations of a 3D view.
struct ViewAnnotations {
    std::vector<std::string> cornerLines; ///< top right
    /// The camera's rotation (view from world), for the orientation cube at the lower left.
    glm::dmat3 viewRotation{1.0};
    bool cube = true;
    std::vector<LegendEntry> legend; ///< lower right
    // No scale bar: volclip's 3D views are perspective, whose scale differs with depth.
};

/// The annotations of a rendered scene in `mode` (none when off).
ViewAnnotations sceneAnnotations(const scene::Scene& scene, const render::OrbitCamera& camera,
                                 AnnotateMode mode);

/// Draw them over the rectangle at `topLeft` of `size` pixels, every length `scale` times the
/// interface's (a screenshot at a multiplier keeps its proportions).
void drawAnnotations(ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                     const ViewAnnotations& annotations, float scale = 1.0f);

/// The picture with the annotations burnt in, at `scale` times the interface's lengths: drawn
/// with Dear ImGui in a context of its own and rasterised on the CPU (no GL), so that the
/// viewer's screenshots and headless `render --annotate` get the same pixels. The caller's
/// ImGui context, if any, is current again on return. Dear ImGui's current context is one for
/// the process: call it from the thread that runs the interface (the viewer's), or one at a time.
void annotateImage(io::Image& image, const ViewAnnotations& annotations, float scale = 1.0f);

/// For sidecars: {"corner_text": [...], "orientation": [letters facing the camera],
/// "legend": [names], "scale_bar": false}.
nlohmann::json annotationsJson(const ViewAnnotations& annotations);

} // namespace volclip::app
