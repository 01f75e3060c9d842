#include "volclip/movie/MovieFrames.h"

#include "volclip/movie/MovieWriter.h"

#include <chrono>

namespace volclip::movie {

namespace {

double secondsSince(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

} // namespace

MovieFrames::MovieFrames(const scene::SceneSpec& spec, const scene::Scene& scene,
                         render::RayCaster& rayCaster)
    : spec_(spec), built_(scene), rayCaster_(rayCaster), frame_(scene),
      count_(scene::movieFrameCount(spec.movie))
{
}

io::Image MovieFrames::render(int k)
{
    VOLCLIP_CHECK(k >= 0 && k < count_);
    const scene::MovieFrame frame = scene::movieFrame(spec_, k);
    scene::applyMovieFrame(frame, built_, frame_);
    // Only what a frame moves: the clip transform and planes are uniforms, and a tag set of the
    // same tag volume re-bakes its tables alone (TagStage).
    for (std::size_t i = 0; i < frame_.clips.objects.size(); ++i)
        rayCaster_.setClipTransform(i, frame_.clips.objects[i].worldFromObject);
    if (!frame_.clips.planes.empty()) rayCaster_.setClipPlanes(frame_.clips.planes);
    if (!frame_.tags.empty() && frame.tagOpacity != uploadedTagOpacity_) {
        rayCaster_.setTagSet(frame_.tags);
        uploadedTagOpacity_ = frame.tagOpacity;
    }
    return rayCaster_.render(frame_.camera, frame_.settings);
}

MovieTimings writeMovie(MovieFrames& frames, const std::filesystem::path& output,
                        const MovieOptions& options)
{
    const auto start = std::chrono::steady_clock::now();
    MovieTimings timings;
    const render::RenderSettings& settings = frames.frameScene().settings;
    MovieWriter writer(output, frames.fps(), settings.size);
    for (int k = 0; k < frames.count(); ++k) {
        const auto renderStart = std::chrono::steady_clock::now();
        io::Image image = frames.render(k);
        if (options.decorate) options.decorate(image, frames.frameScene());
        timings.renderS += secondsSince(renderStart);
        writer.push(std::move(image));
        ++timings.frames;
        if (options.progress && !options.progress({k + 1, frames.count(), secondsSince(start)}))
            throw scene::Cancelled();
    }
    writer.finish();
    timings.encodeS = writer.encodeSeconds();
    timings.totalS = secondsSince(start);
    return timings;
}

} // namespace volclip::movie
