// Movies from Python: Scene.render_movie writes what `volclip movie` writes, through the same
// code (the movie library), and Scene.frames yields the frames as arrays.

#include "PyScene.h"

#include "volclip/movie/MovieFrames.h"
#include "volclip/movie/MovieWriter.h"
#include "volclip/scene/Movie.h"

#include <chrono>

namespace volclip::python {

namespace {

using SceneClass = py::class_<PyScene, std::shared_ptr<PyScene>>;

/// A movie's keyword arguments as a spec (its values checked with the scene, prepareMovie).
struct MovieArguments {
    scene::MovieSpec movie;
    View view;
};

std::optional<double> optionalNumber(const py::object& object, const char* what)
{
    if (object.is_none()) return std::nullopt;
    try {
        return object.cast<double>();
    } catch (const py::cast_error&) {
        throw py::type_error(std::string(what) + ": expected a number");
    }
}

MovieArguments movieArguments(const py::object& turntable, const py::object& duration, int fps,
                              const py::object& size, const py::object& keyframes,
                              const py::object& sweepPlane, const py::object& sweepRange,
                              const py::object& sweepTranslate, bool fadeInTags,
                              const py::object& interpolation, double azimuth, double elevation,
                              double zoom, const py::object& background, const py::object& target,
                              const py::object& viewUp)
{
    MovieArguments out;
    out.view = viewFrom(size, azimuth, elevation, zoom, background, "gpu", target, viewUp);
    scene::MovieSpec& movie = out.movie;
    movie.turntableDeg = optionalNumber(turntable, "turntable");
    movie.durationS = optionalNumber(duration, "duration");
    movie.fps = fps;
    movie.fadeInTags = fadeInTags;
    // Given, it wins over a keyframes file's; else the file's, else smooth.
    std::optional<scene::Interpolation> chosen;
    if (!interpolation.is_none()) {
        if (!py::isinstance<py::str>(interpolation))
            throw py::type_error("interpolation: expected \"smooth\" or \"linear\"");
        chosen = named<scene::Interpolation>(interpolation.cast<std::string>(), "interpolation");
    }
    if (!keyframes.is_none()) {
        scene::KeyframeList list;
        if (isPathLike(keyframes)) {
            const fs::path file = pathFrom(keyframes, "keyframes");
            requireExists(file);
            list = scene::readKeyframes(file);
        } else {
            // A list of dicts as a keyframes file holds them.
            const py::object dumps = py::module_::import("json").attr("dumps");
            std::string text;
            try {
                text = dumps(keyframes).cast<std::string>();
            } catch (py::error_already_set&) {
                throw py::type_error("keyframes: expected a path or a list of dicts "
                                     "[{\"t\": 0, \"camera\": {...}}, ...] (as JSON takes)");
            }
            list = scene::parseKeyframes(text, "keyframes");
        }
        movie.keyframes = list.keyframes;
        if (list.interpolation) movie.interpolation = *list.interpolation;
    }
    if (chosen) movie.interpolation = *chosen;
    if (!sweepPlane.is_none() || !sweepRange.is_none()) {
        if (sweepPlane.is_none()) throw Error("sweep_range: needs sweep_clip_plane");
        if (sweepRange.is_none())
            throw Error("sweep_clip_plane: needs sweep_range=(a, b), mm along its normal");
        std::vector<double> plane, range;
        try {
            plane = sweepPlane.cast<std::vector<double>>();
            range = sweepRange.cast<std::vector<double>>();
        } catch (const py::cast_error&) {
            throw py::type_error("sweep_clip_plane, sweep_range: expected (x, y, z, nx, ny, nz) "
                                 "and (a, b)");
        }
        if (plane.size() != 6) throw Error("sweep_clip_plane: expected (x, y, z, nx, ny, nz)");
        if (range.size() != 2) throw Error("sweep_range: expected (a, b), mm");
        scene::PlaneSweepSpec sweep;
        sweep.plane.pointWorld = {plane[0], plane[1], plane[2]};
        sweep.plane.normalWorld = {plane[3], plane[4], plane[5]};
        sweep.fromMm = range[0];
        sweep.toMm = range[1];
        movie.sweepPlane = sweep;
    }
    if (!sweepTranslate.is_none())
        movie.sweepTranslateMm = vectorFrom(sweepTranslate, "sweep_clip_translate");
    return out;
}

/// A movie spec's field as render_movie's argument ("movie.sweep_clip_plane.range" ->
/// "sweep_range").
std::string movieArgument(const std::string& field)
{
    std::string rest = field.substr(std::string("movie.").size());
    if (rest == "sweep_clip_plane.range") return "sweep_range";
    return rest;
}

/// The scene's spec with the movie's view and motions, checked: what the movie builds from is
/// scene::movieBuildSpec of it.
scene::SceneSpec prepareMovie(PyScene& s, const MovieArguments& arguments)
{
    s.requireOpen();
    scene::SceneSpec spec = s.currentSpec();
    applyViewToSpec(arguments.view, spec);
    spec.movie = arguments.movie;
    try {
        scene::validateMovie(spec.movie, spec.tags.enabled);
    } catch (const scene::SpecError& e) {
        throw Error(movieArgument(e.field()) + ": " + e.problem());
    }
    try {
        scene::validate(scene::movieBuildSpec(spec), s.labels != nullptr || !spec.labels.empty());
    } catch (const scene::SpecError& e) {
        throw s.pythonError(e);
    }
    return spec;
}

/// The built scene ready for a movie of `spec`: built (cheaply, when only the view and clip look
/// differ from the last build) and with the settings of `volclip movie` (RGB as the PNG frames
/// have it, opaque). With the scene's mutex, without the GIL.
void buildForMovie(PyScene& s, const scene::SceneSpec& spec)
{
    const scene::SceneSpec buildSpec = scene::movieBuildSpec(spec);
    s.ensureBuilt(buildSpec, {});
    s.applyView(buildSpec);
    s.built.settings.opacityInAlpha = false;
}

/// Scene.frames(...): the frames, rendered one at a time as they are asked for.
class PyMovieFrames {
public:
    PyMovieFrames(std::shared_ptr<PyScene> scene, scene::SceneSpec spec)
        : scene_(std::move(scene)), spec_(std::move(spec)),
          count_(scene::movieFrameCount(spec_.movie))
    {
    }

    int count() const { return count_; }

    bool done() const { return next_ >= count_; }
    int framesDone() const { return next_; }

    /// The next frame, rendered with the scene's mutex and the GL lock, taken and given back
    /// here: without the GIL, and with neither held when it returns (so that Python runs
    /// between frames without holding a lock a render waits for).
    io::Image renderNext(std::vector<std::string>& uploadWarnings)
    {
        PyScene& s = *scene_;
        std::lock_guard lock(s.mutex);
        s.requireOpen();
        buildForMovie(s, spec_);
        GlLock gl;
        // Another render (or movie) in between uploaded the scene afresh: frames go on from it.
        if (s.readyRayCaster(owner_, uploadWarnings) || !frames_)
            frames_ = std::make_unique<movie::MovieFrames>(spec_, s.built, *s.rayCaster);
        return frames_->render(next_++);
    }

    py::object next()
    {
        if (done()) throw py::stop_iteration();
        scene_->requireOpen();
        io::Image image;
        std::vector<std::string> uploadWarnings;
        {
            py::gil_scoped_release release;
            image = renderNext(uploadWarnings);
        }
        warnAll(uploadWarnings);
        return imageArray(image);
    }

private:
    std::shared_ptr<PyScene> scene_;
    scene::SceneSpec spec_;
    int count_ = 0;
    int next_ = 0;
    std::uint64_t owner_ = newMovieOwner();
    std::unique_ptr<movie::MovieFrames> frames_;
};

/// render_movie's progress callback, called with the GIL after each frame, no lock of the scene
/// or of GL held; Ctrl-C (SIGINT) and an exception it raises stop the movie.
class MovieProgressBridge {
public:
    explicit MovieProgressBridge(py::object callback) : callback_(std::move(callback))
    {
        if (!callback_.is_none() && !PyCallable_Check(callback_.ptr()))
            throw py::type_error("progress: expected a callable progress(done, frames)");
    }

    /// With the GIL.
    bool report(const movie::MovieProgress& progress)
    {
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (!callback_.is_none()) callback_(progress.done, progress.frames);
        } catch (py::error_already_set& e) {
            error_ = std::make_unique<py::error_already_set>(std::move(e));
            return false;
        }
        return true;
    }

    /// With the GIL: raise what stopped the movie.
    void rethrow()
    {
        if (!error_) throw std::runtime_error("the movie was stopped");
        py::error_already_set error = std::move(*error_);
        error_.reset();
        throw error;
    }

private:
    py::object callback_;
    std::unique_ptr<py::error_already_set> error_;
};

constexpr const char* kMovieArguments = R"doc(
turntable: degrees the camera turns over the movie (frame k of N at azimuth + k * turntable / N);
    default 360 when no other motion is given.
duration: seconds (default 6, or with keyframes up to the last one); fps: frames per second.
size, azimuth, elevation, zoom, background, target, view_up: the view, as render() takes them.
keyframes: a keyframes file (JSON) or a list of dicts as it holds them:
    [{"t": 0, "camera": {"azimuth": 0, "elevation": 10, "zoom": 1, "target": [x, y, z]},
      "clip": {"translate": [x, y, z], "rotate": [ax, ay, az], "scale": 1},
      "tag_opacity": 1}, ...]; interpolation between them: "smooth" (Catmull-Rom) or "linear"
    (default: the keyframes file's, else smooth).
sweep_clip_plane=(x, y, z, nx, ny, nz) with sweep_range=(a, b): a clip plane moved along its
    normal from a to b mm. sweep_clip_translate=(x, y, z): the clip objects move by this vector.
fade_in_tags: the tags' opacity rises from 0 to its value.
)doc";

/// The docstrings, kept for the life of the module (pybind11 keeps pointers to them).
const std::string& renderMovieDoc()
{
    static const std::string doc = std::string(R"doc(
Write a movie of the scene to path: FILE.mp4 (H.264), FILE.avi (MJPEG) or a folder "DIR/" of
PNG frames (frame-00000.png, ...): what `volclip movie` writes for the same scene and motions,
through the same code. The movie takes its name only when complete; nothing is left behind on
an error or when it is stopped. Returns a volclip.Movie (its path; shown inline in a notebook).
)doc") + kMovieArguments + R"doc(
progress: progress(done, frames), called after each frame (with the GIL); an exception it raises
    stops the movie and propagates, as Ctrl-C (KeyboardInterrupt) does.

Renders and encodes without the GIL, the encoding on a thread beside the rendering.
)doc";
    return doc;
}

const std::string& framesDoc()
{
    static const std::string doc = std::string(R"doc(
The frames of the movie render_movie would write, as numpy uint8 arrays (height, width, 4) of
RGBA (A 255), rendered one at a time as they are asked for: for encoding them yourself.

    for rgba in scene.frames(turntable=90, duration=1, fps=24, size=(256, 256)):
        ...
)doc") + kMovieArguments;
    return doc;
}

} // namespace

void addSceneMovies(SceneClass& sceneClass)
{
    py::class_<PyMovieFrames>(sceneClass, "Frames",
                              "The frames of a movie as numpy arrays (Scene.frames).")
        .def("__iter__", [](PyMovieFrames& frames) -> PyMovieFrames& { return frames; })
        .def("__next__", &PyMovieFrames::next)
        .def("__len__", &PyMovieFrames::count);

    sceneClass
        .def(
            "render_movie",
            [](const std::shared_ptr<PyScene>& self, const py::object& pathObject,
               const py::object& turntable, const py::object& duration, int fps,
               const py::object& size, const py::object& keyframes, const py::object& sweepPlane,
               const py::object& sweepRange, const py::object& sweepTranslate, bool fadeInTags,
               const py::object& interpolation, double azimuth, double elevation, double zoom,
               const py::object& background, const py::object& target, const py::object& viewUp,
               const py::object& progress) {
                PyScene& s = *self;
                const fs::path path = pathFrom(pathObject, "path");
                const MovieArguments arguments =
                    movieArguments(turntable, duration, fps, size, keyframes, sweepPlane,
                                   sweepRange, sweepTranslate, fadeInTags, interpolation, azimuth,
                                   elevation, zoom, background, target, viewUp);
                const scene::SceneSpec spec = prepareMovie(s, arguments);
                movie::checkMovieOutput(path, spec.render.size, "path");
                MovieProgressBridge bridge(progress);
                // Frame by frame, as writeMovie goes, but with the GIL taken for the progress
                // callback only when no lock of the scene or of GL is held.
                PyMovieFrames frames(self, spec);
                std::optional<movie::MovieWriter> writer;
                {
                    py::gil_scoped_release release;
                    writer.emplace(path, fps, spec.render.size);
                }
                while (!frames.done()) {
                    std::vector<std::string> uploadWarnings;
                    {
                        py::gil_scoped_release release;
                        writer->push(frames.renderNext(uploadWarnings));
                    }
                    warnAll(uploadWarnings);
                    // The writer, destroyed unfinished, leaves no file.
                    if (!bridge.report({frames.framesDone(), frames.count(), 0.0}))
                        bridge.rethrow();
                }
                {
                    py::gil_scoped_release release;
                    writer->finish();
                }
                const py::object movieClass = py::module_::import("volclip").attr("Movie");
                return movieClass(path.string(), frames.count(), fps);
            },
            py::arg("path"), py::arg("turntable") = py::none(), py::arg("duration") = py::none(),
            py::arg("fps") = 30, py::arg("size") = py::make_tuple(512, 512),
            py::arg("keyframes") = py::none(), py::arg("sweep_clip_plane") = py::none(),
            py::arg("sweep_range") = py::none(), py::arg("sweep_clip_translate") = py::none(),
            py::arg("fade_in_tags") = false, py::arg("interpolation") = py::none(),
            py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("zoom") = 1.0,
            py::arg("background") = py::make_tuple(0.0, 0.0, 0.0), py::arg("target") = py::none(),
            py::arg("view_up") = py::none(), py::arg("progress") = py::none(),
            renderMovieDoc().c_str())
        .def(
            "frames",
            [](const std::shared_ptr<PyScene>& self, const py::object& turntable,
               const py::object& duration, int fps, const py::object& size,
               const py::object& keyframes, const py::object& sweepPlane,
               const py::object& sweepRange, const py::object& sweepTranslate, bool fadeInTags,
               const py::object& interpolation, double azimuth, double elevation, double zoom,
               const py::object& background, const py::object& target, const py::object& viewUp) {
                const MovieArguments arguments =
                    movieArguments(turntable, duration, fps, size, keyframes, sweepPlane,
                                   sweepRange, sweepTranslate, fadeInTags, interpolation, azimuth,
                                   elevation, zoom, background, target, viewUp);
                return PyMovieFrames(self, prepareMovie(*self, arguments));
            },
            py::arg("turntable") = py::none(), py::arg("duration") = py::none(),
            py::arg("fps") = 30, py::arg("size") = py::make_tuple(512, 512),
            py::arg("keyframes") = py::none(), py::arg("sweep_clip_plane") = py::none(),
            py::arg("sweep_range") = py::none(), py::arg("sweep_clip_translate") = py::none(),
            py::arg("fade_in_tags") = false, py::arg("interpolation") = py::none(),
            py::arg("azimuth") = 0.0, py::arg("elevation") = 0.0, py::arg("zoom") = 1.0,
            py::arg("background") = py::make_tuple(0.0, 0.0, 0.0), py::arg("target") = py::none(),
            py::arg("view_up") = py::none(), framesDoc().c_str());
}

} // namespace volclip::python
