#pragma once

#include "volclip/scene/Scene.h"
#include "volclip/scene/SceneSpec.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

/// Movies of a scene (SceneSpec::movie): how many frames, and the scene of each. Frame k is the
/// scene `volclip render` renders for movieFrameSpec(spec, k); the motions combine:
/// - a turntable of D degrees turns the camera by k * D / N at frame k of N;
/// - a plane sweep adds a clip plane moved along its normal from its start to its end, and a
///   clip sweep moves the clip objects by a vector, both reaching their end at the last frame;
/// - fading in the tags raises their opacity from 0 at the first frame to theirs at the last;
/// - keyframes give camera, clip transform and tag opacity values at times; frame k is at time
///   k / fps. Each value follows the keyframes that give it (linear or Catmull-Rom), angles the
///   shorter way round, and holds before the first and after the last of them.
namespace volclip::scene {

/// Every check of a movie spec, each naming its field as presets spell it (`movie.fps`,
/// `movie.keyframes[2].t`): duration 0 < d <= 3600 s, fps 1..240, at most 100 000 frames, a
/// turntable within +-3600 degrees, a sweep plane with a normal and a range that is not empty,
/// finite values everywhere, keyframe times from 0 and increasing, a keyframe's elevation
/// -90..90, zoom and scale above 0, tag opacity 0..1. `tagsEnabled`: fading in the tags or a
/// keyframe's tag opacity needs tags.
void validateMovie(const MovieSpec& movie, bool tagsEnabled);

/// The movie's length in seconds: its duration, else 6 s, or with keyframes up to and with the
/// first frame at or after the last keyframe's time (so that the last frame shows the last
/// keyframe).
double movieDuration(const MovieSpec& movie);
/// round(duration * fps), at least 1.
int movieFrameCount(const MovieSpec& movie);
/// The turntable's degrees: the spec's, or 360 when it asks for no motion at all.
double turntableDegrees(const MovieSpec& movie);

/// What changes from frame to frame: the camera, the clip look (transform and planes) and a
/// factor on the tags' opacity.
struct MovieFrame {
    CameraSpec camera;
    ClipLookSpec clip;
    double tagOpacity = 1.0;
};

/// Frame `k` (0 <= k < movieFrameCount) of the movie of `spec` (spec.movie).
MovieFrame movieFrame(const SceneSpec& spec, int k);

/// The whole spec of frame `k`: `spec` with the frame's camera, clip look and tag opacity (every
/// tag's opacity times the factor), and no movie. `volclip render` of it makes frame k.
SceneSpec movieFrameSpec(const SceneSpec& spec, int k);

/// What a movie builds once and renders every frame from (applyMovieFrame): frame 0's spec with
/// the tags at their own opacity. Its clip planes are frame 0's, so a sweep's plane is there.
SceneSpec movieBuildSpec(const SceneSpec& spec);

/// Lay `frame` over `scene`, which was built from movieBuildSpec(spec) and is the movie's first
/// scene: its camera, clip transform and planes, and its tags' opacity (from `built`'s). What
/// movieFrameSpec's build would make, without building.
void applyMovieFrame(const MovieFrame& frame, const Scene& built, Scene& scene);

/// Keyframes as a keyframes file holds them: a list `[{"t": 0, "camera": {...}, "clip":
/// {...}, "tag_opacity": 1}, ...]`, or `{"interpolation": "linear", "keyframes": [...]}`.
struct KeyframeList {
    std::vector<KeyframeSpec> keyframes;
    std::optional<Interpolation> interpolation;
};
/// Read a keyframes file; Error "FILE: keyframes[2].camera.zoom: problem" for bad content, and
/// the checks of validateMovie on them (naming the file and the keyframe).
KeyframeList readKeyframes(const std::filesystem::path& file);
/// The same from JSON text; `name` stands for the file in messages.
KeyframeList parseKeyframes(const std::string& text, const std::string& name);

} // namespace volclip::scene
