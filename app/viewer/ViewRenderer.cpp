#include "ViewRenderer.h"

#include "volclip/gl/Debug.h"
#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/render/RayCaster.h"

#include <GLFW/glfw3.h>
#include <epoxy/gl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <utility>

namespace volclip::app {

// FrameRenderer -----------------------------------------------------------------------------------

FrameRenderer::FrameRenderer() = default;
FrameRenderer::~FrameRenderer() = default;

void FrameRenderer::prepare(const ViewFrameRequest& request)
{
    VOLCLIP_CHECK(request.scene && request.scene->volume);
    // Versions come from one increasing counter: a part is uploaded when the request's is newer
    // than what was uploaded, never again for an older request waiting behind an upload job.
    if (!rayCaster_ || request.sceneVersion > scene_) {
        // Everything that can fail first: a ray caster the GPU refuses leaves the old one.
        auto next = std::make_unique<render::RayCaster>(*request.scene->volume);
        next->setTransferFunction(request.tf);
        next->setClipSet(request.clips);
        next->setTagSet(request.tags);
        next->setFade(request.scene->fade);
        next->setOverlays(request.overlays);
        rayCaster_ = std::move(next);
        for (const std::string& warning : rayCaster_->warnings()) warnings_.push_back(warning);
        scene_ = request.sceneVersion;
        tf_ = request.tfVersion;
        clip_ = request.clipVersion;
        tags_ = request.tagVersion;
        overlays_ = request.overlayVersion;
        clipObjects_ = request.clips.objects.size();
        clipPlanes_ = request.clips.planes.size();
    }
    if (request.tfVersion > tf_) {
        rayCaster_->setTransferFunction(request.tf);
        tf_ = request.tfVersion;
    }
    if (request.clipVersion > clip_) {
        rayCaster_->setClipSet(request.clips);
        clip_ = request.clipVersion;
        clipObjects_ = request.clips.objects.size();
        clipPlanes_ = request.clips.planes.size();
    }
    if (request.tagVersion > tags_) {
        rayCaster_->setTagSet(request.tags);
        tags_ = request.tagVersion;
    }
    if (request.overlayVersion > overlays_) {
        // A change of look alone (threshold, maps, opacity) keeps the overlays' textures.
        rayCaster_->setOverlays(request.overlays);
        overlays_ = request.overlayVersion;
    }
    // What costs no upload, every frame.
    rayCaster_->setClipEnabled(request.clipEnabled);
    if (clipObjects_ == request.clips.objects.size()) {
        rayCaster_->setClipAppearance(request.clips.mode, request.clips.overlayOpacity,
                                      request.clips.overlayWireframe);
        for (std::size_t i = 0; i < clipObjects_; ++i)
            rayCaster_->setClipTransform(i, request.clips.objects[i].worldFromObject);
    }
    if (clipPlanes_ == request.clips.planes.size()) rayCaster_->setClipPlanes(request.clips.planes);
}

bool FrameRenderer::draw(const ViewFrameRequest& request, const render::DrawInBands& bands)
{
    prepare(request);
    const glm::ivec2 size = request.settings.size;
    return rayCaster_->draw(request.camera, request.settings, {0, 0, size.x, size.y}, bands);
}

io::Image FrameRenderer::image(const ViewFrameRequest& request)
{
    prepare(request);
    return rayCaster_->render(request.camera, request.settings);
}

std::vector<std::string> FrameRenderer::takeWarnings()
{
    return std::exchange(warnings_, {});
}

glm::ivec2 dragRenderSize(glm::ivec2 viewSize, double msPerPixel, double targetMs)
{
    const double pixels = double(viewSize.x) * double(viewSize.y);
    double factor = 0.5;
    if (msPerPixel > 0.0 && pixels > 0.0)
        factor = std::clamp(std::sqrt(targetMs / (msPerPixel * pixels)), 0.125, 0.5);
    return glm::max(glm::ivec2(glm::floor(glm::dvec2(viewSize) * factor)),
                    glm::min(viewSize, glm::ivec2(16)));
}

// ViewRenderer ------------------------------------------------------------------------------------

GLFWwindow* createHiddenContextWindow(GLFWwindow* share, const std::string& what)
{
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, gl::debugContextsWanted() ? GLFW_TRUE : GLFW_FALSE);
    GLFWwindow* window = glfwCreateWindow(16, 16, what.c_str(), nullptr, share);
    glfwWindowHint(GLFW_VISIBLE, GLFW_TRUE);
    if (!window) {
        const char* description = nullptr;
        glfwGetError(&description);
        throw Error("cannot make the " + what +
                    "'s OpenGL context: " + (description ? description : "unknown GLFW error"));
    }
    return window;
}

ViewRenderer::ViewRenderer(GLFWwindow* window)
{
    window_ = createHiddenContextWindow(window, "3D view");
    // The interface's context stays current here; the hidden one becomes current there.
    thread_ = std::thread([this] { run(); });
}

ViewRenderer::~ViewRenderer()
{
    {
        const std::lock_guard lock(mutex_);
        stop_ = true;
    }
    wake_.notify_all();
    if (thread_.joinable()) thread_.join();
    glfwDestroyWindow(window_);
}

void ViewRenderer::request(ViewFrameRequest request)
{
    {
        const std::lock_guard lock(mutex_);
        pending_ = std::move(request);
    }
    wake_.notify_all();
}

bool ViewRenderer::busy() const
{
    const std::lock_guard lock(mutex_);
    return pending_.has_value() || rendering_;
}

std::string ViewRenderer::error() const
{
    const std::lock_guard lock(mutex_);
    return error_;
}

bool ViewRenderer::takeAbandoned()
{
    const std::lock_guard lock(mutex_);
    return std::exchange(abandoned_, false);
}

std::vector<std::string> ViewRenderer::takeWarnings()
{
    const std::lock_guard lock(mutex_);
    return std::exchange(warnings_, {});
}

void ViewRenderer::onFrameFinished(std::function<void()> callback)
{
    const std::lock_guard lock(mutex_);
    onFinished_ = std::move(callback);
}

bool ViewRenderer::takeNewest()
{
    GLsync rendered = nullptr;
    {
        const std::lock_guard lock(mutex_);
        int ready = -1;
        for (int i = 0; i < int(slots_.size()); ++i)
            if (slots_[std::size_t(i)].state == Slot::State::Ready) ready = i;
        if (ready < 0) return false;
        if (shownSlot_ >= 0) {
            // The interface's draws of the old picture so far are what the renderer must wait
            // for before it renders into that texture again.
            Slot& old = slots_[std::size_t(shownSlot_)];
            old.released = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
            glFlush();
            old.state = Slot::State::Free;
        }
        Slot& slot = slots_[std::size_t(ready)];
        slot.state = Slot::State::Shown;
        rendered = std::exchange(slot.rendered, nullptr);
        shown_ = slot.frame;
        shownSlot_ = ready;
    }
    if (rendered) {
        glWaitSync(rendered, 0, GL_TIMEOUT_IGNORED);
        glDeleteSync(rendered);
    }
    return true;
}

void ViewRenderer::upload(const ViewFrameRequest& request)
{
    runJob([&request](FrameRenderer& renderer) {
        renderer.prepare(request);
        return io::Image();
    });
}

io::Image ViewRenderer::renderImage(const ViewFrameRequest& request)
{
    return runJob([&request](FrameRenderer& renderer) { return renderer.image(request); });
}

io::Image ViewRenderer::runJob(const std::function<io::Image(FrameRenderer&)>& run)
{
    std::unique_lock lock(mutex_);
    // One job at a time; the interface thread is the only caller.
    job_ = run;
    jobImage_.reset();
    jobError_ = nullptr;
    wake_.notify_all();
    done_.wait(lock, [&] { return !job_ && (jobImage_ || jobError_); });
    if (jobError_) std::rethrow_exception(std::exchange(jobError_, nullptr));
    io::Image image = std::move(*jobImage_);
    jobImage_.reset();
    return image;
}

bool ViewRenderer::superseded() const
{
    const std::lock_guard lock(mutex_);
    // A job (an upload, a screenshot) comes first too: the frame is asked for again after it.
    return pending_.has_value() || stop_ || job_;
}

bool ViewRenderer::renderInto(Slot& slot, const ViewFrameRequest& request)
{
    const glm::ivec2 size = glm::max(request.settings.size, glm::ivec2(1));
    // A picture of any size up to the texture's is rendered into its corner: the textures grow
    // with the view, and drag frames of changing sizes allocate nothing.
    if (glm::any(glm::greaterThan(size, slot.textureSize))) {
        const glm::ivec2 textureSize = glm::max(size, slot.textureSize);
        glDeleteFramebuffers(1, &slot.framebuffer);
        glDeleteTextures(1, &slot.texture);
        slot.framebuffer = slot.texture = 0;
        slot.textureSize = glm::ivec2(0);
        glCreateTextures(GL_TEXTURE_2D, 1, &slot.texture);
        glTextureStorage2D(slot.texture, 1, GL_RGBA8, textureSize.x, textureSize.y);
        // Shown scaled up while dragging: linear filtering.
        glTextureParameteri(slot.texture, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(slot.texture, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(slot.texture, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(slot.texture, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        gl::throwOnGlError("allocating the 3D view's picture");
        glCreateFramebuffers(1, &slot.framebuffer);
        glNamedFramebufferTexture(slot.framebuffer, GL_COLOR_ATTACHMENT0, slot.texture, 0);
        gl::throwIfIncomplete(slot.framebuffer, "the 3D view's framebuffer");
        slot.textureSize = textureSize;
    }
    slot.size = size;
    glBindFramebuffer(GL_FRAMEBUFFER, slot.framebuffer);
    ViewFrameRequest sized = request;
    sized.settings.size = size;
    // A frame in bands of about kBandMs each, each finished before the next is given to the
    // GL, so that the interface's frames run between them (for llvmpipe, whose rasterizer
    // threads the interface's context waits behind; on a GPU a band is a few more draw calls).
    // 12 ms rather than 8: fewer bands cost a full frame less (each band repeats the ray
    // caster's passes), and the interface frames stay under 40 ms (docs/performance.md).
    // The first band's rows come from the last frame's cost per pixel, each next one's from
    // the costlier of the band before it and that average (the middle of a head costs more
    // than its edges: a band of cheap background rows must not hand the next one the whole
    // head), and a band has at most twice the rows of the one before. A newer request takes a
    // full frame's place at its next band; a drag frame is always finished, so that each one
    // shows the drag's progress.
    constexpr double kBandMs = 12.0;
    const double msPerPixel = request.interacting ? dragMsPerPixel_ : msPerPixel_;
    const double averageMsPerRow = msPerPixel * double(size.x); // 0 when unmeasured
    render::DrawInBands bands;
    // Unmeasured (the first frame, with its programs to build): bands of 8 rows.
    bands.firstRows = msPerPixel > 0.0 ? std::max(int(kBandMs / averageMsPerRow), 4) : 8;
    const bool interacting = request.interacting;
    auto bandStart = std::chrono::steady_clock::now();
    int bandStartRow = 0;
    int bandRows = bands.firstRows;
    bands.afterBand = [&, interacting](int rowsDone, int) {
        glFinish();
        const auto now = std::chrono::steady_clock::now();
        const double ms = std::chrono::duration<double, std::milli>(now - bandStart).count();
        const double msPerRow = ms / double(std::max(rowsDone - bandStartRow, 1));
        bandStart = now;
        bandStartRow = rowsDone;
        if (!interacting && superseded()) return 0;
        const double perRow = std::max({msPerRow, averageMsPerRow, 1e-3});
        bandRows = std::min(std::max(int(kBandMs / perRow), 4), 2 * bandRows);
        return bandRows;
    };
    const auto start = std::chrono::steady_clock::now();
    const bool completed = renderer_->draw(sized, bands);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    gl::throwOnGlError("rendering the 3D view");
    if (!completed) return false;
    slot.rendered = glFenceSync(GL_SYNC_GPU_COMMANDS_COMPLETE, 0);
    // The render thread has nothing else to do: waiting here gives the frame's time, and the
    // interface's own wait on the fence costs nothing.
    glClientWaitSync(slot.rendered, GL_SYNC_FLUSH_COMMANDS_BIT, GLuint64(60) * 1000000000u);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    (request.interacting ? dragMsPerPixel_ : msPerPixel_) = ms / (double(size.x) * double(size.y));
    return true;
}

void ViewRenderer::run()
{
    glfwMakeContextCurrent(window_);
    if (gl::debugContextsWanted()) gl::installDebugCallback();
    {
        FrameRenderer renderer;
        renderer_ = &renderer;
        std::unique_lock lock(mutex_);
        for (;;) {
            wake_.wait(lock, [&] { return stop_ || pending_ || job_; });
            if (stop_) break;
            if (job_) {
                const auto job = std::move(job_);
                lock.unlock();
                std::optional<io::Image> image;
                std::exception_ptr error;
                try {
                    image = job(renderer);
                } catch (...) {
                    error = std::current_exception();
                }
                std::vector<std::string> warnings = renderer.takeWarnings();
                lock.lock();
                job_ = nullptr;
                jobImage_ = std::move(image);
                jobError_ = error;
                warnings_.insert(warnings_.end(), warnings.begin(), warnings.end());
                done_.notify_all();
                continue;
            }
            ViewFrameRequest request = std::move(*pending_);
            pending_.reset();
            rendering_ = true;
            // Three pictures: the one shown, the newest ready one and this one.
            int free = 0;
            while (slots_[std::size_t(free)].state != Slot::State::Free) ++free;
            Slot& slot = slots_[std::size_t(free)];
            slot.state = Slot::State::Rendering;
            const GLsync released = std::exchange(slot.released, nullptr);
            lock.unlock();

            const auto start = std::chrono::steady_clock::now();
            std::string failure;
            bool completed = false;
            if (released) {
                glWaitSync(released, 0, GL_TIMEOUT_IGNORED);
                glDeleteSync(released);
            }
            try {
                completed = renderInto(slot, request);
            } catch (const std::exception& e) {
                failure = oneLine(e.what());
            }
            const double ms =
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                    .count();
            std::vector<std::string> warnings = renderer.takeWarnings();

            lock.lock();
            warnings_.insert(warnings_.end(), warnings.begin(), warnings.end());
            if (failure.empty() && !completed) {
                // Superseded half-way: the newer request renders next. Stopped by a job (an
                // upload of a new scene), the interface asks again for what it shows then.
                if (slot.rendered) glDeleteSync(std::exchange(slot.rendered, nullptr));
                slot.state = Slot::State::Free;
                if (!pending_) abandoned_ = true;
            } else if (failure.empty()) {
                // A ready picture not yet shown is superseded: nothing drew it.
                for (Slot& other : slots_)
                    if (&other != &slot && other.state == Slot::State::Ready) {
                        if (other.rendered) glDeleteSync(std::exchange(other.rendered, nullptr));
                        other.state = Slot::State::Free;
                    }
                slot.state = Slot::State::Ready;
                slot.frame = {slot.texture, slot.size,           slot.textureSize,
                              ms,           request.interacting, request.stateVersion,
                              ++frames_};
                error_.clear();
            } else {
                if (slot.rendered) glDeleteSync(std::exchange(slot.rendered, nullptr));
                slot.state = Slot::State::Free;
                error_ = failure;
            }
            rendering_ = false;
            done_.notify_all();
            const std::function<void()> callback = onFinished_;
            lock.unlock();
            if (callback) callback();
            lock.lock();
        }
        // The GL objects go with the context they were made in.
        lock.unlock();
        for (Slot& slot : slots_) {
            if (slot.rendered) glDeleteSync(slot.rendered);
            if (slot.released) glDeleteSync(slot.released);
            glDeleteFramebuffers(1, &slot.framebuffer);
            glDeleteTextures(1, &slot.texture);
            slot = Slot{};
        }
        renderer_ = nullptr;
    }
    glfwMakeContextCurrent(nullptr);
}

} // namespace volclip::app
