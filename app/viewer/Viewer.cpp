#include "Viewer.h"
#include "OutputFiles.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Text.h"
#include "SliceView.h"
#include "ViewerPanels.h"
#include "ViewerScript.h"
#include "ViewerSession.h"

#include "volclip/gl/Context.h"
#include "volclip/gl/GlObject.h"
#include "volclip/gl/Readback.h"
#include "volclip/io/Error.h"
#include "volclip/io/Message.h"
#include "volclip/render/Camera.h"

#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <epoxy/gl.h>
#include <imgui.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

namespace volclip::app {

namespace {

constexpr float kPanelWidth = 360.0f;

/// One of the three slice views: what it last drew, so it redraws only on change.
struct SliceViewState {
    SliceAxis axis = SliceAxis::Axial;
    SliceFrame frame;
    PictureTexture texture;
    std::string drawnKey;
};

std::array<SliceViewState, 3> sliceViews()
{
    std::array<SliceViewState, 3> views;
    views[0].axis = SliceAxis::Axial;
    views[1].axis = SliceAxis::Coronal;
    views[2].axis = SliceAxis::Sagittal;
    return views;
}

struct Viewer {
    Viewer(ViewerSession& s, const ViewerOptions& o, GLFWwindow* w)
        : session(s), options(o), window(w)
    {
    }
    ViewerSession& session;
    const ViewerOptions& options;
    GLFWwindow* window;
    PanelState panel;
    PictureTexture view3D;
    int drawnVersion = -1;
    glm::ivec2 drawnSize{0};
    bool drawnInteracting = false;
    glm::ivec2 viewSize{1};
    bool interacting = false;
    std::array<SliceViewState, 3> slices = sliceViews();
    bool quit = false;
};

/// GLFW's drop callback: files and folders dropped on the window open in the session. The
/// `drop` script verb calls it too, so that a script drops as the desktop does.
void onDrop(GLFWwindow* window, int count, const char** paths)
{
    auto* viewer = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
    if (!viewer || count <= 0) return;
    viewer->session.open(std::vector<std::filesystem::path>(paths, paths + count));
}

void saveWindowScreenshot(const glm::ivec2 size, const std::filesystem::path& path)
{
    checkOutputPath(path, {".png"}, "window-screenshot");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    io::writePng(gl::readPixels(size), path);
}

/// The 3D view: the ray caster's picture, mouse camera and clip dragging, the crosshair, the
/// frame time and the worker's progress.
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
    const ImVec2 topLeft = ImGui::GetCursorScreenPos();
    ImGui::InvisibleButton("3d", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                               ImGuiButtonFlags_MouseButtonMiddle);
    const ImGuiIO& io = ImGui::GetIO();
    // Dragging anything (the view, a slider, the curve) previews at half the samples.
    viewer.interacting = ImGui::IsItemActive() || ImGui::IsAnyItemActive();
    if (viewer.interacting && (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f)) {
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
    if (ImGui::IsItemHovered() && io.MouseWheel != 0.0f)
        session.zoomBy(std::pow(1.1, io.MouseWheel));

    // Full quality when still; half the samples while the mouse moves the scene.
    if (session.version() != viewer.drawnVersion || viewer.viewSize != viewer.drawnSize ||
        viewer.drawnInteracting != viewer.interacting) {
        const io::Image image = session.render3D(viewer.viewSize, viewer.interacting);
        viewer.view3D.upload({image.width, image.height}, image.rgba.data());
        viewer.drawnVersion = session.version();
        viewer.drawnSize = viewer.viewSize;
        viewer.drawnInteracting = viewer.interacting;
    }
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddImage(viewer.view3D.id(), topLeft, ImVec2(topLeft.x + size.x, topLeft.y + size.y));

    // The crosshair of the slice views, projected.
    const render::OrbitCamera& camera = session.camera();
    const glm::dmat4 clipFromWorld =
        camera.clipFromView(double(size.x) / size.y,
                            render::boundingRadiusMm(session.scene().volume->grid)) *
        camera.viewFromWorld();
    const glm::dvec4 p = clipFromWorld * glm::dvec4(session.crosshairWorld, 1.0);
    if (p.w > 0.0) {
        const ImVec2 at(topLeft.x + float((p.x / p.w * 0.5 + 0.5) * size.x),
                        topLeft.y + float((0.5 - p.y / p.w * 0.5) * size.y));
        const ImU32 yellow = IM_COL32(255, 220, 0, 220);
        draw->AddLine(ImVec2(at.x - 8, at.y), ImVec2(at.x + 8, at.y), yellow, 1.5f);
        draw->AddLine(ImVec2(at.x, at.y - 8), ImVec2(at.x, at.y + 8), yellow, 1.5f);
    }

    // Orientation: the patient axes as seen from the camera, lettered at their tips.
    const glm::dmat3 viewRotation(camera.viewFromWorld());
    const ImVec2 base(topLeft.x + 36, topLeft.y + size.y - 36);
    const std::pair<glm::dvec3, const char*> axes[] = {
        {{1, 0, 0}, "R"}, {{0, 1, 0}, "A"}, {{0, 0, 1}, "S"}};
    const ImU32 axisColours[] = {IM_COL32(255, 90, 90, 255), IM_COL32(90, 255, 90, 255),
                                 IM_COL32(110, 140, 255, 255)};
    for (int i = 0; i < 3; ++i) {
        const glm::dvec3 v = viewRotation * axes[i].first;
        const ImVec2 tip(base.x + float(24.0 * v.x), base.y - float(24.0 * v.y));
        draw->AddLine(base, tip, axisColours[i], 2.0f);
        draw->AddText(ImVec2(tip.x - 4, tip.y - 7), axisColours[i], axes[i].second);
    }

    char readout[128];
    std::snprintf(readout, sizeof readout, "%.0f ms  %dx%d%s", session.lastFrameMs(),
                  viewer.viewSize.x, viewer.viewSize.y, viewer.interacting ? "  (preview)" : "");
    draw->AddText(ImVec2(topLeft.x + 8, topLeft.y + 6), IM_COL32(255, 255, 255, 200), readout);
    if (session.busy()) {
        ImGui::SetCursorScreenPos(ImVec2(topLeft.x + 8, topLeft.y + size.y - 30));
        char label[200];
        const std::string stage = session.busyStage();
        std::snprintf(label, sizeof label, "%s%s%s ... %.1f s", session.busyLabel().c_str(),
                      stage.empty() ? "" : ": ", stage.c_str(), session.busySeconds());
        // The scene builder reports how far it is; a build that reports nothing sweeps, to show
        // the worker is alive.
        const double fraction = session.busyFraction();
        const float shown =
            fraction >= 0.0 ? float(fraction) : float(std::fmod(ImGui::GetTime() * 0.5, 1.0));
        ImGui::ProgressBar(shown, ImVec2(std::min(size.x - 16.0f, 420.0f), 0), label);
    }
    if (!session.lastError().empty())
        draw->AddText(ImVec2(topLeft.x + 8, topLeft.y + 24), IM_COL32(255, 90, 90, 255),
                      session.lastError().c_str());
    ImGui::End();
    ImGui::PopStyleVar();
}

/// One slice view: the picture with the label overlay, the clip objects' cross-sections, the
/// crosshair and orientation letters. Left drag moves the crosshair, right drag sets the window
/// (horizontal: width, vertical: level) as radiology viewers do, the wheel steps through slices.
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
    view.frame = sliceFrame(scene.volume->grid, view.axis, session.crosshairWorld[axisIndex]);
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
                                             overlay.labels ? &overlay : nullptr);
        view.texture.upload(image.size, image.rgba.data());
        view.drawnKey = key;
    }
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
    ImGui::InvisibleButton("slice", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    const ImGuiIO& io = ImGui::GetIO();
    if (ImGui::IsItemActive() && ImGui::IsMouseDown(ImGuiMouseButton_Left)) {
        const glm::dvec2 pixel((io.MousePos.x - imageOrigin.x) / scale - 0.5,
                               (io.MousePos.y - imageOrigin.y) / scale - 0.5);
        session.crosshairWorld = worldOfPixel(view.frame, pixel);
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
    const ImVec2 cross = screenOf(pixelOfWorld(view.frame, session.crosshairWorld));
    const ImU32 yellow = IM_COL32(255, 220, 0, 160);
    draw->AddLine(ImVec2(topLeft.x, cross.y), ImVec2(topLeft.x + size.x, cross.y), yellow);
    draw->AddLine(ImVec2(cross.x, topLeft.y), ImVec2(cross.x, topLeft.y + size.y), yellow);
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
        const std::filesystem::path path = nextFreePath(stem, extension);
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
        viewer.session.saveScreenshot(path, viewer.viewSize, viewer.panel.screenshotMultiplier);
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
    if (ImGui::IsKeyPressed('S')) saveScreenshot(viewer);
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
        else if (verb == "tf")
            session.setTfPreset(a[0]);
        else if (verb == "window")
            session.setWindow(number(script, step, a[0]), number(script, step, a[1]));
        else if (verb == "tags")
            session.setTagsOn(onOff(script, step, a[0]));
        else if (verb == "label") {
            const double id = number(script, step, a[0]);
            auto label = std::find_if(session.labels().begin(), session.labels().end(),
                                      [&](const LabelState& l) { return l.id == id; });
            if (label == session.labels().end())
                throw Error("label " + a[0] + ": not in the label map");
            LabelState state = *label;
            const std::string& what = a[1];
            if (what == "shown" || what == "hidden")
                state.shown = what == "shown";
            else if (what == "tagged" || what == "untagged")
                state.tagged = what == "tagged";
            else if (what == "kept" || what == "clipped")
                state.keptInCut = what == "kept";
            else
                throw Error(
                    "label: expected shown, hidden, tagged, untagged, kept or clipped, got " +
                    what);
            session.setLabel(state);
        } else if (verb == "crosshair")
            session.crosshairWorld = vec(a[0]);
        else if (verb == "screenshot") {
            const int multiplier = a.size() > 1 ? int(number(script, step, a[1])) : 1;
            session.waitIdle();
            session.saveScreenshot(a[0], viewer.viewSize, multiplier);
            std::printf("%s\n", a[0].c_str());
        } else if (verb == "window-screenshot") {
            viewer.panel.windowScreenshot = a[0];
            return 1; // taken after the next frame is drawn
        } else if (verb == "save-preset") {
            checkOutputPath(a[0], {".json"}, "save-preset");
            session.savePreset(a[0]);
        } else if (verb == "drop") {
            std::vector<const char*> paths;
            for (const std::string& path : a) paths.push_back(path.c_str());
            onDrop(viewer.window, int(paths.size()), paths.data());
        } else if (verb == "open-series") {
            session.openSeries(int(number(script, step, a[0])));
        } else if (verb == "panel-state") {
            checkOutputPath(a[0], {".json"}, "panel-state");
            session.waitIdle();
            writeJsonFile(a[0], dataPanelState(session));
        } else if (verb == "hold-worker") {
            session.holdWorker(onOff(script, step, a[0]));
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
    std::fprintf(stderr, "volclip: viewer on %s\n", context.description().c_str());
    ViewerSession session(options.spec, std::move(scene));

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr; // nothing written to the user's folder unasked
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(context.window(), true);
    ImGui_ImplOpenGL3_Init("#version 450");

    Viewer viewer(session, options, context.window());
    // ImGui's GLFW backend keeps its state elsewhere: the window's user pointer is free.
    glfwSetWindowUserPointer(context.window(), &viewer);
    glfwSetDropCallback(context.window(), onDrop);
    if (!options.openAtStart.empty()) session.open(options.openAtStart);
    int frames = 0;
    std::size_t nextStep = 0;
    int waitFrames = 0;
    int status = 0;
    try {
        while (!context.shouldClose() && !viewer.quit) {
            const bool animate =
                session.busy() || viewer.interacting || script || options.maxFrames > 0;
            if (animate)
                glfwPollEvents();
            else
                glfwWaitEventsTimeout(0.25);
            session.poll();

            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();
            const glm::ivec2 framebuffer = context.framebufferSize();
            const float width = float(framebuffer.x), height = float(framebuffer.y);
            const float slice =
                std::min(height / 3.0f, std::max(120.0f, (width - kPanelWidth) * 0.3f));
            drawPanels(session, viewer.panel, ImVec2(0, 0), ImVec2(kPanelWidth, height),
                       viewer.viewSize);
            draw3DView(viewer, ImVec2(kPanelWidth, 0),
                       ImVec2(std::max(width - kPanelWidth - slice, 1.0f), height));
            for (int i = 0; i < 3; ++i)
                drawSliceView(viewer, viewer.slices[std::size_t(i)],
                              ImVec2(width - slice, slice * float(i)), ImVec2(slice, slice));
            handleKeys(viewer);
            if (viewer.panel.screenshotRequested) {
                viewer.panel.screenshotRequested = false;
                saveScreenshot(viewer);
            }
            ImGui::Render();
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            glViewport(0, 0, framebuffer.x, framebuffer.y);
            glClearColor(0.08f, 0.08f, 0.09f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            if (!viewer.panel.windowScreenshot.empty()) {
                saveWindowScreenshot(framebuffer, viewer.panel.windowScreenshot);
                std::printf("%s\n", viewer.panel.windowScreenshot.c_str());
                viewer.panel.windowScreenshot.clear();
            }
            context.swapBuffers();
            ++frames;
            if (options.maxFrames > 0 && frames >= options.maxFrames) break;
            if (script && --waitFrames <= 0) {
                if (nextStep == script->steps.size()) break;
                waitFrames = runStep(viewer, *script, script->steps[nextStep++]);
            }
        }
        session.waitIdle();
        if (options.screenshotOnExit) {
            session.saveScreenshot(*options.screenshotOnExit, session.scene().settings.size, 1);
            std::printf("%s\n", options.screenshotOnExit->string().c_str());
        }
        if (options.presetOnExit) session.savePreset(*options.presetOnExit);
    } catch (...) {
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
