#include "MovieExport.h"

#include "volclip/core/Error.h"
#include "volclip/gl/Debug.h"
#include "volclip/movie/MovieFrames.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/SceneGpu.h"

namespace volclip::app {

MovieExport::~MovieExport()
{
    cancel();
    wait();
    takeOutcome();
}

void MovieExport::start(std::unique_ptr<gl::Context> context, scene::SceneSpec spec,
                        std::shared_ptr<const scene::Scene> scene, std::filesystem::path output,
                        Decorate decorate)
{
    if (running()) throw Error("a movie is being written (" + output_.string() + ")");
    takeOutcome();
    context_ = std::move(context);
    output_ = std::move(output);
    ended_ = false;
    taken_ = false;
    cancel_ = false;
    done_ = 0;
    frames_ = scene::movieFrameCount(spec.movie);
    thread_ = std::thread(
        [this, spec = std::move(spec), scene = std::move(scene), decorate = std::move(decorate)] {
            std::string outcome;
            try {
                context_->makeCurrent();
                if (gl::debugContextsWanted()) gl::installDebugCallback();
                {
                    render::RayCaster rayCaster(*scene->volume);
                    scene::uploadScene(rayCaster, *scene);
                    movie::MovieFrames frames(spec, *scene, rayCaster);
                    movie::MovieOptions options;
                    options.decorate = decorate;
                    options.progress = [this](const movie::MovieProgress& progress) {
                        done_ = progress.done;
                        return !cancel_;
                    };
                    movie::writeMovie(frames, output_, options);
                }
            } catch (const scene::Cancelled&) {
                outcome = "cancelled";
            } catch (const std::exception& e) {
                outcome = e.what();
            }
            context_->releaseCurrent();
            {
                std::lock_guard lock(mutex_);
                outcome_ = outcome;
            }
            ended_ = true;
        });
}

void MovieExport::wait()
{
    if (thread_.joinable()) thread_.join();
}

std::optional<std::string> MovieExport::takeOutcome()
{
    if (!ended_ || taken_) return std::nullopt;
    if (thread_.joinable()) thread_.join();
    context_.reset();
    taken_ = true;
    std::lock_guard lock(mutex_);
    return outcome_;
}

} // namespace volclip::app
