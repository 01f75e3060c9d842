#pragma once

#include "Timing.h"

#include "volclip/scene/Scene.h"

#include <atomic>
#include <condition_variable>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace volclip::app {

class ViewerSession;

/// The viewer's worker: one build at a time on a thread of its own, with the newest request of
/// each kind ("scene", "clip", "tags") waiting behind it. What a build returns is applied on
/// the main thread by whoever takes it (ViewerSession::poll). Main thread only, but for the
/// builds themselves.
class BuildWorker {
public:
    using Apply = std::function<void(ViewerSession&)>;
    struct Work {
        std::string label;
        // On the worker, reporting to the progress it is given; what it returns is applied on
        // the main thread. A build cancelled through that progress applies and rolls back
        // nothing.
        using Run = std::function<Apply(const scene::Progress&)>;
        Run run;
        /// When set, makes `run` as the work starts (main thread): from the session as it is
        /// then, not as it was when the work was asked for.
        std::function<Run()> prepare;
        Apply rollback;       // on the main thread when `run` fails: the spec back
        int sceneVersion = 0; // the scene it was asked for; results for another are dropped
        bool opens = false;   // opening data: a failure is openError(), not lastError()
    };
    /// A work that has ended: what to apply (or the error, or that it was cancelled), and what
    /// it was asked with.
    struct Finished {
        Apply apply;
        std::string error;
        bool cancelled = false;
        Apply rollback;
        bool opens = false;
        int sceneVersion = 0;
    };

    BuildWorker() = default;
    /// Lets a held worker go, and waits for the running build.
    ~BuildWorker();
    BuildWorker(const BuildWorker&) = delete;
    BuildWorker& operator=(const BuildWorker&) = delete;

    /// Queue `work` as the newest of `kind`, replacing one waiting, and start it when nothing
    /// runs. A newer scene (a preset, opened data), or newer clip geometry, stops the build of
    /// its kind that is running (at its next stage): nothing of that build is applied. A build
    /// of another kind runs on.
    void submit(const std::string& kind, Work work);
    /// Start the next work, a scene's first, when none runs.
    void startNext();
    /// The running work, once it has ended (nullopt before, or when none runs). Taking it
    /// starts nothing: the caller applies it, then calls startNext().
    std::optional<Finished> takeFinished();
    /// Drop the works waiting (they are about a scene since replaced).
    void dropWaiting() { pending_.clear(); }
    /// A work of `kind` runs or waits.
    bool active(const std::string& kind) const;
    bool busy() const { return running_.valid() || !pending_.empty(); }
    bool running() const { return running_.valid(); }
    /// Block until the running build ends (none: at once).
    void waitRunning() const;
    std::string label() const { return runningLabel_; }
    double seconds() const;
    /// How far the running build is (0..1) and its stage, as the scene builder reports them;
    /// a negative fraction when it reports none.
    double fraction() const;
    std::string stage() const;
    /// While held, the worker starts no work it has taken; releasing lets it go on.
    void hold(bool held);
    bool held() const { return gate_->held; }

private:
    struct Result {
        Apply apply;
        std::string error;
        bool cancelled = false;
    };
    /// hold()'s gate, shared with the worker thread.
    struct Gate {
        std::mutex mutex;
        std::condition_variable changed;
        bool held = false;
    };
    /// What the running build last reported, written by the worker, read by the main thread.
    struct BuildProgress {
        std::atomic<double> fraction{-1.0};
        std::atomic<bool> cancel{false};
        mutable std::mutex mutex;
        std::string stage;
    };

    std::future<Result> running_;
    std::shared_ptr<BuildProgress> runningProgress_;
    std::string runningKind_;
    std::string runningLabel_;
    Apply runningRollback_;
    bool runningOpens_ = false;
    int runningSceneVersion_ = 0;
    Clock::time_point runningSince_;
    std::map<std::string, Work> pending_; // by kind: the newest request of each kind
    std::shared_ptr<Gate> gate_ = std::make_shared<Gate>();
};

} // namespace volclip::app
