#pragma once

// volclip.Scene's object (a spec, the data it was given, the scene builder and the ray caster)
// and what its bindings share: locked reads, the view of a render() call, rendering.

#include "SceneParts.h"

#include "volclip/io/Image.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Scene.h"

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace volclip::python {

/// volclip.Scene: a scene::SceneSpec with its data in memory, built by the scene library (the
/// builder keeps what a later spec can reuse) and rendered by the ray caster or the reference.
class PyScene {
public:
    std::mutex mutex;
    std::atomic<bool> closed{false};
    scene::SceneSpec spec;
    scene::SceneInputs inputs;
    std::shared_ptr<PyVolume> volume;   ///< null for a preset's scene: its files
    std::shared_ptr<PyLabelMap> labels; ///< null without one, or for a preset's scene
    std::vector<std::shared_ptr<PyClip>>
        clips; ///< live: their transform and mode are read per render
    bool liveClips = false;
    /// from_preset's file: what it sets is named as the preset's key, with the file.
    std::filesystem::path presetFile;
    /// overlays=: spec.overlays[i] is overlays[i]'s spec (empty for a preset's scene).
    std::vector<std::shared_ptr<PyOverlay>> overlays;
    std::vector<std::size_t> objectClip; ///< clip.objects[i] is clips[objectClip[i]]
    std::vector<std::size_t> planeClip;  ///< clip.planes[i] is clips[planeClip[i]]
    /// tags.styles[i] came from this argument of Tags ("tags.colours", ...).
    std::vector<std::string> tagStyleArguments;

    std::unique_ptr<scene::SceneBuilder> builder = std::make_unique<scene::SceneBuilder>();
    std::optional<scene::SceneSpec> builtSpec;
    scene::Scene built;
    std::unique_ptr<render::RayCaster> rayCaster;
    bool uploaded = false;
    /// What the ray caster's clip set and tags are set for: 0 a render, else a movie's own number
    /// (newMovieOwner).
    std::uint64_t rayCasterOwner = 0;
    /// Ctrl-C during a banded render (with the scene's mutex).
    SignalCheck signals;
    scene::SceneSpec lastSpec; ///< of the last render: what save_preset saves
    bool rendered = false;

    ~PyScene();

    void requireOpen() const
    {
        if (closed) throw Error("the scene is closed");
    }

    /// The spec with the live clips' transform and mode.
    scene::SceneSpec currentSpec() const;

    /// "clip.objects[1].labels" -> "clips[2].labels", "render.step" -> "step": a spec field as
    /// the Python call names it (the argument of Scene or render that sets it).
    std::string pythonField(const std::string& field) const;
    /// The error for a SpecError, naming the Scene's arguments instead of the spec's fields.
    Error pythonError(const scene::SpecError& e) const;

    /// Build what `next` needs unless the last build made it (camera and render settings
    /// aside). Without the GIL, with the scene's mutex.
    void ensureBuilt(const scene::SceneSpec& next, const scene::Progress& progress);

    /// The built scene's camera and settings for a spec of the same build: what the builder
    /// sets from the camera and render parts.
    void applyView(const scene::SceneSpec& next);

    /// The ray caster with the built scene uploaded for `owner` (a render: 0; a movie: its own
    /// number), uploaded again when the scene changed or another owner moved its clip objects
    /// and tags since. Returns whether it uploaded. With the GL lock and the scene's mutex,
    /// without the GIL.
    bool readyRayCaster(std::uint64_t owner, std::vector<std::string>& uploadWarnings);

    /// Render with the GL context or the reference. Without the GIL, with the scene's mutex.
    io::Image renderNow(bool gpu, bool& peelCapReached, std::vector<std::string>& uploadWarnings);

    void close();
};

/// Call `read` on the scene with its mutex held, taken with the GIL released (a render holds
/// the mutex without the GIL while it rebuilds the scene), and return what it copied out: build
/// Python objects from the copy only after the GIL is back. Error when the scene is closed.
template <class Read>
auto lockedRead(PyScene& s, Read read)
{
    py::gil_scoped_release release;
    std::lock_guard lock(s.mutex);
    s.requireOpen();
    return read();
}

/// A GPU render of more than 4 times this many pixels is drawn in bands of about this many,
/// with a check for signals (Ctrl-C) between them; 0 or less: never in bands. A picture drawn in
/// bands is the picture drawn whole, byte for byte.
std::atomic<std::int64_t>& renderBandPixels();
/// The bands the last GPU render drew (1: drawn whole), for the tests.
std::atomic<int>& lastRenderBands();

/// The camera and render settings of a render() call laid over the scene's spec.
struct View {
    glm::ivec2 size{512, 512};
    double azimuth = 0.0;
    double elevation = 0.0;
    double zoom = 1.0;
    glm::vec3 background{0.0f};
    bool gpu = true;
    std::optional<glm::dvec3> targetMm; ///< default: the volume's centre
    glm::dvec3 viewUp{0.0, 0.0, 1.0};
    std::optional<scene::CameraFrameSpec> frame; ///< over targetMm and zoom
};

/// The view of render()'s arguments; Error (TypeError) for bad values (types). target, view_up:
/// None or (x, y, z).
View viewFrom(const py::object& size, double azimuth, double elevation, double zoom,
              const py::object& background, const std::string& renderer,
              const py::object& target = py::none(), const py::object& viewUp = py::none(),
              const py::object& frame = py::none(), double frameMargin = 1.2);

/// Scene.render_movie and Scene.frames (MovieBindings.cpp).
void addSceneMovies(py::class_<PyScene, std::shared_ptr<PyScene>>& sceneClass);

/// A number of its own for a movie's frames (PyScene::readyRayCaster's owner), never 0.
std::uint64_t newMovieOwner();

/// The view's size, background and camera laid over `spec`.
void applyViewToSpec(const View& view, scene::SceneSpec& spec);

/// Issue the held warnings and `warnings` as UserWarning (with the GIL).
void warnAll(const std::vector<std::string>& warnings);

/// Build a new scene's first scene (with the progress callback), then warn.
void buildFirst(PyScene& s, const py::object& progress);

/// Render the views at `azimuths`, under the scene's mutex. With `perFrame`, each frame is
/// handed to it as soon as it is rendered (with the GIL, the mutex still held: every path takes
/// the mutex without the GIL, so this cannot deadlock) and none is returned.
std::vector<io::Image> renderViews(PyScene& s, const View& view,
                                   const std::vector<double>& azimuths,
                                   const std::function<void(const io::Image&)>& perFrame = {});

/// A new numpy uint8 array (height, width, 4) of the image's RGBA.
py::array imageArray(const io::Image& image);
/// A new numpy uint8 array (height, width, 3) of the image's RGB.
py::array rgbArray(const io::Image& image);

/// The image as the bytes of a PNG file.
std::vector<std::uint8_t> pngBytes(const io::Image& image);

} // namespace volclip::python
