#pragma once

// The viewer's 3D view, rendered apart from the interface: a thread of its own with a GL context
// of its own (a hidden GLFW window whose context shares the interface's objects), rendering into
// textures the interface draws. The interface asks for frames with snapshots of what a frame
// needs (ViewFrameRequest) and shows the newest finished one; a newer request supersedes one not
// yet started, so at most one frame waits, never a backlog. The picture stays on the GPU from
// render to screen; only screenshots read it back.

#include "volclip/io/Image.h"
#include "volclip/render/Camera.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/RayCaster.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/Tags.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/Scene.h"

#include <glm/glm.hpp>

#include <array>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

struct GLFWwindow;
typedef struct __GLsync* GLsync;

namespace volclip::app {

/// What one 3D frame needs, copied on the interface thread, so that the render thread never reads
/// the session. The parts that cost an upload carry a version: the render thread uploads a part
/// again only when its version changed.
struct ViewFrameRequest {
    /// The built scene. The render thread reads its volume and fade field, which nothing changes
    /// once a scene is built; a new version makes a new ray caster.
    std::shared_ptr<const scene::Scene> scene;
    std::uint64_t sceneVersion = 0;
    render::TransferFunction tf;
    std::uint64_t tfVersion = 0;
    /// Clip geometry (uploaded when clipVersion changes); the transforms, mode and overlay of
    /// its objects apply every frame without an upload.
    render::ClipSet clips;
    std::uint64_t clipVersion = 0;
    render::TagSet tags;
    std::uint64_t tagVersion = 0;
    /// The overlays, their look included: a new version whenever either changes.
    render::OverlaySet overlays;
    std::uint64_t overlayVersion = 0;
    bool clipEnabled = true;
    render::OrbitCamera camera;
    /// Of the picture to render: its size is the render size (smaller than the view while
    /// dragging), its step the sampling (coarser while dragging).
    render::RenderSettings settings;
    /// Whether this is a reduced frame of a drag; the state it shows (the session's version).
    bool interacting = false;
    std::uint64_t stateVersion = 0;
};

/// Brings a ray caster on the current context up to a request: a new ray caster for a new scene,
/// the clip set, tags and transfer function uploaded when their versions change, and the rest
/// set every frame. Used on the render thread, and on a test's or a screenshot's context.
/// Requires the context current at the first prepare() to be current in every call.
class FrameRenderer {
public:
    FrameRenderer();
    ~FrameRenderer();
    FrameRenderer(const FrameRenderer&) = delete;
    FrameRenderer& operator=(const FrameRenderer&) = delete;

    /// Upload what changed. Throws Error or InternalError when an upload fails; what was
    /// uploaded before stays (the last good state renders on).
    void prepare(const ViewFrameRequest& request);
    /// prepare(), then render into the bound draw framebuffer at request.settings.size, in
    /// `bands` (render::DrawInBands); false when the bands' callback left it unfinished.
    bool draw(const ViewFrameRequest& request, const render::DrawInBands& bands = {});
    /// prepare(), then render offscreen and read the picture back.
    io::Image image(const ViewFrameRequest& request);
    /// Warnings of the last ray caster made (a volume the GPU could not hold, downsampled).
    std::vector<std::string> takeWarnings();

private:
    std::unique_ptr<render::RayCaster> rayCaster_;
    std::uint64_t scene_ = 0, tf_ = 0, clip_ = 0, tags_ = 0, overlays_ = 0;
    std::size_t clipObjects_ = 0;
    std::size_t clipPlanes_ = 0;
    std::vector<std::string> warnings_;
};

/// A finished frame as the interface shows it: a texture of the shared context.
struct ViewFrame {
    unsigned texture = 0;      ///< GL texture name (0: none yet)
    glm::ivec2 size{0};        ///< the render size: the picture in the texture's corner
    glm::ivec2 textureSize{0}; ///< of the whole texture
    double renderMs = 0.0;
    bool interacting = false;
    std::uint64_t stateVersion = 0;
    std::uint64_t number = 0; ///< 1, 2, ... in the order frames finished
};

/// How large a drag frame renders: at most a quarter of the view's pixels (half its width and
/// half its height), fewer where the measured cost asks for it, so that a drag frame takes about
/// `targetMs`: the linear factor is sqrt(targetMs / (msPerPixel x view pixels)), clamped to
/// 1/8 .. 1/2, with at least 16 pixels a side. `msPerPixel` is what drag frames cost so far (0:
/// not measured yet, the factor is 1/2).
glm::ivec2 dragRenderSize(glm::ivec2 viewSize, double msPerPixel, double targetMs = 60.0);

/// A hidden GLFW window of an OpenGL 4.5 core context sharing objects with `share`'s (none:
/// sharing nothing), for a thread of its own to make current; not made current here. On the
/// interface thread (GLFW makes windows there). Throws Error naming `what` when none is made.
GLFWwindow* createHiddenContextWindow(GLFWwindow* share, const std::string& what);

/// The render thread. Construct and destroy on the interface thread (GLFW makes windows there),
/// with the interface's context current.
class ViewRenderer {
public:
    /// A hidden window whose context shares `window`'s objects, current on a new thread.
    explicit ViewRenderer(GLFWwindow* window);
    /// Lets a frame in progress finish, ends the thread and its context.
    ~ViewRenderer();
    ViewRenderer(const ViewRenderer&) = delete;
    ViewRenderer& operator=(const ViewRenderer&) = delete;

    /// Ask for a frame; a request not yet started is replaced (at most one waits).
    void request(ViewFrameRequest request);
    /// Interface thread, its context current: the newest finished frame becomes the one shown
    /// (its rendering is waited for on the GPU, not here); true when it changed.
    bool takeNewest();
    const ViewFrame& shown() const { return shown_; }
    /// Whether a requested frame is not finished yet.
    bool busy() const;
    /// The one-line error of the last frame that failed (an upload, a GL error), "" once a frame
    /// succeeds again; the last good picture stays shown meanwhile.
    std::string error() const;
    std::vector<std::string> takeWarnings();
    /// Whether a frame was left unfinished for a job (an upload) with no request after it: the
    /// interface asks again for the frame it needs (once; the flag clears).
    bool takeAbandoned();

    /// Render `request` on the render thread after its current frame and read it back (a
    /// screenshot); throws what the render threw.
    io::Image renderImage(const ViewFrameRequest& request);
    /// Upload what `request` needs on the render thread (at its frame's next band) and wait;
    /// throws what the upload threw, and then the render thread keeps what it had.
    void upload(const ViewFrameRequest& request);
    /// Called on the render thread each time a frame finishes (the interface wakes its event
    /// loop with it: glfwPostEmptyEvent).
    void onFrameFinished(std::function<void()> callback);

private:
    struct Slot {
        unsigned texture = 0;
        unsigned framebuffer = 0; // of the render context
        glm::ivec2 size{0};       // of the picture last rendered into it
        glm::ivec2 textureSize{0};
        GLsync rendered = nullptr; // rendering done (waited for by the interface)
        GLsync released = nullptr; // the interface done drawing it (waited for by the renderer)
        enum class State { Free, Rendering, Ready, Shown } state = State::Free;
        ViewFrame frame;
    };
    void run();
    io::Image runJob(const std::function<io::Image(FrameRenderer&)>& run);
    /// Render into the slot; false when a newer request superseded it before it was done.
    bool renderInto(Slot& slot, const ViewFrameRequest& request);
    /// Whether a request waits that should take the place of a full frame in progress.
    bool superseded() const;

    GLFWwindow* window_ = nullptr;      // the hidden window
    FrameRenderer* renderer_ = nullptr; // the render thread's, while it runs
    std::thread thread_;
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::condition_variable done_;
    bool stop_ = false;
    std::optional<ViewFrameRequest> pending_;
    bool rendering_ = false;
    std::uint64_t requested_ = 0, finished_ = 0; // request counts
    std::function<io::Image(FrameRenderer&)> job_;
    std::optional<io::Image> jobImage_;
    std::exception_ptr jobError_;
    std::array<Slot, 3> slots_;
    std::uint64_t frames_ = 0;
    bool abandoned_ = false;
    std::string error_;
    std::vector<std::string> warnings_;
    std::function<void()> onFinished_;
    // Of the last full and drag frame, for their bands (render thread only).
    double msPerPixel_ = 0.0, dragMsPerPixel_ = 0.0;
    ViewFrame shown_;
    int shownSlot_ = -1;
};

} // namespace volclip::app
