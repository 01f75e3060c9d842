#pragma once

#include "volclip/io/Image.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/Scene.h"

#include <filesystem>
#include <functional>

namespace volclip::movie {

/// The frames of a movie (scene::SceneSpec::movie), rendered by a ray caster that holds the
/// movie's scene. Each frame moves the camera, the clip transform and planes and the tags'
/// opacity, and uploads nothing else: frame k is the picture `volclip render` makes of
/// scene::movieFrameSpec(spec, k).
class MovieFrames {
public:
    /// `scene` built from scene::movieBuildSpec(spec) and uploaded to `rayCaster`
    /// (scene::uploadScene); both outlive this object. The GL context of the ray caster must be
    /// current for render().
    MovieFrames(const scene::SceneSpec& spec, const scene::Scene& scene,
                render::RayCaster& rayCaster);

    int count() const { return count_; }
    int fps() const { return spec_.movie.fps; }
    /// Frame `k` (0 <= k < count()). The ray caster keeps the frame's clip transform, planes and
    /// tags afterwards.
    io::Image render(int k);
    /// The scene of the last frame rendered (its camera, clip set and tags), for what is drawn
    /// onto a frame.
    const scene::Scene& frameScene() const { return frame_; }

private:
    scene::SceneSpec spec_;
    const scene::Scene& built_;
    render::RayCaster& rayCaster_;
    scene::Scene frame_;
    int count_ = 0;
    double uploadedTagOpacity_ = 1.0;
};

/// How far a movie has come, after each frame.
struct MovieProgress {
    int done = 0;   ///< frames rendered and queued for the encoder
    int frames = 0; ///< of all
    double elapsedS = 0.0;
};

struct MovieOptions {
    /// Drawn onto each frame before it is encoded (annotations, a colour bar), with the frame's
    /// scene.
    std::function<void(io::Image& frame, const scene::Scene& frameScene)> decorate;
    /// Called after each frame; false stops the movie: writeMovie throws scene::Cancelled and
    /// leaves no file.
    std::function<bool(const MovieProgress&)> progress;
};

/// What a movie took.
struct MovieTimings {
    int frames = 0;
    double renderS = 0.0; ///< rendering and decorating, on the calling thread
    double encodeS = 0.0; ///< encoding and writing, on the encoder's thread beside it
    double totalS = 0.0;  ///< from the first frame to the file in place
};

/// Render every frame and write the movie to `output` (MovieWriter: MP4, AVI or a folder of PNG
/// frames, in place only when complete). Error for an output that cannot be written (nothing is
/// left behind), scene::Cancelled when `options.progress` stops it.
MovieTimings writeMovie(MovieFrames& frames, const std::filesystem::path& output,
                        const MovieOptions& options = {});

} // namespace volclip::movie
