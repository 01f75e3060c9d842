#include "volclip/scene/Movie.h"

#include "JsonText.h"
#include "MovieJson.h"
#include "PresetReader.h"

#include "volclip/core/Error.h"
#include "volclip/scene/Text.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>

namespace volclip::scene {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kDefaultDurationS = 6.0;
constexpr double kMaxDurationS = 3600.0;
constexpr int kMaxFps = 240;
constexpr int kMaxFrames = 100000;
constexpr double kMaxTurntableDeg = 3600.0;
constexpr double kSmallestZoom = 1e-3;

bool finite(const glm::dvec3& v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// `d` as an angle in [-180, 180).
double wrapDegrees(double d)
{
    d = std::fmod(d + 180.0, 360.0);
    if (d < 0.0) d += 360.0;
    return d - 180.0;
}

/// One value over time: the times and values of the keyframes that give it, in time order.
struct Track {
    std::vector<double> times;
    std::vector<double> values;
    bool empty() const { return times.empty(); }
};

/// The track of the value `get` reads from the keyframes that give it. Angles are unwrapped so
/// that each step between keyframes is the shorter way round (at most 180 degrees).
Track trackOf(const std::vector<KeyframeSpec>& keyframes,
              const std::function<std::optional<double>(const KeyframeSpec&)>& get, bool angle)
{
    Track track;
    for (const KeyframeSpec& keyframe : keyframes) {
        const std::optional<double> value = get(keyframe);
        if (!value) continue;
        double v = *value;
        if (angle && !track.values.empty())
            v = track.values.back() + wrapDegrees(v - track.values.back());
        track.times.push_back(keyframe.timeS);
        track.values.push_back(v);
    }
    return track;
}

/// The track's value at `t`: its first value before its first time, its last after its last,
/// between them linear or a cubic Hermite with Catmull-Rom slopes for unevenly spaced times
/// (the slope at a keyframe is the chord between its neighbours, one-sided at the ends), which
/// passes through every keyframe's value.
double valueAt(const Track& track, double t, Interpolation interpolation)
{
    const std::vector<double>& times = track.times;
    const std::vector<double>& values = track.values;
    if (t <= times.front()) return values.front();
    if (t >= times.back()) return values.back();
    const std::size_t i =
        std::size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
    const double h = times[i + 1] - times[i];
    const double s = (t - times[i]) / h;
    if (interpolation == Interpolation::Linear) return values[i] + (values[i + 1] - values[i]) * s;
    const std::size_t last = times.size() - 1;
    const auto slope = [&](std::size_t j) {
        const std::size_t a = j == 0 ? 0 : j - 1;
        const std::size_t b = j == last ? last : j + 1;
        return (values[b] - values[a]) / (times[b] - times[a]);
    };
    const double m0 = slope(i) * h;
    const double m1 = slope(i + 1) * h;
    const double s2 = s * s;
    const double s3 = s2 * s;
    return (2.0 * s3 - 3.0 * s2 + 1.0) * values[i] + (s3 - 2.0 * s2 + s) * m0 +
           (-2.0 * s3 + 3.0 * s2) * values[i + 1] + (s3 - s2) * m1;
}

/// `value` replaced by the keyframes' value of it at `t`, when some keyframe gives it.
void follow(double& value, const std::vector<KeyframeSpec>& keyframes,
            const std::function<std::optional<double>(const KeyframeSpec&)>& get, bool angle,
            double t, Interpolation interpolation)
{
    const Track track = trackOf(keyframes, get, angle);
    if (!track.empty()) value = valueAt(track, t, interpolation);
}

/// The same for each component of a vector the keyframes give whole.
void followVector(glm::dvec3& value, const std::vector<KeyframeSpec>& keyframes,
                  std::optional<glm::dvec3> KeyframeSpec::*member, bool angle, double t,
                  Interpolation interpolation)
{
    for (int axis = 0; axis < 3; ++axis)
        follow(
            value[axis], keyframes,
            [&](const KeyframeSpec& k) -> std::optional<double> {
                if (!(k.*member)) return std::nullopt;
                return (*(k.*member))[axis];
            },
            angle, t, interpolation);
}

/// Every tag's opacity in `tags` times `factor`: the default one and each style's own.
void scaleTagOpacity(TagSpec& tags, double factor)
{
    tags.opacity = float(double(tags.opacity) * factor);
    for (TagStyleSpec& style : tags.styles)
        if (style.opacity) style.opacity = float(double(*style.opacity) * factor);
}

[[noreturn]] void fail(const std::string& field, const std::string& problem)
{
    throw SpecError("movie." + field, problem);
}

void checkKeyframe(const KeyframeSpec& k, const std::string& field, bool tagsEnabled)
{
    const auto finiteOr = [&](const std::optional<double>& v, const std::string& name) {
        if (v && !std::isfinite(*v)) fail(field + "." + name, "must be a finite number");
    };
    const auto finiteVector = [&](const std::optional<glm::dvec3>& v, const std::string& name) {
        if (v && !finite(*v)) fail(field + "." + name, "must be finite numbers");
    };
    finiteOr(k.azimuthDeg, "camera.azimuth");
    finiteOr(k.elevationDeg, "camera.elevation");
    finiteOr(k.zoom, "camera.zoom");
    finiteVector(k.targetMm, "camera.target");
    finiteVector(k.translateMm, "clip.translate");
    finiteVector(k.rotateDeg, "clip.rotate");
    finiteOr(k.scale, "clip.scale");
    finiteOr(k.tagOpacity, "tag_opacity");
    if (k.azimuthDeg && std::abs(*k.azimuthDeg) > kMaxTurntableDeg)
        fail(field + ".camera.azimuth",
             formatNumbers({*k.azimuthDeg}) + " is outside -3600 .. 3600");
    if (k.elevationDeg && std::abs(*k.elevationDeg) > 90.0)
        fail(field + ".camera.elevation",
             formatNumbers({*k.elevationDeg}) + " is outside -90 .. 90");
    if (k.zoom && !(*k.zoom >= kSmallestZoom && *k.zoom <= 1e3))
        fail(field + ".camera.zoom", formatNumbers({*k.zoom}) + " is outside 0.001 .. 1000");
    if (k.scale && !(*k.scale > 0.0)) fail(field + ".clip.scale", "must be above 0");
    if (k.tagOpacity) {
        if (!(*k.tagOpacity >= 0.0 && *k.tagOpacity <= 1.0))
            fail(field + ".tag_opacity", formatNumbers({*k.tagOpacity}) + " is outside 0 .. 1");
        if (!tagsEnabled) fail(field + ".tag_opacity", "the scene has no tags");
    }
}

} // namespace

void validateMovie(const MovieSpec& movie, bool tagsEnabled)
{
    if (movie.durationS && !(*movie.durationS > 0.0 && *movie.durationS <= kMaxDurationS))
        fail("duration", formatNumbers({*movie.durationS}) + " s: must be above 0 and at most " +
                             formatNumbers({kMaxDurationS}));
    if (movie.fps < 1 || movie.fps > kMaxFps)
        fail("fps", std::to_string(movie.fps) + ": must be 1 .. " + std::to_string(kMaxFps));
    if (movie.turntableDeg && !(std::abs(*movie.turntableDeg) <= kMaxTurntableDeg))
        fail("turntable", formatNumbers({*movie.turntableDeg}) + " is outside -3600 .. 3600");
    if (movie.sweepPlane) {
        const PlaneSweepSpec& sweep = *movie.sweepPlane;
        if (!finite(sweep.plane.pointWorld) || !finite(sweep.plane.normalWorld) ||
            !(glm::length(sweep.plane.normalWorld) > 0.0))
            fail("sweep_clip_plane", "needs a finite point and a normal that is not zero");
        if (!std::isfinite(sweep.fromMm) || !std::isfinite(sweep.toMm))
            fail("sweep_clip_plane.range", "must be finite numbers");
        if (sweep.fromMm == sweep.toMm)
            fail("sweep_clip_plane.range", "from " + formatNumbers({sweep.fromMm}) + " to " +
                                               formatNumbers({sweep.toMm}) +
                                               " mm is empty: the plane would not move");
    }
    if (movie.sweepTranslateMm && !finite(*movie.sweepTranslateMm))
        fail("sweep_clip_translate", "must be finite numbers");
    if (movie.fadeInTags && !tagsEnabled) fail("fade_in_tags", "the scene has no tags");
    for (std::size_t i = 0; i < movie.keyframes.size(); ++i) {
        const KeyframeSpec& k = movie.keyframes[i];
        const std::string field = "keyframes[" + std::to_string(i) + "]";
        if (!std::isfinite(k.timeS) || k.timeS < 0.0 || k.timeS > kMaxDurationS)
            fail(field + ".t",
                 formatNumbers({k.timeS}) + " s: must be 0 .. " + formatNumbers({kMaxDurationS}));
        if (i > 0 && !(k.timeS > movie.keyframes[i - 1].timeS))
            fail(field + ".t", formatNumbers({k.timeS}) +
                                   " s: keyframe times must increase (the keyframe before is at " +
                                   formatNumbers({movie.keyframes[i - 1].timeS}) + " s)");
        checkKeyframe(k, field, tagsEnabled);
    }
    const double frames = std::round(movieDuration(movie) * movie.fps);
    if (frames > kMaxFrames)
        fail("duration", formatNumbers({movieDuration(movie)}) + " s at " +
                             std::to_string(movie.fps) + " fps is more than " +
                             std::to_string(kMaxFrames) + " frames");
}

double movieDuration(const MovieSpec& movie)
{
    if (movie.durationS) return *movie.durationS;
    if (!movie.keyframes.empty() && movie.keyframes.back().timeS > 0.0) {
        // Up to the first frame at or after the last keyframe (a time within a millionth of a
        // frame of one is that frame's), and that frame included.
        const double fps = double(std::max(movie.fps, 1));
        const double lastFrame = std::ceil(movie.keyframes.back().timeS * fps - 1e-6);
        return (lastFrame + 1.0) / fps;
    }
    return kDefaultDurationS;
}

int movieFrameCount(const MovieSpec& movie)
{
    return std::max(1, int(std::round(movieDuration(movie) * movie.fps)));
}

double turntableDegrees(const MovieSpec& movie)
{
    if (movie.turntableDeg) return *movie.turntableDeg;
    const bool otherMotion =
        movie.sweepPlane || movie.sweepTranslateMm || movie.fadeInTags || !movie.keyframes.empty();
    return otherMotion ? 0.0 : 360.0;
}

MovieFrame movieFrame(const SceneSpec& spec, int k)
{
    const MovieSpec& movie = spec.movie;
    const int frames = movieFrameCount(movie);
    const double t = double(k) / double(movie.fps);
    // How far through the movie: 0 at the first frame, 1 at the last.
    const double through = frames > 1 ? double(k) / double(frames - 1) : 0.0;
    const Interpolation how = movie.interpolation;
    const std::vector<KeyframeSpec>& keys = movie.keyframes;

    MovieFrame frame;
    frame.camera = spec.camera;
    frame.clip = spec.clip.look();
    CameraSpec& camera = frame.camera;
    ClipLookSpec& clip = frame.clip;
    follow(camera.azimuthDeg, keys, &KeyframeSpec::azimuthDeg, true, t, how);
    follow(camera.elevationDeg, keys, &KeyframeSpec::elevationDeg, false, t, how);
    follow(camera.zoom, keys, &KeyframeSpec::zoom, false, t, how);
    // A cubic may overshoot its keyframes: kept within what a camera takes.
    camera.elevationDeg = std::clamp(camera.elevationDeg, -90.0, 90.0);
    camera.zoom = std::max(camera.zoom, kSmallestZoom);
    if (std::any_of(keys.begin(), keys.end(),
                    [](const KeyframeSpec& key) { return key.targetMm; })) {
        glm::dvec3 target = camera.targetMm.value_or(glm::dvec3(0.0));
        followVector(target, keys, &KeyframeSpec::targetMm, false, t, how);
        camera.targetMm = target;
    }
    followVector(clip.translateMm, keys, &KeyframeSpec::translateMm, false, t, how);
    followVector(clip.rotateDeg, keys, &KeyframeSpec::rotateDeg, true, t, how);
    follow(clip.scale, keys, &KeyframeSpec::scale, false, t, how);
    clip.scale = std::max(clip.scale, kSmallestZoom);
    follow(frame.tagOpacity, keys, &KeyframeSpec::tagOpacity, false, t, how);
    frame.tagOpacity = std::clamp(frame.tagOpacity, 0.0, 1.0);

    camera.azimuthDeg += double(k) * turntableDegrees(movie) / double(frames);
    if (movie.sweepPlane) {
        const PlaneSweepSpec& sweep = *movie.sweepPlane;
        const glm::dvec3 normal = glm::normalize(sweep.plane.normalWorld);
        render::ClipPlane plane = sweep.plane;
        plane.pointWorld += normal * (sweep.fromMm + (sweep.toMm - sweep.fromMm) * through);
        clip.planes.push_back(plane);
    }
    if (movie.sweepTranslateMm) clip.translateMm += *movie.sweepTranslateMm * through;
    if (movie.fadeInTags) frame.tagOpacity *= through;
    return frame;
}

SceneSpec movieFrameSpec(const SceneSpec& spec, int k)
{
    const MovieFrame frame = movieFrame(spec, k);
    SceneSpec out = spec;
    out.camera = frame.camera;
    out.clip.look() = frame.clip;
    scaleTagOpacity(out.tags, frame.tagOpacity);
    out.movie = {};
    return out;
}

SceneSpec movieBuildSpec(const SceneSpec& spec)
{
    const MovieFrame frame = movieFrame(spec, 0);
    SceneSpec out = spec;
    out.camera = frame.camera;
    out.clip.look() = frame.clip;
    out.movie = {};
    return out;
}

void applyMovieFrame(const MovieFrame& frame, const Scene& built, Scene& scene)
{
    scene.camera = cameraFor(frame.camera, scene.volume->grid);
    applyClipAppearance(frame.clip, scene.clips);
    VOLCLIP_CHECK(scene.tags.styles.size() == built.tags.styles.size());
    for (std::size_t i = 0; i < scene.tags.styles.size(); ++i)
        scene.tags.styles[i].opacity =
            float(double(built.tags.styles[i].opacity) * frame.tagOpacity);
    scene.spec.camera = frame.camera;
    scene.spec.clip.look() = frame.clip;
}

namespace detail {

namespace {

KeyframeSpec readKeyframe(Reader k)
{
    KeyframeSpec keyframe;
    keyframe.timeS = k.number("t", 0.0, kMaxDurationS);
    if (k.has("camera")) {
        Reader c = k.object("camera");
        if (c.has("azimuth")) keyframe.azimuthDeg = c.number("azimuth", -3600.0, 3600.0);
        if (c.has("elevation")) keyframe.elevationDeg = c.number("elevation", -90.0, 90.0);
        if (c.has("zoom")) keyframe.zoom = c.number("zoom", kSmallestZoom, 1e3);
        if (c.has("target")) keyframe.targetMm = c.vector("target");
        c.finish();
    }
    if (k.has("clip")) {
        Reader c = k.object("clip");
        if (c.has("translate")) keyframe.translateMm = c.vector("translate");
        if (c.has("rotate")) keyframe.rotateDeg = c.vector("rotate");
        if (c.has("scale")) keyframe.scale = c.number("scale", 1e-6, 1e6);
        c.finish();
    }
    if (k.has("tag_opacity")) keyframe.tagOpacity = k.number("tag_opacity", 0.0, 1.0);
    k.finish();
    return keyframe;
}

json vectorJson(const glm::dvec3& v)
{
    return {v.x, v.y, v.z};
}

json keyframeJson(const KeyframeSpec& k)
{
    json out = {{"t", k.timeS}};
    json camera = json::object();
    if (k.azimuthDeg) camera["azimuth"] = *k.azimuthDeg;
    if (k.elevationDeg) camera["elevation"] = *k.elevationDeg;
    if (k.zoom) camera["zoom"] = *k.zoom;
    if (k.targetMm) camera["target"] = vectorJson(*k.targetMm);
    if (!camera.empty()) out["camera"] = camera;
    json clip = json::object();
    if (k.translateMm) clip["translate"] = vectorJson(*k.translateMm);
    if (k.rotateDeg) clip["rotate"] = vectorJson(*k.rotateDeg);
    if (k.scale) clip["scale"] = *k.scale;
    if (!clip.empty()) out["clip"] = clip;
    if (k.tagOpacity) out["tag_opacity"] = *k.tagOpacity;
    return out;
}

} // namespace

std::vector<KeyframeSpec> readKeyframeList(Reader& r, const char* key)
{
    std::vector<KeyframeSpec> keyframes;
    for (Reader k : r.objects(key)) keyframes.push_back(readKeyframe(k));
    return keyframes;
}

void readMovie(Reader r, MovieSpec& movie)
{
    if (r.has("duration")) movie.durationS = r.number("duration", 1e-6, kMaxDurationS);
    if (r.has("fps")) movie.fps = r.integer("fps", 1, kMaxFps);
    if (r.has("turntable"))
        movie.turntableDeg = r.number("turntable", -kMaxTurntableDeg, kMaxTurntableDeg);
    if (r.has("sweep_clip_plane")) {
        Reader s = r.object("sweep_clip_plane");
        PlaneSweepSpec sweep;
        sweep.plane.pointWorld = s.vector("point");
        sweep.plane.normalWorld = s.vector("normal");
        const std::vector<double> range = s.numbers("range", 2);
        sweep.fromMm = range[0];
        sweep.toMm = range[1];
        s.finish();
        movie.sweepPlane = sweep;
    }
    if (r.has("sweep_clip_translate")) movie.sweepTranslateMm = r.vector("sweep_clip_translate");
    if (r.has("fade_in_tags")) movie.fadeInTags = r.boolean("fade_in_tags");
    if (r.has("interpolation")) movie.interpolation = r.named<Interpolation>("interpolation");
    if (r.has("keyframes")) movie.keyframes = readKeyframeList(r, "keyframes");
    r.finish();
}

json movieJson(const MovieSpec& movie)
{
    json out = {{"fps", movie.fps}, {"interpolation", nameOf(movie.interpolation)}};
    if (movie.durationS) out["duration"] = *movie.durationS;
    if (movie.turntableDeg) out["turntable"] = *movie.turntableDeg;
    if (movie.sweepPlane)
        out["sweep_clip_plane"] = {{"point", vectorJson(movie.sweepPlane->plane.pointWorld)},
                                   {"normal", vectorJson(movie.sweepPlane->plane.normalWorld)},
                                   {"range", {movie.sweepPlane->fromMm, movie.sweepPlane->toMm}}};
    if (movie.sweepTranslateMm) out["sweep_clip_translate"] = vectorJson(*movie.sweepTranslateMm);
    if (movie.fadeInTags) out["fade_in_tags"] = true;
    if (!movie.keyframes.empty()) {
        json keyframes = json::array();
        for (const KeyframeSpec& k : movie.keyframes) keyframes.push_back(keyframeJson(k));
        out["keyframes"] = keyframes;
    }
    return out;
}

} // namespace detail

KeyframeList parseKeyframes(const std::string& text, const std::string& name)
{
    json root;
    try {
        root = json::parse(text);
    } catch (const json::exception& e) {
        // Python's json module writes NaN and Infinity, which JSON does not hold.
        const bool nonFinite =
            text.find("NaN") != std::string::npos || text.find("Infinity") != std::string::npos;
        throw Error(name + ": " +
                    (nonFinite ? std::string("keyframes hold NaN or Infinity, which are not "
                                             "numbers JSON holds")
                               : "not valid JSON (" + std::string(e.what()) + ")"));
    }
    if (!root.is_array() && !root.is_object())
        throw Error(name + ": expected a list of keyframes [{\"t\": 0, ...}, ...] or an object "
                           "{\"keyframes\": [...]}");
    KeyframeList list;
    // A bare list is read as the "keyframes" of an object.
    const json wrapped = root.is_array() ? json{{"keyframes", root}} : root;
    detail::Reader r(wrapped, "", name);
    list.keyframes = detail::readKeyframeList(r, "keyframes");
    if (r.has("interpolation")) list.interpolation = r.named<Interpolation>("interpolation");
    r.finish();
    // Times and values as the movie checks them, named in the file (the tags are checked with
    // the scene).
    MovieSpec movie;
    movie.keyframes = list.keyframes;
    try {
        validateMovie(movie, true);
    } catch (const SpecError& e) {
        throw Error(name + ": " + e.field().substr(std::string("movie.").size()) + ": " +
                    e.problem());
    }
    return list;
}

KeyframeList readKeyframes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file.string() + ": cannot be read");
    std::ostringstream text;
    text << in.rdbuf();
    return parseKeyframes(text.str(), file.string());
}

} // namespace volclip::scene
