#include "Viewer.h"
#include "Annotation.h"
#include "ClipHandles.h"
#include "SliceView.h"
#include "Timing.h"
#include "ViewerPanels.h"
#include "ViewerScript.h"
#include "ViewerSession.h"
#include "InputQueue.h"
#include "JsonFile.h"
#include "MovieExport.h"
#include "ViewRenderer.h"

#include "volclip/gl/Context.h"
#include "volclip/gl/GlObject.h"
#include "volclip/gl/Readback.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/movie/MovieWriter.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Text.h"
#include "volclip/core/Error.h"
#include "volclip/core/Text.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/core/Message.h"
#include "volclip/render/Camera.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <epoxy/gl.h>
#include <imgui.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

namespace volclip::app {

namespace {

constexpr float kPanelWidth = 360.0f;

/// One of the three slice views: what it last drew, so it redraws only on change.
struct SliceViewState {
    SliceAxis axis = SliceAxis::Axial;
    SliceFrame frame;
    PictureTexture texture;
    std::string drawnKey;
    // Where it was drawn last: the view's rectangle, and its picture's origin and pixels per
    // slice pixel (window pixels).
    ImVec2 topLeft{0, 0}, size{0, 0}, imageOrigin{0, 0};
    double scale = 1.0;

    /// The slice pixel under window pixel `at`.
    glm::dvec2 pixelAt(glm::dvec2 at) const
    {
        return {(at.x - imageOrigin.x) / scale - 0.5, (at.y - imageOrigin.y) / scale - 0.5};
    }
    bool contains(glm::dvec2 at) const
    {
        return at.x >= topLeft.x && at.y >= topLeft.y && at.x < topLeft.x + size.x &&
               at.y < topLeft.y + size.y;
    }
};

std::array<SliceViewState, 3> sliceViews()
{
    std::array<SliceViewState, 3> views;
    views[0].axis = SliceAxis::Axial;
    views[1].axis = SliceAxis::Coronal;
    views[2].axis = SliceAxis::Sagittal;
    return views;
}

/// What the 3D view last asked the render thread for.
struct AskedFrame {
    int version = -1;
    glm::ivec2 size{0};
    bool interacting = false;
};

/// One interface frame, for --stats (docs/cli.md).
struct FrameRecord {
    double tMs = 0.0;
    double uiMs = 0.0;
    std::optional<double> viewMs; ///< of the 3D frame this interface frame showed first
    bool interacting = false;
    glm::ivec2 viewSize{0};
    glm::ivec2 renderSize{0};
};

/// A mouse drag a script makes (the mouse-drag verb): events into the input queue, as GLFW's
/// callbacks would append them, over the drag's time.
struct SyntheticDrag {
    bool active = false;
    int button = 0;
    int modifierKey = -1; // GLFW_KEY_LEFT_CONTROL, ..._SHIFT, or none
    std::string target;   // view, panel, tf-point:N or X,Y: where it starts
    glm::dvec2 from{0.0}, delta{0.0};
    double seconds = 1.0;
    enum class Phase { ToStart, Press, Move, Release } phase = Phase::ToStart;
    int framesWaited = 0; // for its target to be drawn
    bool wait = true;     // the next step waits for the release (nowait: runs during the drag)
    Clock::time_point start;
};

struct Viewer {
    Viewer(ViewerSession& s, const ViewerOptions& o, GLFWwindow* w, ViewRenderer& r)
        : session(s), options(o), window(w), renderer(r)
    {
    }
    ViewerSession& session;
    const ViewerOptions& options;
    GLFWwindow* window;
    ViewRenderer& renderer;
    InputQueue input;
    PanelState panel;
    glm::ivec2 viewSize{1};
    /// Anything dragged (the view, a slider, the curve): frames are reduced while it moves.
    bool interacting = false;
    AskedFrame asked;
    int seenVersion = -1;
    Clock::time_point lastChange = Clock::now();
    /// What a drag frame and a full frame cost per pixel so far (ms; 0 unknown).
    double dragMsPerPixel = 0.0;
    double fullMsPerPixel = 0.0;
    std::array<SliceViewState, 3> slices = sliceViews();
    std::vector<FrameRecord> records;
    SyntheticDrag drag;
    Clock::time_point lastWheel{};
    /// Where the 3D view and the panel lie in the window (pixels, as drawn last).
    ImVec2 viewOrigin{0, 0}, panelSize{0, 0};
    /// Whether the layout shows the 3D view (frames are asked for only then).
    bool show3D = true;
    /// The session's openVersion() seen last: an open that ends well clears the panel's message.
    int seenOpenVersion = 0;
    /// The views are empty until a series of the folder listed at start opens
    /// (ViewerOptions::chooseSeries); the scene they would show is a placeholder.
    bool chooseSeries = false;
    int placeholderScene = 0;
    /// The scene whose names the window's title shows.
    int titledScene = -1;
    std::string title;
    /// What lies under the cursor on a slice this frame, and on which.
    std::optional<PointReadout> hover;
    SliceAxis hoverAxis = SliceAxis::Axial;
    /// The hover is over the 3D view, at the first visible sample this deep (mm) into the volume.
    bool hoverIn3D = false;
    double hoverDepthMm = 0.0;
    /// A clip handle held by the left button: what it grabbed, on which view (3 for the 3D
    /// view, else the slice's index), and the shape, plane and transform at the press, the
    /// world point pressed (on a slice; in 3D, the handle's point) and the window point.
    std::optional<ClipGrab> grab;
    int grabView = -1;
    segmentation::Shape grabShape;
    render::ClipPlane grabPlane;
    glm::dmat4 grabWorldFromObject{1.0};
    glm::dvec3 grabFrom{0.0}, grabDirection{0.0};
    glm::dvec2 grabMouse{0.0}, grabLastMouse{0.0};
    /// The cursor at the last frame, for picking in 3D once it rests.
    glm::dvec2 lastMouse{-1.0};
    /// The last 3D pick, kept while the cursor, the view and the session stay as they were.
    reference::RayPick picked;
    glm::ivec2 pickedSize{0};
    int pickedVersion = -1;
    /// The movie being written (the Movie panel, the movie verbs).
    MovieExport movie;
    bool quit = false;
};

// GLFW's callbacks append to the input queue (InputQueue.h); ImGui reads it a frame at a time.
Viewer* viewerOf(GLFWwindow* window)
{
    return static_cast<Viewer*>(glfwGetWindowUserPointer(window));
}

void onKey(GLFWwindow* window, int key, int, int action, int)
{
    if (Viewer* viewer = viewerOf(window); viewer && action != GLFW_REPEAT)
        viewer->input.push({InputEvent::Type::Key, key, action == GLFW_PRESS, 0, 0.0, 0.0});
}

void onCharacter(GLFWwindow* window, unsigned codepoint)
{
    if (Viewer* viewer = viewerOf(window))
        viewer->input.push({InputEvent::Type::Character, 0, false, codepoint, 0.0, 0.0});
}

void onMouseButton(GLFWwindow* window, int button, int action, int)
{
    if (Viewer* viewer = viewerOf(window)) {
        // Where the button went down, in case no move was reported before it.
        double x = 0.0, y = 0.0;
        glfwGetCursorPos(window, &x, &y);
        viewer->input.push({InputEvent::Type::MouseMove, 0, false, 0, x, y});
        viewer->input.push(
            {InputEvent::Type::MouseButton, button, action == GLFW_PRESS, 0, 0.0, 0.0});
    }
}

void onCursor(GLFWwindow* window, double x, double y)
{
    if (Viewer* viewer = viewerOf(window))
        viewer->input.push({InputEvent::Type::MouseMove, 0, false, 0, x, y});
}

void onScroll(GLFWwindow* window, double x, double y)
{
    if (Viewer* viewer = viewerOf(window))
        viewer->input.push({InputEvent::Type::Scroll, 0, false, 0, x, y});
}

void onCursorEnter(GLFWwindow* window, int entered)
{
    // Left: no hover stays on what the cursor was over.
    if (Viewer* viewer = viewerOf(window); viewer && !entered)
        viewer->input.push({InputEvent::Type::MouseMove, 0, false, 0, -FLT_MAX, -FLT_MAX});
}

void onFocus(GLFWwindow* window, int focused)
{
    if (Viewer* viewer = viewerOf(window))
        viewer->input.push({InputEvent::Type::Focus, 0, focused != 0, 0, 0.0, 0.0});
}

/// GLFW's drop callback: files and folders dropped on the window open in the session. The
/// `drop` script verb calls it too, so that a script drops as the desktop does.
void onDrop(GLFWwindow* window, int count, const char** paths)
{
    Viewer* viewer = viewerOf(window);
    if (!viewer || count <= 0) return;
    viewer->session.open(std::vector<std::filesystem::path>(paths, paths + count));
}

void saveWindowScreenshot(const glm::ivec2 size, const std::filesystem::path& path)
{
    io::checkOutputPath(path, {".png"}, "window-screenshot");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    io::writePng(gl::readPixels(size), path);
}

/// The 3D view: the ray caster's picture, mouse camera and clip dragging, the crosshair, the
/// frame time and the worker's progress.
/// A slice's scale bar: a round length (1, 2 or 5 times a power of ten mm), the largest not over
/// a fifth of the view's width, and its length in window pixels; 0 for a view too small.
struct ScaleBar {
    double lengthMm = 0.0;
    double pixels = 0.0;
};

ScaleBar scaleBarFor(const SliceViewState& view)
{
    const double pixelsPerMm = view.scale / view.frame.pixelMm;
    if (!(pixelsPerMm > 0.0) || view.size.x < 60.0f) return {};
    const double wanted = 0.2 * view.size.x / pixelsPerMm;
    double length = std::pow(10.0, std::floor(std::log10(wanted)));
    if (length * 5.0 <= wanted)
        length *= 5.0;
    else if (length * 2.0 <= wanted)
        length *= 2.0;
    return {length, length * pixelsPerMm};
}

/// The scale bar at a slice view's lower right, with its length.
void drawScaleBar(ImDrawList* draw, const SliceViewState& view)
{
    const ScaleBar scaleBar = scaleBarFor(view);
    if (scaleBar.pixels <= 0.0) return;
    const float bar = float(scaleBar.pixels);
    const float right = view.topLeft.x + view.size.x - 20.0f;
    const float y = view.topLeft.y + view.size.y - 24.0f;
    const ImU32 white = IM_COL32(255, 255, 255, 210);
    draw->AddLine(ImVec2(right - bar, y), ImVec2(right, y), white, 2.0f);
    draw->AddLine(ImVec2(right - bar, y - 4), ImVec2(right - bar, y + 4), white, 1.0f);
    draw->AddLine(ImVec2(right, y - 4), ImVec2(right, y + 4), white, 1.0f);
    char text[32];
    std::snprintf(text, sizeof text, "%g mm", scaleBar.lengthMm);
    const ImVec2 extent = ImGui::CalcTextSize(text);
    draw->AddText(ImVec2(right - 0.5f * (bar + extent.x), y - extent.y - 3), white, text);
}

/// The tagged labels shown in 3D, as the legend lists them (at most `most`, then "+N more").
std::vector<const LabelState*> legendLabels(const ViewerSession& session)
{
    std::vector<const LabelState*> labels;
    if (!session.tagsOn()) return labels;
    for (const LabelState& label : session.labels())
        if (label.tagged && label.shown && label.opacity > 0.0f) labels.push_back(&label);
    return labels;
}

/// The annotations of the 3D view as the viewer shows them (`view --annotate`): the orientation
/// cube always on screen, and in screenshots unless annotations are off; the legend lists the
/// tagged labels the label list shows.
ViewAnnotations viewerAnnotations(const Viewer& viewer, bool screenshot)
{
    const ViewerSession& session = viewer.session;
    const AnnotateMode mode = viewer.options.annotate;
    ViewAnnotations annotations;
    annotations.viewRotation = glm::dmat3(session.camera().viewFromWorld());
    annotations.cube = !screenshot || mode != AnnotateMode::Off;
    // The spec asks for them (render.colourBar), whatever --annotate says.
    if (session.colourBar())
        annotations.colourBars = colourBars(session.scene().overlays, session.overlays());
    if (mode == AnnotateMode::Off) return annotations;
    annotations.cornerLines = cornerLines(session.scene(), mode == AnnotateMode::Anonymous);
    // MIP shows no tags: no legend of them.
    if (session.scene().tf.mode == render::RenderMode::MaximumIntensity) return annotations;
    for (const LabelState* label : legendLabels(session))
        annotations.legend.push_back({label->name, label->colour});
    return annotations;
}

/// The 3D view's screenshot with the annotations of `view --annotate` burnt in (none when off).
void saveAnnotatedScreenshot(const Viewer& viewer, const std::filesystem::path& path,
                             glm::ivec2 size, int multiplier)
{
    const ViewAnnotations annotations = viewerAnnotations(viewer, true);
    const bool burnIn =
        viewer.options.annotate != AnnotateMode::Off || !annotations.colourBars.empty();
    viewer.session.saveScreenshot(path, size, multiplier, burnIn ? &annotations : nullptr);
}

/// A hidden window's context for a movie's thread (gl::WindowContext would end GLFW with it).
class HiddenWindowContext final : public gl::Context {
public:
    HiddenWindowContext() : window_(createHiddenContextWindow(nullptr, "movie")) {}
    ~HiddenWindowContext() override { glfwDestroyWindow(window_); }
    HiddenWindowContext(const HiddenWindowContext&) = delete;
    HiddenWindowContext& operator=(const HiddenWindowContext&) = delete;
    void makeCurrent() override { glfwMakeContextCurrent(window_); }
    void releaseCurrent() override { glfwMakeContextCurrent(nullptr); }

private:
    GLFWwindow* window_ = nullptr;
};

/// Start writing the session's movie to `file` (for `seconds` when given) at the Movie panel's
/// size, on a thread and a hidden window's context of its own; Error for a path or movie that
/// cannot be written, or while one is.
void startMovie(Viewer& viewer, const std::string& file, std::optional<double> seconds)
{
    ViewerSession& session = viewer.session;
    if (viewer.movie.running()) throw Error("movie: one is being written");
    const glm::ivec2 size = movieSizeOf(viewer.panel, viewer.viewSize);
    movie::checkMovieOutput(file, size, "movie");
    auto [spec, scene] = session.movieScene(size);
    // This movie's length, not the scene's: frame 0, which the scene is laid out for, is the
    // same at any length.
    if (seconds) {
        spec.movie.durationS = *seconds;
        try {
            scene::validateMovie(spec.movie, spec.tags.enabled);
        } catch (const scene::SpecError& e) {
            throw Error("movie " + file + ": " + e.problem());
        }
    }
    // GLFW makes windows on the main thread; the movie's thread makes its context current.
    // Created without making it current, so the interface's context stays current here.
    auto context = std::make_unique<HiddenWindowContext>();
    const AnnotateMode annotate = viewer.options.annotate;
    viewer.movie.start(std::move(context), std::move(spec), std::move(scene), file,
                       [annotate](io::Image& image, const scene::Scene& frameScene) {
                           const ViewAnnotations annotations =
                               sceneAnnotations(frameScene, frameScene.camera, annotate);
                           if (annotate != AnnotateMode::Off || !annotations.colourBars.empty())
                               annotateImage(image, annotations);
                       });
    viewer.panel.movieOutcome.clear();
}

/// The export as the Movie panel shows it, and the outcome of one that ended. Returns that
/// outcome ("" written), or nothing while none ended since the last call.
std::optional<std::string> followMovie(Viewer& viewer)
{
    PanelState& panel = viewer.panel;
    const std::optional<std::string> outcome = viewer.movie.takeOutcome();
    panel.movieRunning = viewer.movie.running();
    std::tie(panel.movieDone, panel.movieFrames) = viewer.movie.progress();
    if (outcome)
        panel.movieOutcome =
            outcome->empty() ? "wrote " + viewer.movie.output().string() : oneLine(*outcome);
    return outcome;
}

/// "23.4 mm", "87.2 deg".
std::string measurementText(const scene::MeasurementSpec& measurement)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.1f %s", measurement.value(),
                  measurement.kind == scene::MeasurementKind::Distance ? "mm" : "deg");
    return text;
}

/// Lines through `points` (screen), a dot at each, and `text` beside the last.
void drawPolyline(ImDrawList* draw, const std::vector<ImVec2>& points, const std::string& text)
{
    const ImU32 colour = IM_COL32(120, 255, 160, 255);
    for (std::size_t i = 0; i + 1 < points.size(); ++i)
        draw->AddLine(points[i], points[i + 1], colour, 1.5f);
    for (const ImVec2& p : points) draw->AddCircleFilled(p, 2.5f, colour);
    if (!text.empty() && !points.empty())
        draw->AddText(ImVec2(points.back().x + 5, points.back().y - 14), colour, text.c_str());
}

/// The measurements that lie in a slice's plane (each point within half a pixel of it), and the
/// one being placed, with a line on to the cursor.
template <class ScreenOf>
void drawSliceMeasurements(const Viewer& viewer, const SliceViewState& view, ImDrawList* draw,
                           const ScreenOf& screenOf, glm::dvec2 mouse)
{
    const int axis = view.axis == SliceAxis::Sagittal ? 0 : view.axis == SliceAxis::Coronal ? 1 : 2;
    const auto inPlane = [&](const std::vector<glm::dvec3>& points) {
        return std::all_of(points.begin(), points.end(), [&](const glm::dvec3& p) {
            return std::abs(p[axis] - view.frame.positionMm) <= 0.5 * view.frame.pixelMm;
        });
    };
    const auto onScreen = [&](const std::vector<glm::dvec3>& points) {
        std::vector<ImVec2> screen;
        for (const glm::dvec3& p : points) screen.push_back(screenOf(pixelOfWorld(view.frame, p)));
        return screen;
    };
    for (const scene::MeasurementSpec& m : viewer.session.measurements())
        if (inPlane(m.pointsMm)) drawPolyline(draw, onScreen(m.pointsMm), measurementText(m));
    const std::vector<glm::dvec3>& pending = viewer.panel.pendingPoints;
    if (!pending.empty() && inPlane(pending)) {
        std::vector<ImVec2> screen = onScreen(pending);
        if (view.contains(mouse)) screen.push_back(ImVec2(float(mouse.x), float(mouse.y)));
        drawPolyline(draw, screen, "");
    }
}

/// The measurements over the 3D view, projected by `clipFromWorld`.
void draw3DMeasurements(const Viewer& viewer, ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                        const glm::dmat4& clipFromWorld)
{
    for (const scene::MeasurementSpec& m : viewer.session.measurements()) {
        std::vector<ImVec2> screen;
        for (const glm::dvec3& p : m.pointsMm) {
            const glm::dvec4 c = clipFromWorld * glm::dvec4(p, 1.0);
            if (c.w <= 0.0) break; // behind the camera: not drawn
            screen.push_back(ImVec2(topLeft.x + float((c.x / c.w * 0.5 + 0.5) * size.x),
                                    topLeft.y + float((0.5 - c.y / c.w * 0.5) * size.y)));
        }
        if (screen.size() == m.pointsMm.size()) drawPolyline(draw, screen, measurementText(m));
    }
}

/// The worker's progress at the foot of the 3D view while it builds.
void drawBusyBar(const ViewerSession& session, ImVec2 topLeft, ImVec2 size)
{
    if (!session.busy()) return;
    ImGui::SetCursorScreenPos(ImVec2(topLeft.x + 8, topLeft.y + size.y - 30));
    char label[200];
    const std::string stage = session.busyStage();
    std::snprintf(label, sizeof label, "%s%s%s ... %.1f s", session.busyLabel().c_str(),
                  stage.empty() ? "" : ": ", stage.c_str(), session.busySeconds());
    // The scene builder reports how far it is; a build that reports nothing sweeps, to show the
    // worker is alive.
    const double fraction = session.busyFraction();
    const float shown =
        fraction >= 0.0 ? float(fraction) : float(std::fmod(ImGui::GetTime() * 0.5, 1.0));
    ImGui::ProgressBar(shown, ImVec2(std::min(size.x - 16.0f, 420.0f), 0), label);
}

/// A double click on view `id` makes it the large one (from any layout: the large layout; the
/// single view goes back to it). Not while a measurement tool takes the clicks.
void focusOnDoubleClick(Viewer& viewer, ViewId id)
{
    if (viewer.panel.tool != SliceTool::Crosshair && id != ViewId::ThreeD) return;
    if (!ImGui::IsItemHovered() || !ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) return;
    ViewerSession& session = viewer.session;
    session.focus = id;
    session.layout = ViewLayout::Large;
}

/// A view with nothing to show: its note in the middle.
void emptyViewNote(ImDrawList* draw, ImVec2 topLeft, ImVec2 size, const char* note)
{
    const ImVec2 extent = ImGui::CalcTextSize(note);
    draw->AddText(
        ImVec2(topLeft.x + 0.5f * (size.x - extent.x), topLeft.y + 0.5f * (size.y - extent.y)),
        IM_COL32(200, 200, 200, 255), note);
}

/// How a slice view maps world points to window pixels and back, as it was last drawn.
SliceProjection projectionOf(const SliceViewState& view)
{
    SliceProjection projection;
    projection.axis = view.axis == SliceAxis::Sagittal  ? 0
                      : view.axis == SliceAxis::Coronal ? 1
                                                        : 2;
    projection.positionMm = view.frame.positionMm;
    projection.windowOf = [&view](const glm::dvec3& world) {
        const glm::dvec2 pixel = pixelOfWorld(view.frame, world);
        return glm::dvec2(view.imageOrigin.x + (pixel.x + 0.5) * view.scale,
                          view.imageOrigin.y + (pixel.y + 0.5) * view.scale);
    };
    projection.worldOf = [&view](const glm::dvec2& at) {
        return worldOfPixel(view.frame, view.pixelAt(at));
    };
    return projection;
}

/// The clip objects and planes handles are drawn for: the boxes and spheres among the objects,
/// as the clip transform places them.
ClipGeometry clipGeometry(const ViewerSession& session)
{
    ClipGeometry geometry;
    const std::vector<scene::ClipObjectSpec>& objects = session.clipObjects();
    for (std::size_t i = 0; i < objects.size(); ++i)
        if (objects[i].source == scene::ClipSource::Shape &&
            objects[i].shape.kind != segmentation::Shape::Kind::Cylinder)
            geometry.shapes.emplace_back(i, objects[i].shape);
    geometry.planes = session.clipPlanes();
    if (!geometry.shapes.empty()) geometry.worldFromObject = session.clipWorldFromObject();
    return geometry;
}

/// Whether the views offer clip handles now: clipping on, the crosshair tool (a measurement
/// tool takes the clicks), a scene shown.
bool handlesOffered(const Viewer& viewer)
{
    return viewer.session.clipEnabled() && viewer.panel.tool == SliceTool::Crosshair &&
           !viewer.chooseSeries;
}

/// A press on a handle: remember what it holds as it was.
void startGrab(Viewer& viewer, const ClipGrab& grab, int view, const glm::dvec3& from,
               const glm::dvec3& direction, glm::dvec2 mouse)
{
    const ViewerSession& session = viewer.session;
    viewer.grab = grab;
    viewer.grabView = view;
    if (grab.kind == ClipGrab::Kind::Plane)
        viewer.grabPlane = session.clipPlanes()[grab.index];
    else
        viewer.grabShape = session.clipObjects()[grab.index].shape;
    viewer.grabWorldFromObject = session.clipWorldFromObject();
    viewer.grabFrom = from;
    viewer.grabDirection = direction;
    viewer.grabMouse = viewer.grabLastMouse = mouse;
}

/// The held handle dragged to world point `to`: the shape or plane changed from how it was at
/// the press (the clip updates at the drag's rate; the whole drag is one step of undo).
void dragGrab(Viewer& viewer, const glm::dvec3& to, glm::dvec2 mouse)
{
    if (!viewer.grab || mouse == viewer.grabLastMouse) return;
    viewer.grabLastMouse = mouse;
    const ClipGrab& grab = *viewer.grab;
    try {
        if (grab.kind == ClipGrab::Kind::Plane)
            viewer.session.setClipPlane(grab.index,
                                        draggedPlane(viewer.grabPlane, viewer.grabFrom, to));
        else
            viewer.session.setClipShape(grab.index, draggedShape(viewer.grabShape, grab,
                                                                 viewer.grabWorldFromObject,
                                                                 viewer.grabFrom, to));
    } catch (const Error& e) {
        viewer.panel.message = e.what();
        viewer.grab.reset();
    }
}

/// "x+" for the face at boxMax.x, "x-" at boxMin.x: the faces a grab holds.
std::vector<std::string> faceNames(unsigned faces)
{
    std::vector<std::string> names;
    for (int bit = 0; bit < 6; ++bit)
        if (faces & (1u << bit))
            names.push_back(std::string(1, "xyz"[bit / 2]) + (bit % 2 ? "+" : "-"));
    return names;
}

nlohmann::json grabJson(const ClipGrab& grab)
{
    static const char* const kinds[] = {"faces", "move", "radius", "plane"};
    nlohmann::json json = {{"kind", kinds[int(grab.kind)]}};
    if (grab.kind == ClipGrab::Kind::Plane)
        json["plane"] = grab.index;
    else
        json["object"] = grab.index;
    if (grab.kind == ClipGrab::Kind::Faces) json["faces"] = faceNames(grab.faces);
    return json;
}

/// The 3D view's handles on screen: where each is drawn (window pixels), or nothing behind the
/// camera.
struct ScreenHandle {
    Handle3D handle;
    glm::dvec2 at{0.0};
};

std::vector<ScreenHandle> screenHandles(const Viewer& viewer, const glm::dmat4& clipFromWorld,
                                        ImVec2 topLeft, ImVec2 size)
{
    std::vector<ScreenHandle> shown;
    if (!handlesOffered(viewer) || !viewer.panel.handles3D) return shown;
    const glm::dmat3 rotation(viewer.session.camera().viewFromWorld());
    const glm::dvec3 right = glm::transpose(rotation)[0], towardsEye = glm::transpose(rotation)[2];
    for (const Handle3D& handle : handles3D(clipGeometry(viewer.session), right)) {
        // A handle that moves along the view axis would not follow the cursor (and sits on the
        // centre's knob): none.
        if (std::abs(glm::dot(handle.direction, towardsEye)) > 0.95) continue;
        const glm::dvec4 c = clipFromWorld * glm::dvec4(handle.world, 1.0);
        if (c.w <= 0.0) continue;
        shown.push_back({handle, glm::dvec2(topLeft.x + (c.x / c.w * 0.5 + 0.5) * size.x,
                                            topLeft.y + (0.5 - c.y / c.w * 0.5) * size.y)});
    }
    return shown;
}

/// A click of a measurement tool at `world`: the measurement's next point; its last point adds
/// the measurement.
void placeMeasurementPoint(Viewer& viewer, const glm::dvec3& world)
{
    PanelState& panel = viewer.panel;
    panel.pendingPoints.push_back(world);
    const std::size_t wanted = panel.tool == SliceTool::Distance ? 2 : 3;
    if (panel.pendingPoints.size() < wanted) return;
    scene::MeasurementSpec measurement;
    measurement.kind = panel.tool == SliceTool::Distance ? scene::MeasurementKind::Distance
                                                         : scene::MeasurementKind::Angle;
    measurement.pointsMm = panel.pendingPoints;
    panel.pendingPoints.clear();
    try {
        viewer.session.addMeasurement(measurement);
    } catch (const Error& e) {
        panel.message = e.what();
    }
}

/// What the 3D view shows at window point `at` (ViewerSession::pick3D), computed again only
/// when the pixel, the view or the session changed.
const reference::RayPick& pick3DAt(Viewer& viewer, glm::dvec2 at)
{
    const glm::ivec2 pixel(int(std::floor(at.x - viewer.viewOrigin.x)),
                           int(std::floor(at.y - viewer.viewOrigin.y)));
    if (pixel != viewer.picked.pixel || viewer.viewSize != viewer.pickedSize ||
        viewer.session.version() != viewer.pickedVersion) {
        viewer.picked = viewer.session.pick3D(pixel, viewer.viewSize);
        viewer.picked.pixel = pixel;
        viewer.pickedSize = viewer.viewSize;
        viewer.pickedVersion = viewer.session.version();
    }
    return viewer.picked;
}

/// Whether the left button was let go this frame where it went down: a click, not a drag. The
/// cursor's farthest distance from the press counts, and where it is now (ImGui does not count
/// the moves of the frame that lets go).
bool clickedInPlace()
{
    const ImGuiIO& io = ImGui::GetIO();
    const float dx = io.MousePos.x - io.MouseClickedPos[ImGuiMouseButton_Left].x;
    const float dy = io.MousePos.y - io.MouseClickedPos[ImGuiMouseButton_Left].y;
    const float threshold2 = io.MouseDragThreshold * io.MouseDragThreshold;
    return ImGui::IsMouseReleased(ImGuiMouseButton_Left) &&
           io.MouseDragMaxDistanceSqr[ImGuiMouseButton_Left] < threshold2 &&
           dx * dx + dy * dy < threshold2;
}

/// Whether the last 3D pick is of window point `at` as the view and the session are now.
bool pick3DCurrent(const Viewer& viewer, glm::dvec2 at)
{
    const glm::ivec2 pixel(int(std::floor(at.x - viewer.viewOrigin.x)),
                           int(std::floor(at.y - viewer.viewOrigin.y)));
    return pixel == viewer.picked.pixel && viewer.viewSize == viewer.pickedSize &&
           viewer.session.version() == viewer.pickedVersion;
}

/// The readout of a 3D pick.
PointReadout readPick(const ViewerSession& session, const reference::RayPick& pick)
{
    const scene::Scene& scene = session.scene();
    return readPoint(scene, pick.worldMm);
}

/// A held clip handle dragged on the 3D view: along its direction, or in the view plane at its
/// depth.
void drag3DHandle(Viewer& viewer, const glm::dmat4& clipFromWorld, ImVec2 size, glm::dvec2 mouse)
{
    const render::OrbitCamera& camera = viewer.session.camera();
    const glm::dvec2 moved = mouse - viewer.grabMouse;
    const glm::dvec4 a = clipFromWorld * glm::dvec4(viewer.grabFrom, 1.0);
    glm::dvec3 to = viewer.grabFrom;
    if (viewer.grabDirection != glm::dvec3(0.0)) {
        // Along the handle's direction: the drag's share along its picture on screen.
        const glm::dvec4 b =
            clipFromWorld * glm::dvec4(viewer.grabFrom + viewer.grabDirection, 1.0);
        const glm::dvec2 perMm(0.5 * size.x * (b.x / b.w - a.x / a.w),
                               -0.5 * size.y * (b.y / b.w - a.y / a.w));
        if (glm::dot(perMm, perMm) > 1e-6)
            to += glm::dot(moved, perMm) / glm::dot(perMm, perMm) * viewer.grabDirection;
    } else {
        // In the view plane, at the handle's depth.
        const glm::dmat3 rotation(camera.viewFromWorld());
        const glm::dvec3 right = glm::transpose(rotation)[0], up = glm::transpose(rotation)[1];
        const double depth = a.w; // the eye's distance along the view axis
        const double mmPerPixel =
            2.0 * depth * std::tan(0.5 * glm::radians(camera.effectiveViewAngleDeg())) / size.y;
        to += mmPerPixel * (moved.x * right - moved.y * up);
    }
    dragGrab(viewer, to, mouse);
}

/// A drag on the 3D view: Ctrl+left moves the clip objects, middle or Shift+left pans, left
/// orbits, right zooms.
void navigate3D(Viewer& viewer)
{
    ViewerSession& session = viewer.session;
    const ImGuiIO& io = ImGui::GetIO();
    const glm::dvec2 delta(io.MouseDelta.x, io.MouseDelta.y);
    if (ImGui::IsMouseDown(ImGuiMouseButton_Left) && io.KeyCtrl)
        session.dragClip(delta, viewer.viewSize.y);
    else if (ImGui::IsMouseDown(ImGuiMouseButton_Middle) ||
             (ImGui::IsMouseDown(ImGuiMouseButton_Left) && io.KeyShift))
        session.pan(delta, viewer.viewSize.y);
    else if (ImGui::IsMouseDown(ImGuiMouseButton_Left))
        session.orbit(delta);
    else if (ImGui::IsMouseDown(ImGuiMouseButton_Right))
        session.zoomBy(std::exp(-0.005 * delta.y));
}

/// The crosshair of the slice views, projected into the 3D view.
void draw3DCrosshair(ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                     const glm::dmat4& drawnClipFromWorld, const glm::dvec3& crosshairWorld)
{
    const glm::dvec4 p = drawnClipFromWorld * glm::dvec4(crosshairWorld, 1.0);
    if (p.w > 0.0) {
        const ImVec2 at(topLeft.x + float((p.x / p.w * 0.5 + 0.5) * size.x),
                        topLeft.y + float((0.5 - p.y / p.w * 0.5) * size.y));
        const ImU32 yellow = IM_COL32(255, 220, 0, 220);
        draw->AddLine(ImVec2(at.x - 8, at.y), ImVec2(at.x + 8, at.y), yellow, 1.5f);
        draw->AddLine(ImVec2(at.x, at.y - 8), ImVec2(at.x, at.y + 8), yellow, 1.5f);
    }
}

/// The clip handles on the 3D view: the one held, or else the one near the cursor, larger.
void draw3DHandles(const Viewer& viewer, ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                   const glm::dmat4& drawnClipFromWorld, bool grabbed3D,
                   const ScreenHandle* nearHandle)
{
    for (const ScreenHandle& handle : screenHandles(viewer, drawnClipFromWorld, topLeft, size)) {
        const bool active = grabbed3D ? handle.handle.grab == *viewer.grab
                                      : nearHandle && handle.handle.grab == nearHandle->handle.grab;
        const ImVec2 at(float(handle.at.x), float(handle.at.y));
        const ImU32 colour = active ? IM_COL32(255, 220, 0, 255) : IM_COL32(80, 200, 255, 230);
        const float r = active ? 6.0f : 4.0f;
        if (handle.handle.grab.kind == ClipGrab::Kind::Move)
            draw->AddRectFilled(ImVec2(at.x - r, at.y - r), ImVec2(at.x + r, at.y + r), colour);
        else
            draw->AddCircleFilled(at, r, colour);
        draw->AddCircle(at, r + 1.0f, IM_COL32(0, 0, 0, 200));
    }
}

void draw3DView(Viewer& viewer, ImVec2 origin, ImVec2 size)
{
    ViewerSession& session = viewer.session;
    ImGui::SetNextWindowPos(origin);
    ImGui::SetNextWindowSize(size);
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
    ImGui::Begin("3D view", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoScrollWithMouse);
    viewer.viewSize = glm::max(glm::ivec2(int(size.x), int(size.y)), glm::ivec2(1));
    viewer.viewOrigin = origin;
    const ImVec2 topLeft = ImGui::GetCursorScreenPos();
    ImGui::InvisibleButton("3d", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                               ImGuiButtonFlags_MouseButtonMiddle);
    focusOnDoubleClick(viewer, ViewId::ThreeD);
    const ImGuiIO& io = ImGui::GetIO();
    // Only a drag that started on the 3D view moves the camera; a drag of anything else (a
    // slider, the curve) still renders reduced frames while it moves.
    const bool viewDragged = ImGui::IsItemActive();
    const bool viewHovered = ImGui::IsItemHovered();
    const render::OrbitCamera& camera = session.camera();
    const glm::dmat4 clipFromWorld =
        camera.clipFromView(double(size.x) / size.y,
                            render::boundingRadiusMm(session.scene().volume->grid)) *
        camera.viewFromWorld();
    // Clip handles: a press on one holds it (and moves no camera) until the release.
    const glm::dvec2 mouse(io.MousePos.x, io.MousePos.y);
    const std::vector<ScreenHandle> handles = screenHandles(viewer, clipFromWorld, topLeft, size);
    const ScreenHandle* nearHandle = nullptr;
    for (const ScreenHandle& handle : handles)
        if (glm::length(handle.at - mouse) <= 7.0 &&
            (!nearHandle || glm::length(handle.at - mouse) < glm::length(nearHandle->at - mouse)))
            nearHandle = &handle;
    if (ImGui::IsItemActivated() && ImGui::IsMouseDown(ImGuiMouseButton_Left) && !io.KeyCtrl &&
        !io.KeyShift && nearHandle)
        startGrab(viewer, nearHandle->handle.grab, 3, nearHandle->handle.world,
                  nearHandle->handle.direction, mouse);
    const bool grabbed3D = viewer.grab && viewer.grabView == 3;
    if (grabbed3D && viewDragged && ImGui::IsMouseDragging(ImGuiMouseButton_Left))
        drag3DHandle(viewer, clipFromWorld, size, mouse);
    if (ImGui::IsItemHovered() && io.MouseWheel != 0.0f) viewer.lastWheel = Clock::now();
    // The wheel zooms in steps: 150 ms after the last one still counts as a drag.
    viewer.interacting = viewDragged || ImGui::IsAnyItemActive() ||
                         Clock::now() - viewer.lastWheel < std::chrono::milliseconds(150);
    // The press itself moves nothing (the cursor may have come from anywhere since the last
    // frame); the drag does, from the next frame on.
    // With a measurement tool, a left drag moves the camera only past the drag threshold, so
    // that a click picks on the view as it was.
    const bool measuringIn3D = viewer.panel.tool != SliceTool::Crosshair;
    if (viewDragged && !ImGui::IsItemActivated() && !grabbed3D &&
        (!measuringIn3D || !ImGui::IsMouseDown(ImGuiMouseButton_Left) ||
         ImGui::IsMouseDragging(ImGuiMouseButton_Left)) &&
        (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f))
        navigate3D(viewer);
    if (ImGui::IsItemHovered() && io.MouseWheel != 0.0f)
        session.zoomBy(std::pow(1.1, io.MouseWheel));
    // The point under the cursor: read out while it rests over the view, and with a measurement
    // tool, a click there is the measurement's next point (on the surface seen, not behind it).
    // The pick is one ray on the CPU, done once the cursor rests (a frame at the same place),
    // not at every pixel it passes.
    const bool resting = mouse == viewer.lastMouse;
    viewer.lastMouse = mouse;
    if (viewHovered && !viewDragged && !viewer.chooseSeries &&
        (resting || pick3DCurrent(viewer, mouse))) {
        const reference::RayPick& pick = pick3DAt(viewer, mouse);
        if (pick.hit) {
            viewer.hover = readPick(session, pick);
            viewer.hoverIn3D = true;
            viewer.hoverDepthMm = pick.depthMm;
        }
    }
    // A click, not a drag (which orbits): released where it was pressed.
    const bool clicked = ImGui::IsItemDeactivated() && clickedInPlace();
    if (measuringIn3D && clicked && !io.KeyCtrl && !io.KeyShift && !viewer.chooseSeries) {
        const reference::RayPick& pick = pick3DAt(viewer, glm::dvec2(io.MousePos.x, io.MousePos.y));
        if (pick.hit)
            placeMeasurementPoint(viewer, pick.worldMm);
        else
            viewer.panel.message = "no surface under the cursor to measure on";
    }

    // The newest finished picture, whatever its size: a drag frame is scaled up (linear). GL's
    // rows go bottom to top.
    ImDrawList* draw = ImGui::GetWindowDrawList();
    if (viewer.chooseSeries) {
        emptyViewNote(draw, topLeft, size, "Choose a series\nin the Data panel");
        drawBusyBar(session, topLeft, size);
        ImGui::End();
        ImGui::PopStyleVar();
        return;
    }
    const ViewFrame& frame = viewer.renderer.shown();
    if (frame.texture) {
        // The picture fills the texture's lower left corner.
        const ImVec2 corner(float(frame.size.x) / float(frame.textureSize.x),
                            float(frame.size.y) / float(frame.textureSize.y));
        draw->AddImage(reinterpret_cast<ImTextureID>(std::uintptr_t(frame.texture)), topLeft,
                       ImVec2(topLeft.x + size.x, topLeft.y + size.y), ImVec2(0, corner.y),
                       ImVec2(corner.x, 0));
    }

    // The crosshair of the slice views, projected with the camera as this frame moved it.
    const glm::dmat4 drawnClipFromWorld =
        camera.clipFromView(double(size.x) / size.y,
                            render::boundingRadiusMm(session.scene().volume->grid)) *
        camera.viewFromWorld();
    draw3DCrosshair(draw, topLeft, size, drawnClipFromWorld, session.crosshairWorld);

    draw3DMeasurements(viewer, draw, topLeft, size, drawnClipFromWorld);
    // The clip handles while the cursor is over the view: face centres to pull, the centre to
    // move the whole; the one under the cursor, or held, larger.
    if (viewHovered || grabbed3D)
        draw3DHandles(viewer, draw, topLeft, size, drawnClipFromWorld, grabbed3D, nearHandle);

    // Orientation: a cube lettered on its faces as the patient's sides, turned as the camera sees
    // the patient; the legend of the tags and the corner text.
    drawAnnotations(draw, topLeft, size, viewerAnnotations(viewer, false));

    char readout[128];
    std::snprintf(readout, sizeof readout, "%.0f ms  %dx%d%s", frame.renderMs, frame.size.x,
                  frame.size.y, frame.interacting ? "  (preview)" : "");
    draw->AddText(ImVec2(topLeft.x + 8, topLeft.y + 6), IM_COL32(255, 255, 255, 200), readout);
    drawBusyBar(session, topLeft, size);
    // A failed frame (an upload, a GL error) leaves the last good picture, and says why.
    const std::string error =
        !session.lastError().empty() ? session.lastError() : viewer.renderer.error();
    if (!error.empty())
        draw->AddText(ImVec2(topLeft.x + 8, topLeft.y + 24), IM_COL32(255, 90, 90, 255),
                      oneLine(error).c_str());
    ImGui::End();
    ImGui::PopStyleVar();
}

/// The slice view's picture of the volume and the label overlay, drawn again when what it
/// shows changed.
void updateSliceTexture(Viewer& viewer, SliceViewState& view)
{
    ViewerSession& session = viewer.session;
    const scene::Scene& scene = session.scene();
    char key[256];
    std::snprintf(key, sizeof key, "%d %.4f %.6g %.6g %d %d %.3f", session.sceneVersion(),
                  view.frame.positionMm, session.sliceWindow.low, session.sliceWindow.high,
                  session.sliceVersion(),
                  viewer.panel.overlayOn ? (session.overlayOutline ? 2 : 1) : 0,
                  double(session.overlayOpacity));
    if (key != view.drawnKey || view.texture.empty()) {
        LabelOverlay overlay;
        if (scene.labelMap && viewer.panel.overlayOn) {
            overlay.labels = scene.labelMap.get();
            overlay.colourOfLabel.assign(65536, glm::u8vec4(0));
            for (const LabelState& label : session.labels())
                if (label.shown) overlay.colourOfLabel[label.id] = glm::u8vec4(label.colour, 255);
            overlay.opacity = session.overlayOpacity;
            overlay.outline = session.overlayOutline;
        }
        const SliceImage image = renderSlice(*scene.volume, view.frame, session.sliceWindow,
                                             overlay.labels ? &overlay : nullptr,
                                             scene.overlays.empty() ? nullptr : &scene.overlays);
        view.texture.upload(image.size, image.rgba.data());
        view.drawnKey = key;
    }
}

/// The clip planes' lines and the clip handles on a slice view: `lit` (under the cursor, or
/// held) bright and thick, knobs at the middle of each edge and the centres with `showKnobs`.
void drawSliceMarks(ImDrawList* draw, const ClipGeometry& clipShapes,
                    const SliceProjection& projection, ImVec2 topLeft, ImVec2 size, bool showKnobs,
                    const std::optional<ClipGrab>& lit)
{
    for (const SliceMark& mark :
         sliceMarks(clipShapes, projection, glm::dvec2(topLeft.x, topLeft.y),
                    glm::dvec2(topLeft.x + size.x, topLeft.y + size.y))) {
        const bool active =
            lit && mark.grab.kind == lit->kind && mark.grab.index == lit->index &&
            (mark.grab.kind != ClipGrab::Kind::Faces || (mark.grab.faces & lit->faces) != 0);
        const ImU32 colour = active ? IM_COL32(255, 220, 0, 255)
                             : mark.grab.kind == ClipGrab::Kind::Plane
                                 ? IM_COL32(255, 150, 60, 220)
                                 : IM_COL32(80, 200, 255, 255);
        const ImVec2 a(float(mark.a.x), float(mark.a.y)), b(float(mark.b.x), float(mark.b.y));
        if (mark.circle) {
            if (active) draw->AddCircle(a, float(mark.b.x), colour, 64, 3.0f);
        } else if (mark.a == mark.b) {
            if (showKnobs)
                draw->AddRectFilled(ImVec2(a.x - 4, a.y - 4), ImVec2(a.x + 4, a.y + 4), colour);
        } else {
            if (active || mark.grab.kind == ClipGrab::Kind::Plane)
                draw->AddLine(a, b, colour, active ? 3.0f : 1.5f);
            if (showKnobs && mark.grab.kind == ClipGrab::Kind::Faces) {
                const ImVec2 middle(0.5f * (a.x + b.x), 0.5f * (a.y + b.y));
                draw->AddCircleFilled(middle, active ? 5.0f : 3.5f, colour);
            }
        }
    }
}

/// The patient's sides at the edges' middles of a slice view.
void drawSliceLetters(ImDrawList* draw, const SliceViewState& view, ImVec2 topLeft, ImVec2 size)
{
    const ImU32 letters = IM_COL32(255, 255, 120, 255);
    const auto letter = [&](int i) {
        return std::string(1, view.frame.orientation[std::size_t(i)]);
    };
    draw->AddText(ImVec2(topLeft.x + 4, topLeft.y + 0.5f * size.y - 7), letters, letter(0).c_str());
    draw->AddText(ImVec2(topLeft.x + size.x - 12, topLeft.y + 0.5f * size.y - 7), letters,
                  letter(1).c_str());
    draw->AddText(ImVec2(topLeft.x + 0.5f * size.x - 4, topLeft.y + 2), letters, letter(2).c_str());
    draw->AddText(ImVec2(topLeft.x + 0.5f * size.x - 4, topLeft.y + size.y - 16), letters,
                  letter(3).c_str());
}

/// The overlays' colour bars down a slice view's left edge: right of the letter at its middle,
/// below the view's title and above the window's text at its foot.
void drawSliceColourBars(const ViewerSession& session, ImDrawList* draw, ImVec2 topLeft,
                         ImVec2 size)
{
    const scene::Scene& scene = session.scene();
    if (scene.overlays.empty()) return;
    ColourBarFrame frame;
    frame.origin = glm::round(glm::vec2(topLeft.x + 18.0f, topLeft.y + 36.0f));
    // Room for a name line, a positive and a negative bar and the gap between them.
    frame.length = std::round(std::clamp((size.y - 36.0f - 40.0f - 24.0f) / 2.0f, 12.0f, 100.0f));
    drawColourBars(draw, colourBars(scene.overlays, session.overlays()), frame);
}

/// One slice view: the picture with the label overlay, the clip objects' cross-sections, the
/// crosshair and orientation letters. Left drag moves the crosshair, right drag sets the window
/// (horizontal: width, vertical: level) as radiology viewers do, the wheel steps through slices.
/// The readout at window pixel `at` of a slice view, as drawn last.
PointReadout readSlicePoint(const ViewerSession& session, const SliceViewState& view, glm::dvec2 at)
{
    const scene::Scene& scene = session.scene();
    return readPoint(scene, worldOfPixel(view.frame, view.pixelAt(at)));
}

nlohmann::json readoutJson(const PointReadout& readout)
{
    nlohmann::json json = {{"ras_mm", {readout.worldMm.x, readout.worldMm.y, readout.worldMm.z}},
                           {"inside", readout.insideVolume},
                           {"voxel", nullptr},
                           {"intensity", nullptr},
                           {"label", nullptr},
                           {"text", readoutText(readout)}};
    if (readout.insideVolume) {
        json["voxel"] = {readout.voxel.x, readout.voxel.y, readout.voxel.z};
        json["intensity"] = readout.intensity;
    }
    if (readout.hasLabelMap) json["label"] = {{"id", readout.label}, {"name", readout.labelName}};
    json["overlays"] = nlohmann::json::array();
    for (const PointReadout::OverlayValue& overlay : readout.overlays)
        json["overlays"].push_back(
            {{"name", overlay.name},
             {"value", overlay.value ? nlohmann::json(*overlay.value) : nlohmann::json()}});
    return json;
}

/// The cursor's readout along the 3D view's foot, on a dark band, while it is over a slice.
void drawHoverReadout(const Viewer& viewer)
{
    if (!viewer.hover) return;
    char depth[48] = "";
    if (viewer.hoverIn3D)
        std::snprintf(depth, sizeof depth, "  depth %.1f mm", viewer.hoverDepthMm);
    const std::string text =
        std::string(viewer.hoverIn3D ? "3d" : sliceAxisName(viewer.hoverAxis)) + "  " +
        readoutText(*viewer.hover) + depth;
    ImDrawList* draw = ImGui::GetForegroundDrawList();
    const ImVec2 extent = ImGui::CalcTextSize(text.c_str());
    const ImVec2 at(viewer.viewOrigin.x + 6.0f,
                    viewer.viewOrigin.y + float(viewer.viewSize.y) - extent.y - 6.0f);
    draw->AddRectFilled(ImVec2(at.x - 3, at.y - 2),
                        ImVec2(at.x + extent.x + 3, at.y + extent.y + 2), IM_COL32(0, 0, 0, 170));
    draw->AddText(at, IM_COL32(255, 255, 255, 255), text.c_str());
}

void drawSliceView(Viewer& viewer, SliceViewState& view, ImVec2 origin, ImVec2 size)
{
    ViewerSession& session = viewer.session;
    const scene::Scene& scene = session.scene();
    const int axisIndex = view.axis == SliceAxis::Sagittal  ? 0
                          : view.axis == SliceAxis::Coronal ? 1
                                                            : 2;
    ImGui::SetNextWindowPos(origin);
    ImGui::SetNextWindowSize(size);
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
    ImGui::Begin(sliceAxisName(view.axis), nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove |
                     ImGuiWindowFlags_NoBringToFrontOnFocus | ImGuiWindowFlags_NoScrollWithMouse);
    if (viewer.chooseSeries) {
        emptyViewNote(ImGui::GetWindowDrawList(), ImGui::GetCursorScreenPos(), size,
                      sliceAxisName(view.axis));
        ImGui::End();
        ImGui::PopStyleVar();
        return;
    }
    view.frame = sliceFrame(scene.volume->grid, view.axis, session.crosshairWorld[axisIndex]);
    updateSliceTexture(viewer, view);
    // Fit the square-pixel picture into the view, centred.
    const ImVec2 topLeft = ImGui::GetCursorScreenPos();
    const glm::dvec2 picture(view.frame.size);
    const double scale = std::min(size.x / picture.x, size.y / picture.y);
    const ImVec2 imageOrigin(topLeft.x + float(0.5 * (size.x - scale * picture.x)),
                             topLeft.y + float(0.5 * (size.y - scale * picture.y)));
    const auto screenOf = [&](glm::dvec2 pixel) {
        return ImVec2(imageOrigin.x + float((pixel.x + 0.5) * scale),
                      imageOrigin.y + float((pixel.y + 0.5) * scale));
    };
    view.topLeft = topLeft;
    view.size = size;
    view.imageOrigin = imageOrigin;
    view.scale = scale;
    ImGui::InvisibleButton("slice", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    focusOnDoubleClick(viewer, view.axis == SliceAxis::Axial     ? ViewId::Axial
                               : view.axis == SliceAxis::Coronal ? ViewId::Coronal
                                                                 : ViewId::Sagittal);
    const ImGuiIO& io = ImGui::GetIO();
    const glm::dvec2 mouse(io.MousePos.x, io.MousePos.y);
    if (ImGui::IsItemHovered()) {
        viewer.hover = readSlicePoint(session, view, mouse);
        viewer.hoverAxis = view.axis;
    }
    PanelState& panel = viewer.panel;
    const bool measuring = panel.tool != SliceTool::Crosshair;
    // Clip handles: the edges of a box's faces, a sphere's outline, a plane's line, the knob at
    // a box's or sphere's centre; a press on one holds it until the release.
    const int viewIndex = int(&view - viewer.slices.data());
    const SliceProjection projection = projectionOf(view);
    const ClipGeometry clipShapes = handlesOffered(viewer) ? clipGeometry(session) : ClipGeometry{};
    const std::optional<ClipGrab> underCursor = handlesOffered(viewer) && ImGui::IsItemHovered()
                                                    ? grabOnSlice(clipShapes, projection, mouse)
                                                    : std::nullopt;
    if (underCursor && ImGui::IsItemClicked(ImGuiMouseButton_Left))
        startGrab(viewer, *underCursor, viewIndex, projection.worldOf(mouse), glm::dvec3(0.0),
                  mouse);
    const bool grabbedHere = viewer.grab && viewer.grabView == viewIndex;
    if (grabbedHere) {
        // Past ImGui's drag threshold the handle follows the cursor; a click let go before it
        // is the crosshair's, as anywhere on the slice.
        if (ImGui::IsItemActive() && ImGui::IsMouseDragging(ImGuiMouseButton_Left))
            dragGrab(viewer, projection.worldOf(mouse), mouse);
        else if (ImGui::IsItemDeactivated() && !measuring && clickedInPlace())
            session.crosshairWorld = projection.worldOf(mouse);
    } else if (measuring && ImGui::IsItemClicked(ImGuiMouseButton_Left)) {
        placeMeasurementPoint(viewer, worldOfPixel(view.frame, view.pixelAt(mouse)));
    } else if (!measuring && !grabbedHere && ImGui::IsItemActive() &&
               ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
        session.crosshairWorld = worldOfPixel(view.frame, view.pixelAt(mouse));
    } else if (ImGui::IsItemActive() && ImGui::IsMouseDown(ImGuiMouseButton_Right)) {
        const render::Window& window = session.sliceWindow;
        const double range = std::max(scene.volume->maxValue - scene.volume->minValue, 1e-6);
        double width = window.high - window.low, level = 0.5 * (window.high + window.low);
        width = std::max(width + io.MouseDelta.x * range / 400.0, range * 1e-3);
        level -= io.MouseDelta.y * range / 400.0;
        session.sliceWindow = render::Window::fromWidthLevel(width, level);
    }
    if (ImGui::IsItemHovered() && io.MouseWheel != 0.0f)
        session.crosshairWorld[axisIndex] =
            std::clamp(view.frame.positionMm + io.MouseWheel * view.frame.pixelMm,
                       view.frame.minPositionMm, view.frame.maxPositionMm);

    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->PushClipRect(topLeft, ImVec2(topLeft.x + size.x, topLeft.y + size.y), true);
    draw->AddImage(
        view.texture.id(), imageOrigin,
        ImVec2(imageOrigin.x + float(scale * picture.x), imageOrigin.y + float(scale * picture.y)));
    if (viewer.panel.clipOutline && session.clipEnabled())
        for (const render::ClipObject& object : scene.clips.objects) {
            if (!object.mesh) continue;
            for (const Segment2& segment :
                 meshCrossSection(*object.mesh, object.worldFromObject, view.frame))
                draw->AddLine(screenOf(segment.a), screenOf(segment.b), IM_COL32(80, 200, 255, 255),
                              1.5f);
        }
    // The clip planes' lines, and the handles while the cursor is over the view: the part under
    // the cursor (or held) bright and thick, knobs at the middle of each edge and the centres.
    if (handlesOffered(viewer))
        drawSliceMarks(draw, clipShapes, projection, topLeft, size,
                       ImGui::IsItemHovered() || grabbedHere,
                       grabbedHere ? viewer.grab : underCursor);
    const ImVec2 cross = screenOf(pixelOfWorld(view.frame, session.crosshairWorld));
    const ImU32 yellow = IM_COL32(255, 220, 0, 160);
    draw->AddLine(ImVec2(topLeft.x, cross.y), ImVec2(topLeft.x + size.x, cross.y), yellow);
    draw->AddLine(ImVec2(cross.x, topLeft.y), ImVec2(cross.x, topLeft.y + size.y), yellow);
    drawSliceMeasurements(viewer, view, draw, screenOf, mouse);
    drawSliceLetters(draw, view, topLeft, size);
    drawSliceColourBars(session, draw, topLeft, size);
    if (viewer.options.annotate != AnnotateMode::Off) drawScaleBar(draw, view);
    // The window at the foot; while a right drag sets it, larger beside the cursor.
    const render::Window& window = session.sliceWindow;
    char windowText[64];
    std::snprintf(windowText, sizeof windowText, "W %.4g  L %.4g", window.high - window.low,
                  0.5 * (window.high + window.low));
    if (viewer.options.annotate != AnnotateMode::Off)
        draw->AddText(ImVec2(topLeft.x + 4, topLeft.y + size.y - 32), IM_COL32(255, 255, 255, 200),
                      windowText);
    if (ImGui::IsItemActive() && ImGui::IsMouseDown(ImGuiMouseButton_Right))
        draw->AddText(ImGui::GetFont(), ImGui::GetFontSize() * 1.5f,
                      ImVec2(float(mouse.x) + 12, float(mouse.y) + 12),
                      IM_COL32(255, 255, 120, 255), windowText);
    char title[64];
    std::snprintf(title, sizeof title, "%s %.1f mm", sliceAxisName(view.axis),
                  view.frame.positionMm);
    // Below the top letter's line, clear of the letters at the edges' middles.
    draw->AddText(ImVec2(topLeft.x + 4, topLeft.y + 18), IM_COL32(255, 255, 255, 200), title);
    draw->PopClipRect();
    ImGui::End();
    ImGui::PopStyleVar();
}

/// A file the user asked for from the window; a refusal (a folder that cannot be written) is
/// shown in the panel, and the session goes on.
template <class Save>
void saveFromWindow(Viewer& viewer, const std::string& stem, const std::string& extension,
                    Save&& save)
{
    try {
        const std::filesystem::path path = io::nextFreePath(stem, extension);
        save(path);
        viewer.panel.message = "saved " + path.string();
        std::printf("%s\n", path.string().c_str());
        std::fflush(stdout);
    } catch (const std::exception& e) {
        viewer.panel.message = e.what();
        warn(e.what());
    }
}

void saveScreenshot(Viewer& viewer)
{
    saveFromWindow(viewer, "volclip-screenshot-", ".png", [&](const std::filesystem::path& path) {
        saveAnnotatedScreenshot(viewer, path, viewer.viewSize, viewer.panel.screenshotMultiplier);
        viewer.panel.lastScreenshot = path.string();
    });
}

void handleKeys(Viewer& viewer)
{
    if (ImGui::GetIO().WantCaptureKeyboard) return;
    ViewerSession& session = viewer.session;
    if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape)) || ImGui::IsKeyPressed('Q'))
        viewer.quit = true;
    if (ImGui::IsKeyPressed('R')) session.resetCamera();
    for (int i = 0; i < 6; ++i)
        if (ImGui::IsKeyPressed('1' + i)) session.showStandardView(StandardView(i));
    // Undo: Ctrl+Z; redo: Ctrl+Shift+Z or Ctrl+Y (in a text field, the field's own).
    const ImGuiIO& io = ImGui::GetIO();
    if (io.KeyCtrl) {
        // Not while a handle is held: the drag would carry on from the state undone.
        if (viewer.grab) return;
        if (ImGui::IsKeyPressed(GLFW_KEY_Z))
            io.KeyShift ? session.redo() : session.undo();
        else if (ImGui::IsKeyPressed(GLFW_KEY_Y))
            session.redo();
        return;
    }
    if (ImGui::IsKeyPressed('S')) saveScreenshot(viewer);
    if (ImGui::IsKeyPressed('L')) // the next layout
        session.layout = ViewLayout((int(session.layout) + 1) % int(viewLayoutNames().size()));
    if (ImGui::IsKeyPressed('P'))
        saveFromWindow(viewer, "volclip-preset-", ".json",
                       [&](const std::filesystem::path& path) { session.savePreset(path); });
}

bool onOff(const ViewerScript& script, const ScriptStep& step, const std::string& word)
{
    if (word == "on") return true;
    if (word == "off") return false;
    throw Error(script.where(step) + step.verb + ": expected on or off, got " + word);
}

double number(const ViewerScript& script, const ScriptStep& step, const std::string& word)
{
    std::size_t used = 0;
    double value = 0.0;
    try {
        value = std::stod(word, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != word.size() || !std::isfinite(value))
        throw Error(script.where(step) + step.verb + ": expected a number, got " + word);
    return value;
}

/// The mouse-drag verb: TARGET DX,DY SECONDS [ctrl|shift] [left|right|middle] [nowait]. The drag
/// runs over the frames of the next SECONDS (feedSyntheticDrag); the step ends when it is
/// released, or with nowait at once (the next steps run while it goes on).
void startDrag(Viewer& viewer, const ViewerScript& script, const ScriptStep& step)
{
    const auto& a = step.args;
    SyntheticDrag drag;
    drag.active = true;
    drag.target = a[0];
    drag.delta = glm::dvec2(glm::dvec3(scene::parseVector(a[1] + ",0", "mouse-drag")));
    drag.seconds = number(script, step, a[2]);
    if (!(drag.seconds > 0.0 && drag.seconds <= 60.0))
        throw Error(script.where(step) + "mouse-drag: SECONDS must be in (0, 60], got " + a[2]);
    for (std::size_t i = 3; i < a.size(); ++i) {
        if (a[i] == "ctrl")
            drag.modifierKey = GLFW_KEY_LEFT_CONTROL;
        else if (a[i] == "shift")
            drag.modifierKey = GLFW_KEY_LEFT_SHIFT;
        else if (a[i] == "left")
            drag.button = GLFW_MOUSE_BUTTON_LEFT;
        else if (a[i] == "right")
            drag.button = GLFW_MOUSE_BUTTON_RIGHT;
        else if (a[i] == "middle")
            drag.button = GLFW_MOUSE_BUTTON_MIDDLE;
        else if (a[i] == "nowait")
            drag.wait = false;
        else
            throw Error(script.where(step) + "mouse-drag: expected ctrl, shift, left, right, " +
                        "middle or nowait, got " + a[i]);
    }
    // The target as the drag will look for it, checked now: view, panel, tf-point:N or X,Y.
    const std::string& target = drag.target;
    if (target.rfind("tf-point:", 0) == 0) {
        const std::string n = target.substr(9);
        if (n.empty() || n.size() > 3 || !std::all_of(n.begin(), n.end(), ::isdigit))
            throw Error(script.where(step) + "mouse-drag: expected tf-point:N, got " + target);
        // Its points are where the transfer function panel draws them.
        viewer.panel.openTransferFunction = true;
    } else if (target != "view" && target != "panel") {
        try {
            scene::parseVector(target + ",0", "mouse-drag");
        } catch (const Error&) {
            throw Error(script.where(step) +
                        "mouse-drag: expected view, panel, tf-point:N or X,Y, got " + target);
        }
    }
    viewer.drag = drag;
}

/// Where the viewer's parts lie in the window, as drawn last (window pixels), and what the panel
/// holds that the session does not: the `layout` script verb, for tests that send real input.
nlohmann::json layoutJson(const Viewer& viewer)
{
    const PanelState& panel = viewer.panel;
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& [name, at] : panel.browserRowsOnScreen)
        rows.push_back({{"name", name}, {"x", at.x}, {"y", at.y}});
    nlohmann::json layout = {
        {"view", {viewer.viewOrigin.x, viewer.viewOrigin.y, viewer.viewSize.x, viewer.viewSize.y}},
        {"panel", {0.0f, 0.0f, viewer.panelSize.x, viewer.panelSize.y}},
        {"path_field", {panel.pathFieldOnScreen.x, panel.pathFieldOnScreen.y}},
        {"browser_rows", rows},
        {"typed_path", std::string(panel.typedPath)},
        {"view_error", viewer.renderer.error()},
        {"browse_folder", panel.browseFolder},
        {"camera",
         {{"azimuth", viewer.session.camera().azimuthDeg},
          {"elevation", viewer.session.camera().elevationDeg}}},
        {"hover", viewer.hover ? readoutJson(*viewer.hover) : nlohmann::json()},
        {"hover_view", !viewer.hover      ? ""
                       : viewer.hoverIn3D ? "3d"
                                          : sliceAxisName(viewer.hoverAxis)},
        {"hover_depth_mm",
         viewer.hover && viewer.hoverIn3D ? nlohmann::json(viewer.hoverDepthMm) : nlohmann::json()},
        {"title", viewer.title},
        {"cube_faces", cubeFacesTowardCamera(glm::dmat3(viewer.session.camera().viewFromWorld()))},
        {"corner_text", viewerAnnotations(viewer, false).cornerLines},
        {"view_layout", viewLayoutNames()[std::size_t(viewer.session.layout)]},
        {"focus", viewNames()[std::size_t(viewer.session.focus)]},
        {"view_shown", viewer.show3D},
        {"empty_view", viewer.chooseSeries}};
    const scene::Scene& scene = viewer.session.scene();
    layout["crosshair"] = readoutJson(readPoint(scene, viewer.session.crosshairWorld));
    // Each slice view's rectangle, and where the crosshair lies on it (window pixels).
    nlohmann::json slices = nlohmann::json::object();
    for (const SliceViewState& view : viewer.slices) {
        const glm::dvec2 pixel = pixelOfWorld(view.frame, viewer.session.crosshairWorld);
        // World mm of window pixel (x, y): origin + x * x_step + y * y_step.
        const glm::dvec3 origin = worldOfPixel(view.frame, view.pixelAt({0.0, 0.0}));
        const glm::dvec3 xStep = worldOfPixel(view.frame, view.pixelAt({1.0, 0.0})) - origin;
        const glm::dvec3 yStep = worldOfPixel(view.frame, view.pixelAt({0.0, 1.0})) - origin;
        slices[sliceAxisName(view.axis)] = {
            {"rect", {view.topLeft.x, view.topLeft.y, view.size.x, view.size.y}},
            {"scale_bar",
             {{"mm", scaleBarFor(view).lengthMm}, {"pixels", scaleBarFor(view).pixels}}},
            {"world_of_window",
             {{"origin", {origin.x, origin.y, origin.z}},
              {"x_step", {xStep.x, xStep.y, xStep.z}},
              {"y_step", {yStep.x, yStep.y, yStep.z}}}},
            {"crosshair_at",
             {view.imageOrigin.x + (pixel.x + 0.5) * view.scale,
              view.imageOrigin.y + (pixel.y + 0.5) * view.scale}}};
    }
    layout["slices"] = slices;
    // The clip handles on each view: what a press there grabs, and where (window pixels): the
    // middle of a face's edge or a plane's line inside the view, a knob, a point of a sphere's
    // outline; in 3D, each handle's point.
    nlohmann::json handles = nlohmann::json::array();
    if (handlesOffered(viewer)) {
        const ClipGeometry geometry = clipGeometry(viewer.session);
        for (const SliceViewState& view : viewer.slices) {
            if (view.size.x <= 0.0f) continue;
            const glm::dvec2 low(view.topLeft.x, view.topLeft.y);
            const glm::dvec2 high = low + glm::dvec2(view.size.x, view.size.y);
            for (const SliceMark& mark : sliceMarks(geometry, projectionOf(view), low, high)) {
                glm::dvec2 at =
                    mark.circle ? mark.a + glm::dvec2(mark.b.x, 0.0) : 0.5 * (mark.a + mark.b);
                if (mark.grab.kind == ClipGrab::Kind::Plane) // the line's point nearest the middle
                    at =
                        mark.a + glm::clamp(glm::dot(0.5 * (low + high) - mark.a, mark.b - mark.a) /
                                                glm::dot(mark.b - mark.a, mark.b - mark.a),
                                            0.0, 1.0) *
                                     (mark.b - mark.a);
                nlohmann::json entry = grabJson(mark.grab);
                entry["view"] = sliceAxisName(view.axis);
                entry["at"] = {at.x, at.y};
                handles.push_back(entry);
            }
        }
        if (viewer.show3D) {
            const render::OrbitCamera& camera = viewer.session.camera();
            const ImVec2 origin = viewer.viewOrigin;
            const ImVec2 size(float(viewer.viewSize.x), float(viewer.viewSize.y));
            const glm::dmat4 clipFromWorld =
                camera.clipFromView(double(size.x) / size.y,
                                    render::boundingRadiusMm(viewer.session.scene().volume->grid)) *
                camera.viewFromWorld();
            for (const ScreenHandle& handle : screenHandles(viewer, clipFromWorld, origin, size)) {
                nlohmann::json entry = grabJson(handle.handle.grab);
                entry["view"] = "3d";
                entry["at"] = {handle.at.x, handle.at.y};
                handles.push_back(entry);
            }
        }
    }
    layout["clip_handles"] = handles;
    nlohmann::json measurements = nlohmann::json::array();
    for (const scene::MeasurementSpec& m : viewer.session.measurements()) {
        nlohmann::json points = nlohmann::json::array();
        for (const glm::dvec3& p : m.pointsMm) points.push_back({p.x, p.y, p.z});
        measurements.push_back(
            {{"type", nameOf(m.kind)}, {"points", points}, {"value", m.value()}});
    }
    layout["measurements"] = measurements;
    layout["pending_points"] = viewer.panel.pendingPoints.size();
    nlohmann::json legend = nlohmann::json::array();
    for (const LegendEntry& entry : viewerAnnotations(viewer, false).legend)
        legend.push_back(entry.name);
    layout["legend"] = legend;
    return layout;
}

/// Where a drag's target lies in the window this frame; nullopt while it is not drawn yet.
std::optional<glm::dvec2> dragStart(Viewer& viewer, const std::string& target)
{
    if (target == "view")
        return glm::dvec2(viewer.viewOrigin.x + 0.5 * viewer.viewSize.x,
                          viewer.viewOrigin.y + 0.5 * viewer.viewSize.y);
    if (target == "panel") // the panel's empty space, below its last widget
        return glm::dvec2(0.5 * viewer.panelSize.x, viewer.panelSize.y - 8.0);
    if (target.rfind("tf-point:", 0) == 0) {
        const std::size_t n = std::size_t(std::stoul(target.substr(9)));
        const auto& points = viewer.panel.curvePointsOnScreen;
        if (n >= points.size()) return std::nullopt;
        return glm::dvec2(points[n].x, points[n].y);
    }
    const glm::dvec3 at = scene::parseVector(target + ",0", "mouse-drag");
    return glm::dvec2(at.x, at.y);
}

/// This frame's events of the script's drag, a step a frame as a hand makes them: the cursor to
/// its start (and the modifier down), the button down, the cursor along the way by the time
/// passed until it ends there, the button up (and the modifier).
void feedSyntheticDrag(Viewer& viewer)
{
    SyntheticDrag& drag = viewer.drag;
    if (!drag.active) return;
    const auto push = [&](InputEvent::Type type, int code, bool down, glm::dvec2 at = {}) {
        viewer.input.push({type, code, down, 0, at.x, at.y});
    };
    switch (drag.phase) {
    case SyntheticDrag::Phase::ToStart: {
        const std::optional<glm::dvec2> from = dragStart(viewer, drag.target);
        if (!from) {
            // The panel opens this frame; its points are drawn by the next. A target that never
            // appears (a curve of fewer points) ends the drag unmade.
            if (++drag.framesWaited > 100) drag.active = false;
            return;
        }
        drag.from = *from;
        push(InputEvent::Type::MouseMove, 0, false, drag.from);
        if (drag.modifierKey >= 0) push(InputEvent::Type::Key, drag.modifierKey, true);
        drag.phase = SyntheticDrag::Phase::Press;
        return;
    }
    case SyntheticDrag::Phase::Press:
        push(InputEvent::Type::MouseButton, drag.button, true);
        drag.start = Clock::now();
        drag.phase = SyntheticDrag::Phase::Move;
        return;
    case SyntheticDrag::Phase::Move: {
        const double t = std::min(secondsSince(drag.start) / drag.seconds, 1.0);
        push(InputEvent::Type::MouseMove, 0, false, drag.from + t * drag.delta);
        if (t >= 1.0) drag.phase = SyntheticDrag::Phase::Release;
        return;
    }
    case SyntheticDrag::Phase::Release:
        push(InputEvent::Type::MouseButton, drag.button, false);
        if (drag.modifierKey >= 0) push(InputEvent::Type::Key, drag.modifierKey, false);
        drag.active = false;
        return;
    }
}

/// Whether what a script step asked for is on screen: its drag done and released (unless it
/// was given nowait), the worker idle, and the full picture of the session's state shown, or
/// that picture failed (an upload the GPU refused): the last good picture stays, with the
/// message on the view and in `layout`, and the session goes on, as for a person.
bool scriptStepShown(Viewer& viewer)
{
    // A held worker finishes nothing: what it holds is not waited for (hold-worker).
    const bool working = viewer.session.busy() && !viewer.session.workerHeld();
    if ((viewer.drag.active && viewer.drag.wait) || !viewer.input.empty() || working) return false;
    if (viewer.drag.active || !viewer.show3D) return true; // no 3D frame to wait for
    const ViewFrame& frame = viewer.renderer.shown();
    const bool shown = frame.stateVersion == std::uint64_t(viewer.session.version()) &&
                       !frame.interacting && frame.size == viewer.viewSize;
    return shown || (!viewer.renderer.busy() && !viewer.renderer.error().empty() &&
                     viewer.asked.version == viewer.session.version());
}

/// probe-point X Y 3d: X Y in window pixels on the 3D view: what hovering there reads, at the
/// first visible sample; "hit" false over the background.
void probe3DStep(Viewer& viewer, const ViewerScript& script, const ScriptStep& step)
{
    ViewerSession& session = viewer.session;
    const auto& a = step.args;
    const glm::dvec2 at(number(script, step, a[0]), number(script, step, a[1]));
    const glm::dvec2 inView = at - glm::dvec2(viewer.viewOrigin.x, viewer.viewOrigin.y);
    if (!viewer.show3D || inView.x < 0 || inView.y < 0 || inView.x >= viewer.viewSize.x ||
        inView.y >= viewer.viewSize.y)
        throw Error("probe-point: " + a[0] + "," + a[1] + " is outside the 3d view");
    session.waitIdle();
    const reference::RayPick& pick = pick3DAt(viewer, at);
    nlohmann::json readout =
        pick.hit ? readoutJson(readPick(session, pick)) : nlohmann::json::object();
    readout["hit"] = pick.hit;
    readout["depth_mm"] = pick.hit ? nlohmann::json(pick.depthMm) : nlohmann::json();
    readout["pixel"] = {pick.pixel.x, pick.pixel.y};
    readout["view"] = "3d";
    std::printf("%s\n", readout.dump().c_str());
    std::fflush(stdout);
}

/// probe-point X Y VIEW: X Y in window pixels on the slice view VIEW: what hovering there reads.
void probeSliceStep(Viewer& viewer, const ViewerScript& script, const ScriptStep& step)
{
    ViewerSession& session = viewer.session;
    const auto& a = step.args;
    const glm::dvec2 at(number(script, step, a[0]), number(script, step, a[1]));
    const auto view =
        std::find_if(viewer.slices.begin(), viewer.slices.end(),
                     [&](const SliceViewState& v) { return sliceAxisName(v.axis) == a[2]; });
    if (view == viewer.slices.end())
        throw Error("probe-point: unknown view " + a[2] +
                    " (expected axial, coronal, sagittal or 3d)");
    if (!view->contains(at))
        throw Error("probe-point: " + a[0] + "," + a[1] + " is outside the " + a[2] + " view");
    nlohmann::json readout = readoutJson(readSlicePoint(session, *view, at));
    readout["view"] = a[2];
    std::printf("%s\n", readout.dump().c_str());
    std::fflush(stdout);
}

/// tool crosshair|distance|angle.
void toolStep(Viewer& viewer, const std::vector<std::string>& a)
{
    const std::map<std::string, SliceTool> tools = {{"crosshair", SliceTool::Crosshair},
                                                    {"distance", SliceTool::Distance},
                                                    {"angle", SliceTool::Angle}};
    const auto tool = tools.find(a[0]);
    if (tool == tools.end())
        throw Error("tool: expected crosshair, distance or angle, got " + a[0]);
    viewer.panel.tool = tool->second;
    viewer.panel.pendingPoints.clear();
}

/// label ID shown|hidden|tagged|untagged|kept|clipped.
void labelStep(ViewerSession& session, const ViewerScript& script, const ScriptStep& step)
{
    const auto& a = step.args;
    const double id = number(script, step, a[0]);
    auto label = std::find_if(session.labels().begin(), session.labels().end(),
                              [&](const LabelState& l) { return l.id == id; });
    if (label == session.labels().end()) throw Error("label " + a[0] + ": not in the label map");
    LabelState state = *label;
    const std::string& what = a[1];
    if (what == "shown" || what == "hidden")
        state.shown = what == "shown";
    else if (what == "tagged" || what == "untagged")
        state.tagged = what == "tagged";
    else if (what == "kept" || what == "clipped")
        state.keptInCut = what == "kept";
    else
        throw Error("label: expected shown, hidden, tagged, untagged, kept or clipped, got " +
                    what);
    session.setLabel(state);
}

/// The overlay verbs but `overlay FILE`: overlay-threshold N LOW [HIGH], overlay-colours N MAP
/// [NEGATIVE], overlay-opacity N A, overlay-style N blend|on-top, overlay-clipped N on|off,
/// overlay-remove N (N from 1).
void overlayStep(ViewerSession& session, const ViewerScript& script, const ScriptStep& step)
{
    const auto& a = step.args;
    const double number1 = number(script, step, a[0]);
    if (!(number1 >= 1.0 && number1 <= double(session.overlays().size())) ||
        number1 != std::floor(number1))
        throw Error(step.verb + ": no overlay " + a[0] + " (there are " +
                    std::to_string(session.overlays().size()) + ")");
    const std::size_t index = std::size_t(number1) - 1;
    if (step.verb == "overlay-remove") return session.removeOverlay(index);
    if (a.size() < 2) throw Error(step.verb + ": expected a value after the overlay's number");
    scene::OverlaySpec overlay = session.overlays()[index];
    if (step.verb == "overlay-threshold") {
        overlay.low = float(number(script, step, a[1]));
        // A low threshold alone keeps the high one as it applies now.
        overlay.high = a.size() > 2
                           ? float(number(script, step, a[2]))
                           : std::max(*overlay.low, session.overlayThresholds(index).second);
    } else if (step.verb == "overlay-colours") {
        overlay.colours = a[1];
        if (a.size() > 2) overlay.negativeColours = a[2];
    } else if (step.verb == "overlay-opacity") {
        overlay.opacity = float(number(script, step, a[1]));
    } else if (step.verb == "overlay-style") {
        overlay.mode = scene::parseNamed<render::OverlayMode>(a[1], "overlay-style");
    } else if (step.verb == "overlay-clipped") {
        overlay.clipped = onOff(script, step, a[1]);
    }
    session.setOverlay(index, std::move(overlay));
}

/// movie-mode turntable [DEGREES] | sweep [X,Y,Z,NX,NY,NZ:A:B] | keyframes.
void movieModeStep(Viewer& viewer, const ViewerScript& script, const ScriptStep& step)
{
    const auto& a = step.args;
    PanelState& panel = viewer.panel;
    if (a[0] == "turntable") {
        if (a.size() > 1) panel.turntableDeg = float(number(script, step, a[1]));
        setMovieMode(viewer.session, panel, MovieMode::Turntable);
    } else if (a[0] == "sweep") {
        if (a.size() > 1) {
            const std::vector<std::string> parts = splitAt(a[1], ':');
            if (parts.size() != 3)
                throw Error("movie-mode sweep: expected X,Y,Z,NX,NY,NZ:A:B, got " + a[1]);
            panel.sweep.plane = scene::parseClipPlane(parts[0], "movie-mode sweep");
            panel.sweep.fromMm = scene::parseVector(parts[1] + ",0,0", "movie-mode sweep").x;
            panel.sweep.toMm = scene::parseVector(parts[2] + ",0,0", "movie-mode sweep").x;
        }
        setMovieMode(viewer.session, panel, MovieMode::Sweep);
    } else if (a[0] == "keyframes") {
        setMovieMode(viewer.session, panel, MovieMode::Keyframes);
    } else {
        throw Error("movie-mode: expected turntable, sweep or keyframes, got " + a[0]);
    }
}

/// One step of a script, through the same session calls the panels and the mouse make.
/// Returns the frames to wait before the next step.
int runStep(Viewer& viewer, const ViewerScript& script, const ScriptStep& step)
{
    ViewerSession& session = viewer.session;
    const auto& a = step.args;
    const std::string& verb = step.verb;
    const auto vec = [&](const std::string& word) {
        try {
            return scene::parseVector(word, verb);
        } catch (const Error& e) {
            throw Error(script.where(step) + e.what());
        }
    };
    const auto delta = [&] {
        return glm::dvec2(number(script, step, a[0]), number(script, step, a[1]));
    };
    try {
        if (verb == "preset")
            session.loadPreset(a[0]);
        else if (verb == "technique")
            session.setTechnique(a[0]);
        else if (verb == "mode")
            session.setMode(a[0]);
        else if (verb == "clipping")
            session.setClipEnabled(onOff(script, step, a[0]));
        else if (verb == "clip-label")
            session.setLabelClips(std::uint16_t(number(script, step, a[0])),
                                  onOff(script, step, a[1]));
        else if (verb == "clip-translate")
            session.setClipTranslate(vec(a[0]));
        else if (verb == "clip-rotate")
            session.setClipRotate(vec(a[0]));
        else if (verb == "clip-scale")
            session.setClipScale(number(script, step, a[0]));
        else if (verb == "drag-clip")
            session.dragClip(delta(), viewer.viewSize.y);
        else if (verb == "orbit")
            session.orbit(delta());
        else if (verb == "pan")
            session.pan(delta(), viewer.viewSize.y);
        else if (verb == "zoom")
            session.zoomBy(number(script, step, a[0]));
        else if (verb == "view")
            session.showStandardView(parseStandardView(a[0]));
        else if (verb == "reset")
            session.resetCamera();
        else if (verb == "box-around-labels") {
            // IDS [MARGIN_MM]: "37,38" or "37-40".
            const std::vector<std::uint16_t> ids = segmentation::parseLabelIds(a[0], verb);
            session.addBoxAroundLabels(ids, a.size() > 1 ? number(script, step, a[1]) : 5.0);
        } else if (verb == "slice-window") {
            if (a.size() == 1)
                session.setSliceWindowPreset(a[0]);
            else if (const double width = number(script, step, a[0]); width > 0.0)
                session.sliceWindow =
                    render::Window::fromWidthLevel(width, number(script, step, a[1]));
            else
                throw Error("slice-window: the width must be above 0");
        } else if (verb == "view-layout") {
            session.layout = parseViewLayout(a[0]);
            if (a.size() > 1) session.focus = parseViewName(a[1]);
        } else if (verb == "tool") {
            toolStep(viewer, a);
        } else if (verb == "probe-point" && a[2] == "3d") {
            probe3DStep(viewer, script, step);
        } else if (verb == "probe-point") {
            probeSliceStep(viewer, script, step);
        } else if (verb == "handles-3d") {
            viewer.panel.handles3D = onOff(script, step, a[0]);
        } else if (verb == "undo" || verb == "redo") {
            if (!(verb == "undo" ? session.undo() : session.redo()))
                throw Error(script.where(step) + verb + ": no step to " + verb);
        } else if (verb == "overlay") {
            session.addOverlay(a[0]);
        } else if (verb.rfind("overlay-", 0) == 0) {
            overlayStep(session, script, step);
        } else if (verb == "colour-bar") {
            session.setColourBar(onOff(script, step, a[0]));
        } else if (verb == "keyframe") {
            const std::optional<double> at =
                a.empty() ? std::nullopt : std::optional<double>(number(script, step, a[0]));
            // A keyframe makes the movie one of keyframes, as the panel's mode does; that mode
            // takes the view as it is as its first keyframe.
            bool added = false;
            if (movieModeOf(session.movie()) != MovieMode::Keyframes) {
                // Keyframes set aside by another mode come back; without any, the mode's own
                // first keyframe is the view as it is, which is this one unless T is given.
                added = viewer.panel.keptKeyframes.empty() && !at;
                setMovieMode(session, viewer.panel, MovieMode::Keyframes);
            }
            if (!added) session.addKeyframe(at);
        } else if (verb == "keyframe-remove") {
            session.removeKeyframe(std::size_t(std::max(number(script, step, a[0]), 1.0)) - 1);
        } else if (verb == "movie-mode") {
            movieModeStep(viewer, script, step);
        } else if (verb == "movie-length") {
            scene::MovieSpec movie = session.movie();
            movie.durationS = number(script, step, a[0]);
            if (a.size() > 1) {
                const double fps = number(script, step, a[1]);
                if (!(fps >= 1.0 && fps <= 240.0) || fps != std::floor(fps))
                    throw Error("movie-length: fps " + a[1] + ": expected a whole number 1..240");
                movie.fps = int(fps);
            }
            session.setMovie(std::move(movie));
        } else if (verb == "movie-size") {
            viewer.panel.movieSize = scene::parseSize(a[0], "movie-size");
        } else if (verb == "scrub") {
            viewer.panel.scrubS = number(script, step, a[0]);
            session.showMovieFrame(viewer.panel.scrubS);
        } else if (verb == "movie" || verb == "movie-start") {
            session.waitIdle();
            startMovie(viewer, a[0],
                       a.size() > 1 ? std::optional<double>(number(script, step, a[1]))
                                    : std::nullopt);
            if (verb == "movie") {
                viewer.movie.wait();
                const std::optional<std::string> outcome = followMovie(viewer);
                if (outcome && !outcome->empty()) throw Error("movie " + a[0] + ": " + *outcome);
                std::printf("%s\n", a[0].c_str());
            }
        } else if (verb == "movie-cancel") {
            viewer.movie.cancel();
        } else if (verb == "movie-wait") {
            viewer.movie.wait();
            followMovie(viewer);
        } else if (verb == "movie-state") {
            io::checkOutputPath(a[0], {".json"}, "movie-state");
            followMovie(viewer);
            writeJsonFile(a[0], moviePanelState(session, viewer.panel));
        } else if (verb == "tf")
            session.setTfPreset(a[0]);
        else if (verb == "window")
            session.setWindow(number(script, step, a[0]), number(script, step, a[1]));
        else if (verb == "tags")
            session.setTagsOn(onOff(script, step, a[0]));
        else if (verb == "label") {
            labelStep(session, script, step);
        } else if (verb == "crosshair")
            session.crosshairWorld = vec(a[0]);
        else if (verb == "screenshot") {
            const int multiplier = a.size() > 1 ? int(number(script, step, a[1])) : 1;
            session.waitIdle();
            saveAnnotatedScreenshot(viewer, a[0], viewer.viewSize, multiplier);
            std::printf("%s\n", a[0].c_str());
        } else if (verb == "window-screenshot") {
            viewer.panel.windowScreenshot = a[0];
            return 1; // taken after the next frame is drawn
        } else if (verb == "save-preset") {
            io::checkOutputPath(a[0], {".json"}, "save-preset");
            session.savePreset(a[0]);
        } else if (verb == "drop") {
            std::vector<const char*> paths;
            for (const std::string& path : a) paths.push_back(path.c_str());
            onDrop(viewer.window, int(paths.size()), paths.data());
        } else if (verb == "open-series") {
            session.openSeries(int(number(script, step, a[0])));
        } else if (verb == "panel-state") {
            io::checkOutputPath(a[0], {".json"}, "panel-state");
            session.waitIdle();
            nlohmann::json state = dataPanelState(session);
            state["message"] = viewer.panel.message; // the line at the panel's top
            writeJsonFile(a[0], state);
        } else if (verb == "hold-worker") {
            session.holdWorker(onOff(script, step, a[0]));
        } else if (verb == "open-panel") {
            if (a[0] == "data")
                viewer.panel.openData = true;
            else if (a[0] == "transfer-function")
                viewer.panel.openTransferFunction = true;
            else if (a[0] == "movie")
                viewer.panel.openMovie = true;
            else
                throw Error("open-panel: expected data, transfer-function or movie, got " + a[0]);
            return 2; // opened by the next frame, laid out by the one after
        } else if (verb == "focus-path") {
            viewer.panel.focusPath = true;
            return 2;
        } else if (verb == "layout") {
            io::checkOutputPath(a[0], {".json"}, "layout");
            writeJsonFile(a[0], layoutJson(viewer));
        } else if (verb == "mouse-drag") {
            startDrag(viewer, script, step);
            return 1;
        } else if (verb == "frames")
            return std::max(int(number(script, step, a[0])), 0);
        else if (verb == "quit")
            viewer.quit = true;
    } catch (const Error& e) {
        const std::string message = e.what();
        if (message.rfind(script.file.string() + ":", 0) == 0) throw;
        throw Error(script.where(step) + message);
    }
    // Scripts are deterministic: each step's work is done before the next.
    session.waitIdle();
    if (!session.lastError().empty()) throw Error(script.where(step) + session.lastError());
    return 1;
}

/// Ask the render thread for the frame the 3D view needs now, unless it is what was asked last:
/// reduced while something is dragged and moving (dragRenderSize), full when it is released or
/// still for 150 ms.
void requestFrame(Viewer& viewer)
{
    ViewerSession& session = viewer.session;
    if (!viewer.show3D) return;
    const auto now = Clock::now();
    if (session.version() != viewer.seenVersion) {
        viewer.seenVersion = session.version();
        viewer.lastChange = now;
    }
    const bool moving = now - viewer.lastChange < std::chrono::milliseconds(150);
    const bool reduced = viewer.interacting && moving;
    // Until a drag frame has been measured, a full frame's cost per pixel at half the samples.
    const double msPerPixel =
        viewer.dragMsPerPixel > 0.0 ? viewer.dragMsPerPixel : 0.5 * viewer.fullMsPerPixel;
    const glm::ivec2 size = reduced ? dragRenderSize(viewer.viewSize, msPerPixel) : viewer.viewSize;
    const AskedFrame asked{session.version(), size, reduced};
    if (viewer.renderer.takeAbandoned()) viewer.asked = {};
    if (asked.version == viewer.asked.version && asked.size == viewer.asked.size &&
        asked.interacting == viewer.asked.interacting)
        return;
    viewer.renderer.request(session.frameRequest(size, reduced));
    viewer.asked = asked;
}

/// What follows from the session's news of this frame: a new scene's names in the title; an
/// open that ended well takes the message of what failed before it off the panel.
void afterSessionChanges(Viewer& viewer)
{
    ViewerSession& session = viewer.session;
    if (viewer.chooseSeries && session.sceneVersion() != viewer.placeholderScene) {
        // The placeholder was never the user's: no step back to it.
        viewer.chooseSeries = false;
        session.clearHistory();
    }
    viewer.panel.chooseSeries = viewer.chooseSeries;
    if (viewer.titledScene != session.sceneVersion()) {
        viewer.titledScene = session.sceneVersion();
        viewer.panel.pendingPoints.clear(); // of a measurement on the scene before
        viewer.title = oneLine(
            viewer.chooseSeries
                ? "volclip - " + viewer.options.openAtStart.front().string() + ": choose a series"
                : windowTitle(session.scene(), viewer.options.annotate == AnnotateMode::Anonymous));
        glfwSetWindowTitle(viewer.window, viewer.title.c_str());
    }
    if (viewer.seenOpenVersion != session.openVersion()) {
        viewer.seenOpenVersion = session.openVersion();
        if (session.openError().empty()) {
            viewer.panel.message.clear();
            viewer.panel.fieldId.clear();
        }
    }
}

/// A frame the render thread finished: shown from now on, and measured.
void showNewestFrame(Viewer& viewer, FrameRecord& record)
{
    for (const std::string& warning : viewer.renderer.takeWarnings()) {
        warn(warning);
        viewer.panel.message = warning;
    }
    if (!viewer.renderer.takeNewest()) return;
    const ViewFrame& frame = viewer.renderer.shown();
    record.viewMs = frame.renderMs;
    viewer.session.setLastFrameMs(frame.renderMs);
    const double pixels = double(frame.size.x) * double(frame.size.y);
    // Smoothed over a few frames: one slow frame (a first frame's program compile) does not
    // shrink every drag after it.
    double& cost = frame.interacting ? viewer.dragMsPerPixel : viewer.fullMsPerPixel;
    const double measured = frame.renderMs / std::max(pixels, 1.0);
    cost = cost > 0.0 ? 0.6 * cost + 0.4 * measured : measured;
}

void writeStats(const std::filesystem::path& path, const std::vector<FrameRecord>& records)
{
    nlohmann::json frames = nlohmann::json::array();
    for (const FrameRecord& r : records)
        frames.push_back({{"t_ms", r.tMs},
                          {"ui_ms", r.uiMs},
                          {"view_ms", r.viewMs ? nlohmann::json(*r.viewMs) : nlohmann::json()},
                          {"interacting", r.interacting},
                          {"view_size", {r.viewSize.x, r.viewSize.y}},
                          {"render_size", {r.renderSize.x, r.renderSize.y}}});
    writeJsonFile(path, {{"frames", frames}});
}

/// GLFW's events of the window go to the viewer (its user pointer) and its input queue.
void installCallbacks(GLFWwindow* window)
{
    glfwSetDropCallback(window, onDrop);
    glfwSetKeyCallback(window, onKey);
    glfwSetCharCallback(window, onCharacter);
    glfwSetMouseButtonCallback(window, onMouseButton);
    glfwSetCursorPosCallback(window, onCursor);
    glfwSetScrollCallback(window, onScroll);
    glfwSetWindowFocusCallback(window, onFocus);
    glfwSetCursorEnterCallback(window, onCursorEnter);
}

/// The panel and the views of one interface frame, laid out in the framebuffer.
void drawViewerFrame(Viewer& viewer, glm::ivec2 framebuffer)
{
    ViewerSession& session = viewer.session;
    const float width = float(framebuffer.x), height = float(framebuffer.y);
    drawPanels(session, viewer.panel, ImVec2(0, 0), ImVec2(kPanelWidth, height), viewer.viewSize);
    viewer.panelSize = ImVec2(kPanelWidth, height);
    const std::array<ViewRect, 4> views =
        layoutViews(session.layout, session.focus,
                    {{kPanelWidth, 0.0f}, {std::max(width - kPanelWidth, 1.0f), height}});
    const auto imVec = [](glm::vec2 v) { return ImVec2(v.x, v.y); };
    viewer.show3D = views[0].shown();
    viewer.hover.reset();
    viewer.hoverIn3D = false;
    if (viewer.show3D)
        draw3DView(viewer, imVec(views[0].origin), imVec(views[0].size));
    else
        viewer.interacting = ImGui::IsAnyItemActive();
    for (std::size_t i = 0; i < 3; ++i) {
        SliceViewState& view = viewer.slices[i];
        if (views[i + 1].shown())
            drawSliceView(viewer, view, imVec(views[i + 1].origin), imVec(views[i + 1].size));
        else
            view.size = ImVec2(0, 0);
    }
    drawHoverReadout(viewer);
}

} // namespace

int runViewer(scene::Scene scene, const ViewerOptions& options)
{
    std::optional<ViewerScript> script;
    if (options.script) script = readViewerScript(*options.script);
    // The window fits the 3D view at --size, the slice column beside it and the panel.
    const glm::ivec2 viewSize = scene.settings.size;
    const int sliceColumn = std::max(viewSize.y / 3, 120);
    const glm::ivec2 windowSize(int(kPanelWidth) + viewSize.x + sliceColumn,
                                std::max(viewSize.y, 360));
    gl::WindowContext context(windowSize, "volclip — " + scene.volumeName);
    // The window is open: the warnings held so far (of the scene) are printed, and the
    // viewer's own from here on as they come.
    holdWarnings(false);
    std::fprintf(stderr, "volclip: viewer on %s\n", context.description().c_str());
    ViewerSession session(options.spec, std::move(scene), options.builder);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr; // nothing written to the user's folder unasked
    ImGui::StyleColorsDark();
    // The backend's own callbacks are not installed: GLFW's events go to the input queue.
    ImGui_ImplGlfw_InitForOpenGL(context.window(), false);
    ImGui_ImplOpenGL3_Init("#version 450");

    int status = 0;
    try {
        ViewRenderer renderer(context.window());
        // A finished frame wakes the event loop, which may be waiting for input.
        renderer.onFrameFinished([] { glfwPostEmptyEvent(); });
        session.setRenderer(
            [&renderer](const ViewFrameRequest& request) { return renderer.renderImage(request); },
            [&renderer](const ViewFrameRequest& request) { renderer.upload(request); });
        Viewer viewer(session, options, context.window(), renderer);
        viewer.chooseSeries = options.chooseSeries && !options.openAtStart.empty();
        viewer.placeholderScene = session.sceneVersion();
        // ImGui's GLFW backend keeps its state elsewhere: the window's user pointer is free.
        glfwSetWindowUserPointer(context.window(), &viewer);
        installCallbacks(context.window());
        if (!options.openAtStart.empty()) session.open(options.openAtStart);
        int frames = 0;
        std::size_t nextStep = 0;
        int waitFrames = 0;
        const auto start = Clock::now();
        while (!context.shouldClose() && !viewer.quit) {
            // Frames at the display's rate (or 60 a second without one) while anything moves
            // or waits; asleep until input, a finished 3D frame or the worker otherwise.
            const bool animate = session.busy() || viewer.interacting || !viewer.input.empty() ||
                                 script || options.maxFrames > 0;
            if (animate)
                glfwPollEvents();
            else
                glfwWaitEventsTimeout(0.25); // a finished 3D frame posts an event too
            const auto frameStart = Clock::now();
            FrameRecord record;
            record.tMs = std::chrono::duration<double, std::milli>(frameStart - start).count();
            session.poll();
            afterSessionChanges(viewer);
            showNewestFrame(viewer, record);

            // ImGui is the interface's until its frame is drawn (a movie annotates frames
            // with it on its own thread).
            std::unique_lock imgui(imguiMutex());
            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            feedSyntheticDrag(viewer);
            viewer.input.feed(ImGui::GetIO());
            ImGui::NewFrame();
            const glm::ivec2 framebuffer = context.framebufferSize();
            drawViewerFrame(viewer, framebuffer);
            if (!ImGui::IsMouseDown(ImGuiMouseButton_Left)) viewer.grab.reset();
            handleKeys(viewer);
            // A step of undo once nothing is held: a drag, or typing in a field, is one.
            if (!ImGui::IsAnyMouseDown() && !ImGui::IsAnyItemActive() && !viewer.interacting)
                session.commitStep();
            if (viewer.panel.screenshotRequested) {
                viewer.panel.screenshotRequested = false;
                saveScreenshot(viewer);
            }
            if (viewer.panel.movieExportRequested) {
                viewer.panel.movieExportRequested = false;
                try {
                    startMovie(viewer, viewer.panel.movieFile, std::nullopt);
                } catch (const std::exception& e) {
                    viewer.panel.movieOutcome = oneLine(e.what());
                }
            }
            if (viewer.panel.movieCancelRequested) {
                viewer.panel.movieCancelRequested = false;
                viewer.movie.cancel();
            }
            followMovie(viewer);
            requestFrame(viewer);
            ImGui::Render();
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, framebuffer.x, framebuffer.y);
            glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            imgui.unlock();
            if (!viewer.panel.windowScreenshot.empty()) {
                saveWindowScreenshot(framebuffer, viewer.panel.windowScreenshot);
                std::printf("%s\n", viewer.panel.windowScreenshot.c_str());
                viewer.panel.windowScreenshot.clear();
            }
            context.swapBuffers();
            // The frame's own time: building it, drawing it and handing it to the display
            // (which, without a GPU, waits for the rasterizer between two bands of a 3D frame).
            record.uiMs =
                std::chrono::duration<double, std::milli>(Clock::now() - frameStart).count();
            record.interacting = viewer.asked.interacting;
            record.viewSize = viewer.viewSize;
            record.renderSize = renderer.shown().size;
            if (options.statsFile) viewer.records.push_back(record);
            ++frames;
            if (options.maxFrames > 0 && frames >= options.maxFrames) break;
            // Scripts are deterministic: a step runs once the one before it is on screen (its
            // drag released, the worker idle, the full picture of its state shown); meanwhile
            // the interface runs on as for a person.
            if (script && (nextStep == 0 || scriptStepShown(viewer))) {
                if (--waitFrames <= 0) {
                    if (nextStep == script->steps.size()) break;
                    waitFrames = runStep(viewer, *script, script->steps[nextStep++]);
                }
            }
            // Without a display's vertical sync (Xvfb, some remote desktops), at most 60
            // interface frames a second, and 30 while a 3D frame renders: on a machine without
            // a GPU the interface's frames share the cores with it.
            if (animate) {
                const double left =
                    (renderer.busy() ? 1.0 / 30.0 : 1.0 / 60.0) - secondsSince(frameStart);
                if (left > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(left));
            }
        }
        session.waitIdle();
        if (options.screenshotOnExit) {
            saveAnnotatedScreenshot(viewer, *options.screenshotOnExit,
                                    session.scene().settings.size, 1);
            std::printf("%s\n", options.screenshotOnExit->string().c_str());
        }
        if (options.presetOnExit) session.savePreset(*options.presetOnExit);
        if (options.statsFile) writeStats(*options.statsFile, viewer.records);
        // The render thread ends (after its frame) before the session it was given goes.
        session.setRenderer({}, {});
        glfwSetWindowUserPointer(context.window(), nullptr);
    } catch (...) {
        session.setRenderer({}, {});
        glfwSetWindowUserPointer(context.window(), nullptr);
        ImGui_ImplOpenGL3_Shutdown();
        ImGui_ImplGlfw_Shutdown();
        ImGui::DestroyContext();
        throw;
    }
    std::fflush(stdout);
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    return status;
}

} // namespace volclip::app
