#include "BuildWorker.h"

#include <chrono>

namespace volclip::app {

BuildWorker::~BuildWorker()
{
    // A running build holds no GL objects; it only has to end before what it reads.
    hold(false);
    waitRunning();
}

void BuildWorker::submit(const std::string& kind, Work work)
{
    // Requests waiting behind a new scene stay: the scene, once applied, drops them
    // (dropWaiting); when it fails, they run, so the spec still says what is shown.
    if (runningProgress_ && kind == runningKind_ && (kind == "scene" || kind == "clip"))
        runningProgress_->cancel = true;
    pending_[kind] = std::move(work);
    startNext();
}

void BuildWorker::startNext()
{
    if (running_.valid() || pending_.empty()) return;
    auto next = pending_.find("scene");
    if (next == pending_.end()) next = pending_.begin();
    runningKind_ = next->first;
    Work work = std::move(next->second);
    pending_.erase(next);
    if (work.prepare) work.run = work.prepare();
    runningLabel_ = work.label;
    runningRollback_ = std::move(work.rollback);
    runningOpens_ = work.opens;
    runningSceneVersion_ = work.sceneVersion;
    runningSince_ = Clock::now();
    runningProgress_ = std::make_shared<BuildProgress>();
    running_ =
        std::async(std::launch::async,
                   [run = std::move(work.run), state = runningProgress_, gate = gate_]() -> Result {
                       {
                           std::unique_lock lock(gate->mutex);
                           gate->changed.wait(lock, [&] { return !gate->held; });
                       }
                       scene::Progress progress;
                       progress.cancel = &state->cancel;
                       progress.report = [&state](std::string_view stage, double fraction) {
                           {
                               const std::lock_guard lock(state->mutex);
                               state->stage = stage;
                           }
                           state->fraction = fraction;
                       };
                       try {
                           return {run(progress), ""};
                       } catch (const scene::Cancelled&) {
                           return {nullptr, "", true};
                       } catch (const std::exception& e) {
                           return {nullptr, e.what()};
                       }
                   });
}

std::optional<BuildWorker::Finished> BuildWorker::takeFinished()
{
    if (!running_.valid() ||
        running_.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
        return std::nullopt;
    Result result = running_.get();
    // Asked to stop but done before it looked: superseded all the same (a newer work of its
    // kind waits), so nothing of it is applied.
    if (runningProgress_->cancel.load()) result = {nullptr, "", true};
    Finished finished{std::move(result.apply),     std::move(result.error), result.cancelled,
                      std::move(runningRollback_), runningOpens_,           runningSceneVersion_};
    runningKind_.clear();
    runningLabel_.clear();
    runningRollback_ = nullptr;
    runningProgress_.reset();
    return finished;
}

bool BuildWorker::active(const std::string& kind) const
{
    return runningKind_ == kind || pending_.count(kind) > 0;
}

void BuildWorker::waitRunning() const
{
    if (running_.valid()) running_.wait();
}

double BuildWorker::seconds() const
{
    return running_.valid() ? secondsSince(runningSince_) : 0.0;
}

double BuildWorker::fraction() const
{
    return running_.valid() && runningProgress_ ? runningProgress_->fraction.load() : -1.0;
}

std::string BuildWorker::stage() const
{
    if (!running_.valid() || !runningProgress_) return {};
    const std::lock_guard lock(runningProgress_->mutex);
    return runningProgress_->stage;
}

void BuildWorker::hold(bool held)
{
    {
        const std::lock_guard lock(gate_->mutex);
        gate_->held = held;
    }
    gate_->changed.notify_all();
}

} // namespace volclip::app
