#pragma once

#include "volclip/gl/Context.h"
#include "volclip/io/Image.h"
#include "volclip/scene/Scene.h"
#include "volclip/scene/SceneSpec.h"

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>

namespace volclip::app {

/// A movie written on a thread of its own, through the movie library as `volclip movie`
/// writes it, while the viewer goes on: its own GL context (not current anywhere when given,
/// made current on the thread) and its own ray caster, which uploads the scene itself.
class MovieExport {
public:
    using Decorate = std::function<void(io::Image&, const scene::Scene&)>;

    MovieExport() = default;
    /// Stops a running movie (no file is left) and waits for it.
    ~MovieExport();
    MovieExport(const MovieExport&) = delete;
    MovieExport& operator=(const MovieExport&) = delete;

    /// Start writing the movie of `spec` (with its movie) to `output`: `scene` is what
    /// scene::movieBuildSpec(spec) builds. Error when a movie is being written.
    void start(std::unique_ptr<gl::Context> context, scene::SceneSpec spec,
               std::shared_ptr<const scene::Scene> scene, std::filesystem::path output,
               Decorate decorate = {});
    bool running() const { return thread_.joinable() && !ended_ && !taken_; }
    /// Frames done and of all, of the movie running or the last one.
    std::pair<int, int> progress() const { return {done_.load(), frames_.load()}; }
    const std::filesystem::path& output() const { return output_; }
    /// Stop the movie after its frame: nothing is written.
    void cancel() { cancel_ = true; }
    /// Wait for the movie to end.
    void wait();
    /// Once the movie has ended, its outcome (once): "" when written, else why not
    /// ("cancelled", or the error). Joins the thread and frees its context here, on the calling
    /// thread (a GLFW window must go on the main thread).
    std::optional<std::string> takeOutcome();

private:
    std::thread thread_;
    std::unique_ptr<gl::Context> context_;
    std::filesystem::path output_;
    std::atomic<bool> ended_{false};
    bool taken_ = false; ///< the outcome of the last movie was taken
    std::atomic<bool> cancel_{false};
    std::atomic<int> done_{0};
    std::atomic<int> frames_{0};
    std::mutex mutex_;
    std::string outcome_;
};

} // namespace volclip::app
