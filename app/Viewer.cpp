#include "Viewer.h"
#include "OutputFiles.h"
#include "Preset.h"

#include "volclip/gl/Context.h"
#include "volclip/io/Error.h"
#include "volclip/render/RayCaster.h"

#include <GLFW/glfw3.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace volclip::app {

namespace {

struct ViewerState {
    render::OrbitCamera camera;
    render::OrbitCamera home;
    bool leftDown = false;
    bool rightDown = false;
    glm::dvec2 lastCursor{0.0};
    bool dirty = true;
    bool interacting = false;
    bool screenshotRequested = false;
    bool presetRequested = false;
};

ViewerState& stateOf(GLFWwindow* window)
{
    return *static_cast<ViewerState*>(glfwGetWindowUserPointer(window));
}

void installCallbacks(GLFWwindow* window)
{
    glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
        ViewerState& state = stateOf(w);
        const bool down = action == GLFW_PRESS;
        if (button == GLFW_MOUSE_BUTTON_LEFT) state.leftDown = down;
        if (button == GLFW_MOUSE_BUTTON_RIGHT) state.rightDown = down;
        glfwGetCursorPos(w, &state.lastCursor.x, &state.lastCursor.y);
        state.interacting = state.leftDown || state.rightDown;
        state.dirty = true;
    });
    glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) {
        ViewerState& state = stateOf(w);
        const glm::dvec2 delta = glm::dvec2(x, y) - state.lastCursor;
        state.lastCursor = {x, y};
        if (state.leftDown) {
            // Half a degree per pixel, as a trackball camera feels in VTK and Slicer.
            state.camera.azimuthDeg -= 0.5 * delta.x;
            state.camera.elevationDeg =
                glm::clamp(state.camera.elevationDeg + 0.5 * delta.y, -89.0, 89.0);
            state.dirty = true;
        } else if (state.rightDown) {
            state.camera.zoom = glm::clamp(state.camera.zoom * std::exp(-0.005 * delta.y), 0.1, 20.0);
            state.dirty = true;
        }
    });
    glfwSetScrollCallback(window, [](GLFWwindow* w, double, double yOffset) {
        ViewerState& state = stateOf(w);
        state.camera.zoom = glm::clamp(state.camera.zoom * std::pow(1.1, yOffset), 0.1, 20.0);
        state.dirty = true;
    });
    glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int) {
        if (action != GLFW_PRESS) return;
        ViewerState& state = stateOf(w);
        if (key == GLFW_KEY_ESCAPE || key == GLFW_KEY_Q) glfwSetWindowShouldClose(w, GLFW_TRUE);
        if (key == GLFW_KEY_R) {
            state.camera = state.home;
            state.dirty = true;
        }
        if (key == GLFW_KEY_S) state.screenshotRequested = true;
        if (key == GLFW_KEY_P) state.presetRequested = true;
    });
    glfwSetFramebufferSizeCallback(window, [](GLFWwindow* w, int, int) { stateOf(w).dirty = true; });
}

std::filesystem::path nextFreePath(const std::string& stem, const std::string& extension)
{
    for (int n = 1;; ++n) {
        std::filesystem::path path = stem + std::to_string(n) + extension;
        if (!std::filesystem::exists(path)) return path;
    }
}

void savePreset(SceneOptions options, const render::OrbitCamera& camera,
                const std::filesystem::path& path)
{
    // Dragging turns the azimuth without bound: saved in (-180, 180].
    options.azimuthDeg = 180.0 - std::fmod(180.0 - camera.azimuthDeg, 360.0);
    if (options.azimuthDeg <= -180.0) options.azimuthDeg += 360.0;
    if (options.azimuthDeg > 180.0) options.azimuthDeg -= 360.0;
    options.elevationDeg = camera.elevationDeg;
    options.zoom = camera.zoom;
    writeJsonFile(path, presetFromOptions(options, path));
    std::printf("%s\n", path.string().c_str());
    std::fflush(stdout);
}

} // namespace

int runViewer(Scene scene, const ViewerOptions& options)
{
    gl::WindowContext context(scene.settings.size, "volclip — " + scene.volumeName);
    std::fprintf(stderr, "volclip: viewer on %s\n", context.description().c_str());
    render::RayCaster rayCaster(scene.volume);
    uploadScene(rayCaster, scene);

    ViewerState state;
    state.camera = scene.camera;
    state.home = scene.camera;
    glfwSetWindowUserPointer(context.window(), &state);
    installCallbacks(context.window());

    int frames = 0;
    while (!context.shouldClose()) {
        // Redraw only when something changed: a still volume costs nothing.
        if (state.dirty || state.screenshotRequested) {
            render::RenderSettings settings = scene.settings;
            settings.size = context.framebufferSize();
            if (state.interacting) settings.stepVoxels *= 2.0f;
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            const auto start = std::chrono::steady_clock::now();
            rayCaster.draw(state.camera, settings, {0, 0, settings.size.x, settings.size.y});
            context.swapBuffers();
            const double ms = std::chrono::duration<double, std::milli>(
                                  std::chrono::steady_clock::now() - start)
                                  .count();
            glfwSetWindowTitle(context.window(), ("volclip — " + scene.volumeName + " — " +
                                                  std::to_string(int(ms)) + " ms")
                                                     .c_str());
            state.dirty = false;
            ++frames;
            if (state.screenshotRequested) {
                settings.stepVoxels = scene.settings.stepVoxels;
                const auto path = nextFreePath("volclip-screenshot-", ".png");
                io::writePng(rayCaster.render(state.camera, settings), path);
                std::printf("%s\n", path.string().c_str());
                std::fflush(stdout);
                state.screenshotRequested = false;
            }
        }
        if (state.presetRequested) {
            state.presetRequested = false;
            try {
                if (options.sceneOptions)
                    savePreset(*options.sceneOptions, state.camera,
                               nextFreePath("volclip-preset-", ".json"));
            } catch (const Error& e) { // the viewer goes on
                std::fprintf(stderr, "volclip: warning: %s\n", e.what());
            }
        }
        if (options.maxFrames > 0 && frames >= options.maxFrames) break;
        if (options.maxFrames > 0)
            glfwPollEvents();
        else
            glfwWaitEvents();
        if (state.interacting == false && options.maxFrames > 0) state.dirty = true;
    }
    if (options.screenshotOnExit) {
        render::RenderSettings settings = scene.settings;
        settings.size = context.framebufferSize();
        io::writePng(rayCaster.render(state.camera, settings), *options.screenshotOnExit);
        std::printf("%s\n", options.screenshotOnExit->string().c_str());
    }
    if (options.presetOnExit && options.sceneOptions)
        savePreset(*options.sceneOptions, state.camera, *options.presetOnExit);
    return 0;
}

} // namespace volclip::app
