#pragma once

#include "volclip/io/Image.h"
#include "volclip/render/Overlay.h"
#include "volclip/render/Tags.h"
#include "volclip/scene/Scene.h"

#include <glm/glm.hpp>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include <optional>
#include <mutex>
#include <string>
#include <utility>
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

/// The colour bar of one overlay: its map from the low threshold (bottom) to the high one (top),
/// and for an overlay with values below 0 its negative map below that, from -low (top) to -high
/// (bottom).
struct ColourBar {
    std::string name; ///< the overlay's file name, without its folder
    float low = 0.0f;
    float high = 1.0f;
    render::ColourMap positive;
    std::optional<render::ColourMap> negative; ///< when the overlay has values below 0
    /// The spec's names of the maps (a built-in name or a colour table file), for sidecars.
    std::string colours;
    std::string negativeColours;
};

/// The colour bars of a scene's overlays, one per overlay in order; `specs` (the scene's spec's
/// overlays, the same in number) name them, and may be empty.
std::vector<ColourBar> colourBars(const render::OverlaySet& overlays,
                                  const std::vector<scene::OverlaySpec>& specs);

/// Where colour bars go: the top left of their first column (window or picture pixels), the
/// length of one bar, and the interface scale. Each bar is a column of its own, left to right.
struct ColourBarFrame {
    glm::vec2 origin{0.0f};
    float length = 100.0f;
    float scale = 1.0f;
};

/// The colour bars' place in a 3D view's rectangle: down its left edge, below the frame time the
/// viewer writes at the top left and above the orientation cube.
ColourBarFrame colourBarFrame3D(glm::vec2 topLeft, glm::vec2 size, float scale);

/// Where one colour bar is drawn, in whole pixels: its bars ([min, max), rows of one colour each,
/// the top row the high end of the positive bar and the -low end of the negative one) and the
/// boxes its threshold labels are written in (high, low, then -low, -high), right of the bar
/// within its length, each against the end it names.
struct ColourBarPlace {
    glm::ivec2 positiveMin{0}, positiveMax{0};
    bool hasNegative = false;
    glm::ivec2 negativeMin{0}, negativeMax{0};
    std::vector<std::pair<glm::ivec2, glm::ivec2>> labelBoxes;
};
std::vector<ColourBarPlace> colourBarPlaces(const std::vector<ColourBar>& bars,
                                            const ColourBarFrame& frame);

/// The colour of pixel row `row` of a bar `length` rows long whose top row shows t = 1 (the
/// positive bar; the negative one runs from -low at the top, t = 0, down to -high, t = 1).
glm::vec3 colourBarRowColour(const render::ColourMap& map, int row, int length, bool negative);

/// Draw the bars with their labels (the thresholds, the overlay's name above each).
void drawColourBars(ImDrawList* draw, const std::vector<ColourBar>& bars,
                    const ColourBarFrame& frame);

/// The annotations of a 3D view.
struct ViewAnnotations {
    std::vector<std::string> cornerLines; ///< top right
    /// The camera's rotation (view from world), for the orientation cube at the lower left.
    glm::dmat3 viewRotation{1.0};
    bool cube = true;
    std::vector<LegendEntry> legend; ///< lower right
    /// The overlays' colour bars, down the left edge (when the spec's render.colourBar is on).
    std::vector<ColourBar> colourBars;
    // No scale bar: volclip's 3D views are perspective, whose scale differs with depth.
};

/// The annotations of a rendered scene in `mode` (none when off), and the colour bars of its
/// overlays whatever the mode, when its spec's render.colourBar is on.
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
/// Dear ImGui's current context is one for the whole process: every use of ImGui, on any thread,
/// holds this lock (annotateImage takes it; the viewer holds it while it builds and draws its
/// interface), so that a movie's frames can be annotated beside the viewer's interface.
std::recursive_mutex& imguiMutex();

void annotateImage(io::Image& image, const ViewAnnotations& annotations, float scale = 1.0f);

/// For sidecars: {"corner_text": [...], "orientation": [letters facing the camera],
/// "legend": [names], "scale_bar": false, "colour_bars": [{"overlay": file name, "low", "high",
/// "colours": name, "negative_colours": name, or null without values below 0}]}.
nlohmann::json annotationsJson(const ViewAnnotations& annotations);

} // namespace volclip::app
