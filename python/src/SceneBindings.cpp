// volclip.Scene's bindings: made from a volume, a label map and the Clip, Tags and Fade objects
// (or a preset), rendered on the module's GL context or by the CPU reference.

#include "PyScene.h"

#include "volclip/io/OutputFiles.h"
#include "volclip/scene/Preset.h"

namespace volclip::python {

namespace {

using SceneClass = py::class_<PyScene, std::shared_ptr<PyScene>>;

std::shared_ptr<PyVolume> volumeArgument(const py::object& object)
{
    if (py::isinstance<PyVolume>(object)) return object.cast<std::shared_ptr<PyVolume>>();
    if (isPathLike(object)) {
        const py::object load = py::module_::import("volclip").attr("load_volume");
        return load(object).cast<std::shared_ptr<PyVolume>>();
    }
    throw py::type_error("volume: expected a volclip.Volume or a path");
}

std::shared_ptr<PyLabelMap> labelsArgument(const py::object& object)
{
    if (object.is_none()) return nullptr;
    if (py::isinstance<PyLabelMap>(object)) return object.cast<std::shared_ptr<PyLabelMap>>();
    if (isPathLike(object)) {
        const py::object load = py::module_::import("volclip").attr("load_labels");
        return load(object).cast<std::shared_ptr<PyLabelMap>>();
    }
    throw py::type_error("labels: expected a volclip.LabelMap, a path or None");
}

/// The volume and label map a Scene is given: the builder's inputs, and the files the spec
/// names for save_preset.
void setData(PyScene& s, const py::object& volumeObject, const py::object& labelsObject)
{
    s.volume = volumeArgument(volumeObject);
    s.labels = labelsArgument(labelsObject);
    s.inputs.volume = s.volume->volume;
    s.inputs.volumeName = s.volume->name;
    if (s.labels) {
        s.inputs.labels = s.labels->map;
        s.inputs.labelTable = s.labels->table;
        s.inputs.labelsName = s.labels->name;
    }
    scene::SceneSpec& spec = s.spec;
    // The spec names the files for save_preset; the builder reads the inputs.
    spec.volume = s.volume->path;
    spec.frame = s.volume->frame;
    spec.series = s.volume->series;
    if (s.labels) {
        spec.labels = s.labels->path;
        spec.labelTable = s.labels->tablePath;
    }
}

/// tf=, window=, level=, step= and shading= (their values checked by scene::validate, at the
/// build, which PyScene::pythonError names them for).
void setLook(scene::SceneSpec& spec, const std::string& tf, std::optional<double> window,
             std::optional<double> level, double step, std::optional<bool> shading)
{
    spec.tf.preset = named<render::TfPreset>(tf, "tf");
    spec.tf.window = window;
    spec.tf.level = level;
    spec.render.stepVoxels = float(step);
    spec.render.shading = shading;
}

/// clips=: the clip objects and planes, in the spec and live (read again at each render).
void setClips(PyScene& s, const py::object& clipsObject, const io::LabelTable* table,
              const std::string& labelsName)
{
    scene::SceneSpec& spec = s.spec;
    s.liveClips = true;
    if (!clipsObject.is_none()) {
        if (py::isinstance<PyClip>(clipsObject)) {
            s.clips.push_back(clipsObject.cast<std::shared_ptr<PyClip>>());
        } else {
            if (!py::isinstance<py::iterable>(clipsObject))
                throw py::type_error("clips: expected a list of volclip.Clip");
            for (const py::handle item : clipsObject) {
                if (!py::isinstance<PyClip>(item))
                    throw py::type_error("clips: expected a list of volclip.Clip, got " +
                                         py::repr(item).cast<std::string>());
                s.clips.push_back(item.cast<std::shared_ptr<PyClip>>());
            }
        }
    }
    for (std::size_t i = 0; i < s.clips.size(); ++i) {
        const PyClip& c = *s.clips[i];
        const std::string what = "clips[" + std::to_string(i) + "]";
        scene::ClipObjectSpec object;
        switch (c.kind) {
        case PyClip::Kind::Plane:
            spec.clip.planes.push_back(c.plane);
            s.planeClip.push_back(i);
            continue;
        case PyClip::Kind::Labels:
            // Without a label map, scene::validate refuses the object at the build.
            {
                const std::vector<std::uint16_t> ids =
                    resolveLabels(c.labels, table, labelsName, what);
                // Checked here to name the clip (the build names the label map only); without a
                // label map, scene::validate refuses the object at the build.
                if (s.labels) requireLabelsPresent(ids, *s.labels, what);
                object = scene::ClipObjectSpec::ofLabels(ids);
                break;
            }
        case PyClip::Kind::Mesh:
            object = c.mesh ? scene::ClipObjectSpec::ofMesh(c.mesh, "array " + what)
                            : scene::ClipObjectSpec::ofMesh(c.meshPath);
            break;
        case PyClip::Kind::Shape: object = scene::ClipObjectSpec::ofShape(c.shape); break;
        }
        object.technique = c.technique;
        spec.clip.objects.push_back(object);
        s.objectClip.push_back(i);
    }
}

/// csg=: how each clip object after the first joins those before it.
void setCsg(scene::SceneSpec& spec, const py::object& csgObject)
{
    if (!csgObject.is_none()) {
        std::vector<std::string> csg;
        if (py::isinstance<py::str>(csgObject))
            csg = {csgObject.cast<std::string>()};
        else if (py::isinstance<py::sequence>(csgObject))
            for (const py::handle item : csgObject) {
                if (!py::isinstance<py::str>(item))
                    throw py::type_error("csg: expected operation names (str), got " +
                                         std::string(py::repr(item)));
                csg.push_back(item.cast<std::string>());
            }
        else
            throw py::type_error("csg: expected an operation name (str) or a list "
                                 "of them");
        const std::size_t objects = spec.clip.objects.size();
        if (csg.size() + 1 != objects && !(objects == 0 && csg.empty()))
            throw Error("csg: give one operation for each clip object after the "
                        "first (" +
                        std::to_string(objects == 0 ? 0 : objects - 1) + ")");
        for (std::size_t i = 0; i < csg.size(); ++i)
            spec.clip.objects[i + 1].operation = named<render::ClipOperation>(csg[i], "csg");
    }
}

/// The clip mesh style of clip_overlay=, or of the old name overlay= (with a
/// DeprecationWarning): the first spelling of the CLI's --clip-overlay, before overlays= came.
std::string clipOverlayArgument(const py::object& clipOverlay, const py::kwargs& kwargs)
{
    py::object value = clipOverlay;
    for (const auto& [key, item] : kwargs) {
        const std::string name = py::str(key).cast<std::string>();
        if (name != "overlay")
            throw py::type_error("Scene() got an unexpected keyword argument '" + name + "'");
        if (py::isinstance<PyOverlay>(item) ||
            (py::isinstance<py::list>(item) && py::len(item) > 0 &&
             py::isinstance<PyOverlay>(item.cast<py::list>()[0])))
            throw py::type_error("overlay: volclip.Overlay objects go in overlays=[...]; "
                                 "overlay= is the old name of clip_overlay= (the clip mesh "
                                 "drawn over the picture)");
        if (!clipOverlay.is_none())
            throw py::type_error("Scene() got both clip_overlay= and its deprecated name "
                                 "overlay=; give clip_overlay= only");
        warnUser(PyExc_DeprecationWarning,
                 "Scene(overlay=) is deprecated: use clip_overlay= (as the command line's "
                 "--clip-overlay); overlays= takes volclip.Overlay objects");
        value = py::reinterpret_borrow<py::object>(item);
    }
    if (value.is_none()) return "off";
    if (!py::isinstance<py::str>(value))
        throw py::type_error("clip_overlay: expected \"off\", \"translucent\" or \"wireframe\"");
    return value.cast<std::string>();
}

/// clip_resolution=, smooth=, decimate=, surface_shading=, clip_overlay= and peel_layers= (their
/// ranges checked by scene::validate, at the build).
void setClipOptions(scene::ClipSpec& clip, int clipResolution, int smooth, double decimate,
                    bool surfaceShading, const std::string& clipOverlay, int peelLayers)
{
    clip.resolution = clipResolution;
    clip.smoothIterations = smooth;
    clip.decimate = decimate;
    clip.surfaceShading = surfaceShading;
    clip.overlay = named<scene::OverlayStyle>(clipOverlay, "clip_overlay");
    clip.peelLayers = peelLayers;
}

/// overlays=: a list of Overlay (or one), their specs copied in order.
void setOverlays(PyScene& s, const py::object& overlaysObject)
{
    if (overlaysObject.is_none()) return;
    if (py::isinstance<PyOverlay>(overlaysObject)) {
        s.overlays.push_back(overlaysObject.cast<std::shared_ptr<PyOverlay>>());
    } else {
        if (py::isinstance<py::str>(overlaysObject) ||
            !py::isinstance<py::iterable>(overlaysObject))
            throw py::type_error("overlays: expected a list of volclip.Overlay");
        for (const py::handle item : overlaysObject) {
            if (!py::isinstance<PyOverlay>(item))
                throw py::type_error("overlays: expected a list of volclip.Overlay, got " +
                                     py::repr(item).cast<std::string>() +
                                     " (volclip.Overlay(file, ...) makes one)");
            s.overlays.push_back(item.cast<std::shared_ptr<PyOverlay>>());
        }
    }
    if (s.overlays.size() > std::size_t(render::kMaxOverlays))
        throw Error("overlays: at most " + std::to_string(render::kMaxOverlays) +
                    " overlays, got " + std::to_string(s.overlays.size()));
    for (const auto& overlay : s.overlays) s.spec.overlays.push_back(overlay->spec);
}

/// tags=: a Tags resolved against the label map.
void setTags(PyScene& s, const py::object& tagsObject, const io::LabelTable* table,
             const std::string& labelsName)
{
    scene::SceneSpec& spec = s.spec;
    if (!tagsObject.is_none()) {
        if (!py::isinstance<PyTags>(tagsObject))
            throw py::type_error("tags: expected a volclip.Tags");
        const PyTags& t = *tagsObject.cast<std::shared_ptr<PyTags>>();
        // Without a label map, scene::validate refuses the tags at the build.
        scene::TagSpec& tags = spec.tags;
        tags.enabled = true;
        if (!t.labels.all) {
            tags.labels = resolveLabels(t.labels, table, labelsName, "tags.labels");
            if (s.labels) requireLabelsPresent(tags.labels, *s.labels, "tags.labels");
        }
        tags.untagged = t.untagged;
        tags.boundaries = t.boundaries;
        tags.unclipped = resolveLabels(t.unclipped, table, labelsName, "tags.unclipped");
        tags.opacity = t.opacity;
        for (const auto& [which, preset] : t.tfs) {
            scene::TagStyleSpec style;
            style.labels = resolveLabels(which, table, labelsName, "tags.transfer_functions");
            style.tf.emplace();
            style.tf->preset = preset;
            tags.styles.push_back(style);
            s.tagStyleArguments.push_back("tags.transfer_functions");
        }
        for (const auto& [which, colour] : t.colours) {
            scene::TagStyleSpec style;
            style.labels = resolveLabels(which, table, labelsName, "tags.colours");
            style.colour = colour;
            tags.styles.push_back(style);
            s.tagStyleArguments.push_back("tags.colours");
        }
        for (const auto& [which, opacity] : t.opacities) {
            scene::TagStyleSpec style;
            style.labels = resolveLabels(which, table, labelsName, "tags.opacities");
            style.opacity = opacity;
            tags.styles.push_back(style);
            s.tagStyleArguments.push_back("tags.opacities");
        }
        if (!t.hidden.empty()) {
            scene::TagStyleSpec style;
            style.labels = resolveLabels(t.hidden, table, labelsName, "tags.hidden");
            style.visible = false;
            tags.styles.push_back(style);
            s.tagStyleArguments.push_back("tags.hidden");
        }
    }
}

/// fade=: a Fade resolved against the label map.
void setFade(PyScene& s, const py::object& fadeObject, const io::LabelTable* table,
             const std::string& labelsName)
{
    scene::SceneSpec& spec = s.spec;
    if (!fadeObject.is_none()) {
        if (!py::isinstance<PyFade>(fadeObject))
            throw py::type_error("fade: expected a volclip.Fade");
        const PyFade& f = *fadeObject.cast<std::shared_ptr<PyFade>>();
        // Without a label map, scene::validate refuses the fading at the build.
        spec.fade.labels = resolveLabels(f.labels, table, labelsName, "fade.labels");
        if (s.labels) requireLabelsPresent(spec.fade.labels, *s.labels, "fade.labels");
        spec.fade.widthMm = f.width;
        spec.fade.context = f.context;
        spec.fade.resolution = f.resolution;
    }
}

/// Scene(...) and Scene.from_preset.
void addSceneConstruction(SceneClass& sceneClass)
{
    sceneClass
        .def(py::init([](const py::object& volumeObject, const py::object& labelsObject,
                         const std::string& tf, const py::object& clipsObject,
                         const py::object& csgObject, const py::object& tagsObject,
                         const py::object& fadeObject, const py::object& overlaysObject,
                         std::optional<double> window, std::optional<double> level, double step,
                         std::optional<bool> shading, int clipResolution, int smooth,
                         double decimate, bool surfaceShading, const py::object& clipOverlay,
                         int peelLayers, const py::object& progress, const py::kwargs& kwargs) {
                 // Before anything is read: a misspelt keyword fails fast.
                 const std::string clipOverlayStyle = clipOverlayArgument(clipOverlay, kwargs);
                 auto s = std::make_shared<PyScene>();
                 setData(*s, volumeObject, labelsObject);
                 const io::LabelTable* table = s->labels ? s->labels->tableOrNull() : nullptr;
                 // "": no label map, for the message of names without one.
                 const std::string labelsName = s->labels ? s->labels->name : "";
                 setLook(s->spec, tf, window, level, step, shading);
                 setOverlays(*s, overlaysObject);
                 try {
                     setClips(*s, clipsObject, table, labelsName);
                     setCsg(s->spec, csgObject);
                     setClipOptions(s->spec.clip, clipResolution, smooth, decimate, surfaceShading,
                                    clipOverlayStyle, peelLayers);
                     setTags(*s, tagsObject, table, labelsName);
                     setFade(*s, fadeObject, table, labelsName);
                 } catch (const scene::SpecError& e) {
                     // Label names without a label map or table: "(labels=)".
                     throw s->pythonError(e);
                 }
                 buildFirst(*s, progress);
                 return s;
             }),
             py::arg("volume"), py::arg("labels") = py::none(), py::arg("tf") = "mr-default",
             py::arg("clips") = py::none(), py::arg("csg") = py::none(),
             py::arg("tags") = py::none(), py::arg("fade") = py::none(), py::kw_only(),
             py::arg("overlays") = py::none(), py::arg("window") = py::none(),
             py::arg("level") = py::none(), py::arg("step") = 0.5, py::arg("shading") = py::none(),
             py::arg("clip_resolution") = 0, py::arg("smooth") = 20, py::arg("decimate") = 0.0,
             py::arg("surface_shading") = true, py::arg_v("clip_overlay", py::none(), "'off'"),
             py::arg("peel_layers") = render::kDefaultPeelLayers, py::arg("progress") = py::none())
        .def_static(
            "from_preset",
            [](const py::object& presetObject, const py::object& progress) {
                const std::string fileOrName = pathFrom(presetObject, "from_preset").string();
                auto s = std::make_shared<PyScene>();
                // A path (a folder in it, or .json) that is not there: FileNotFoundError; a
                // name that is no shipped preset: Error listing them.
                const fs::path given = fileOrName;
                std::error_code error;
                if ((given.has_parent_path() || given.extension() == ".json") &&
                    !fs::exists(given, error))
                    throw FileMissing(given);
                const fs::path file = scene::findPreset(fileOrName, "preset");
                s->spec = scene::loadPreset(file);
                s->presetFile = file;
                s->liveClips = false;
                buildFirst(*s, progress);
                return s;
            },
            py::arg("preset"), py::arg("progress") = py::none(), R"doc(
The scene of a preset (docs/presets.md): a JSON file, or the name of a shipped one
(hippocampi-probe, left-hemisphere-cut, frontal-lobe-cut, hippocampi-focus-context). Its
files are read as `volclip render --preset` reads them. render() takes the camera and size
given to it, not the preset's (the preset's are the defaults of the CLI only).
)doc");
}

/// render, render_turntable, _repr_png_ and save_preset.
void addSceneRendering(SceneClass& sceneClass)
{
    sceneClass
        .def(
            "render",
            [](PyScene& s, const py::object& size, double azimuth, double elevation, double zoom,
               const py::object& background, const std::string& renderer, bool alpha,
               const py::object& target, const py::object& viewUp, const py::object& frame,
               double frameMargin) {
                const View view = viewFrom(size, azimuth, elevation, zoom, background, renderer,
                                           target, viewUp, frame, frameMargin);
                const io::Image image = renderViews(s, view, {view.azimuth}).front();
                return alpha ? imageArray(image) : rgbArray(image);
            },
            py::arg("size") = py::make_tuple(512, 512), py::arg("azimuth") = 0.0,
            py::arg("elevation") = 0.0, py::arg("zoom") = 1.0,
            py::arg("background") = py::make_tuple(0.0, 0.0, 0.0), py::arg("renderer") = "gpu",
            py::arg("alpha") = true, py::arg("target") = py::none(),
            py::arg("view_up") = py::none(), py::arg("frame") = py::none(),
            py::arg("frame_margin") = 1.2,
            R"doc(
Render the scene; returns a new numpy uint8 array (height, width, 4): RGB as the PNG
`volclip render` writes for the same scene, background and size, and A the accumulated
opacity. alpha=False: (height, width, 3), the RGB alone (the picture on its background, as
plt.imshow should show it).

size: (width, height), each 1..16384 (or "512x512"). azimuth, elevation (-90..90): degrees of
the orbit camera about its target (azimuth 0 looks from the front); zoom > 0.
target: (x, y, z) world mm the camera orbits and looks at (default: the volume's centre).
view_up: (x, y, z), the direction shown upwards at elevation 0 (default (0, 0, 1), superior);
any direction but the view direction at azimuth 0, (0, 1, 0).
frame: "volume", or labels (IDs and names of the label table, a name's alternatives separated
by "|": "Hippocampus_L|Left-Hippocampus"): the target and zoom (over target= and zoom=) at
which their bounding box, seen from azimuth and elevation, fills the picture's width or height
divided by frame_margin (0.1..100, default 1.2), as a preset's camera frame does.
background: (r, g, b) in 0..1 or "#rrggbb".
renderer: "gpu" (the ray caster, on the module's one headless EGL context) or "reference"
(the CPU reference renderer: slow, for checks).

Runs without the GIL; renders from several threads take turns on the one context. A large
GPU render is drawn in bands of rows, with Python's signal handlers run between them, so that
Ctrl-C (KeyboardInterrupt) stops it within a fraction of a second; the bands give the picture
drawn whole, byte for byte.
)doc")
        .def(
            "render_turntable",
            [](PyScene& s, int n, const py::object& size, double elevation, double zoom,
               const py::object& background, const std::string& renderer, const py::object& target,
               const py::object& viewUp) {
                if (n < 1 || n > 36000)
                    throw Error("n " + std::to_string(n) + ": must be 1..36000");
                const View view =
                    viewFrom(size, 0.0, elevation, zoom, background, renderer, target, viewUp);
                std::vector<double> azimuths;
                for (int k = 0; k < n; ++k) azimuths.push_back(360.0 * k / n);
                // The frames as numpy arrays, and the one frame rendered, within memory.
                const std::uint64_t frameBytes =
                    std::uint64_t(view.size.x) * std::uint64_t(view.size.y) * 4;
                requireMemory((std::uint64_t(n) + 1) * frameBytes,
                              "render_turntable of " + std::to_string(n) + " frames of " +
                                  std::to_string(view.size.x) + "x" + std::to_string(view.size.y));
                py::list frames;
                renderViews(s, view, azimuths,
                            [&](const io::Image& image) { frames.append(imageArray(image)); });
                return frames;
            },
            py::arg("n"), py::arg("size") = py::make_tuple(512, 512), py::arg("elevation") = 0.0,
            py::arg("zoom") = 1.0, py::arg("background") = py::make_tuple(0.0, 0.0, 0.0),
            py::arg("renderer") = "gpu", py::arg("target") = py::none(),
            py::arg("view_up") = py::none(), R"doc(
n frames of a turntable, frame k at azimuth k * 360 / n: a list of arrays as render() returns
(target and view_up as render() takes them).
The scene is uploaded once.
)doc")
        .def(
            "_repr_png_",
            [](PyScene& s) {
                const View view = lockedRead(s, [&] {
                    View last;
                    if (s.rendered) {
                        last.size = s.lastSpec.render.size;
                        last.background = s.lastSpec.render.background;
                        last.azimuth = s.lastSpec.camera.azimuthDeg;
                        last.elevation = s.lastSpec.camera.elevationDeg;
                        last.zoom = s.lastSpec.camera.zoom;
                        last.targetMm = s.lastSpec.camera.targetMm;
                        last.viewUp = s.lastSpec.camera.viewUp;
                    }
                    return last;
                });
                io::Image image = renderViews(s, view, {view.azimuth}).front();
                std::vector<std::uint8_t> bytes;
                {
                    py::gil_scoped_release release;
                    // Opaque: the notebook shows the rendered background, not what lies
                    // behind a transparent one.
                    for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
                    bytes = pngBytes(image);
                }
                return py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
            },
            "PNG bytes of the scene as last rendered (else 512x512 from the front), opaque on "
            "the render's background: Jupyter shows a Scene as its picture.")
        .def(
            "save_preset",
            [](PyScene& s, const py::object& pathObject) {
                s.requireOpen();
                const fs::path path = pathFrom(pathObject, "save_preset");
                if (s.volume && s.volume->path.empty())
                    throw Error("save_preset: the volume was given as an array "
                                "(Volume.from_array or from_nibabel) and a preset names files; "
                                "save the volume as a file and load it with load_volume");
                if (s.labels && s.labels->path.empty())
                    throw Error("save_preset: the label map was given as an array "
                                "(LabelMap.from_array) and a preset names files; save it as a "
                                "file and load it with load_labels");
                for (std::size_t i = 0; i < s.overlays.size(); ++i)
                    if (s.overlays[i]->spec.data)
                        throw Error("save_preset: overlays[" + std::to_string(i) + "] (" +
                                    s.overlays[i]->source +
                                    ") holds its values in memory and a preset names files; "
                                    "save it as a file and give Overlay the path");
                io::checkOutputPath(path, {".json"}, "save_preset");
                const scene::SceneSpec current = s.currentSpec();
                scene::SceneSpec spec =
                    lockedRead(s, [&] { return s.rendered ? s.lastSpec : current; });
                spec.clip = current.clip;
                scene::savePreset(spec, path);
            },
            py::arg("path"), R"doc(
Write the scene as a preset (JSON, docs/presets.md) that `volclip render --preset PATH` and
Scene.from_preset load, with the camera, size and background of the last render() (else the
defaults). Written atomically. A preset names files, so a scene whose volume or label map was
made from an array, with a clip mesh given as arrays, or with an overlay whose values are in
memory (a nibabel image, an array, a Volume made from an array) cannot be saved: volclip.Error
says which (nothing is written).
)doc");
}

/// The scene's volume, labels, warnings and state; close, the with block and __repr__.
void addSceneAccess(SceneClass& sceneClass)
{
    sceneClass
        .def_property_readonly(
            "volume",
            [](PyScene& s) {
                s.requireOpen();
                if (s.volume) return s.volume;
                auto [volume, name] =
                    lockedRead(s, [&] { return std::pair(s.built.volume, s.built.volumeName); });
                return wrapVolume(std::move(volume), std::move(name));
            },
            "The scene's Volume.")
        .def_property_readonly(
            "labels",
            [](PyScene& s) -> py::object {
                s.requireOpen();
                if (s.labels) return py::cast(s.labels);
                auto l = lockedRead(s, [&]() -> std::shared_ptr<PyLabelMap> {
                    if (!s.built.labelMap) return nullptr;
                    auto copy = std::make_shared<PyLabelMap>();
                    copy->map = s.built.labelMap;
                    copy->table = s.built.labelTable;
                    copy->name = s.spec.labels.string();
                    copy->path = s.spec.labels;
                    return copy;
                });
                if (!l) return py::none();
                return py::cast(l);
            },
            "The scene's LabelMap, or None.")
        .def_property_readonly(
            "warnings",
            [](PyScene& s) {
                s.requireOpen();
                return lockedRead(s, [&] { return s.built.warnings; });
            },
            "What the build warned about (also issued as UserWarning).")
        .def_property_readonly(
            "overlays",
            [](PyScene& s) {
                s.requireOpen();
                return s.overlays;
            },
            "The Overlay objects of overlays=, in order (a new list; empty for a preset's "
            "scene, whose overlays are its file's).")
        .def_property_readonly(
            "closed", [](const PyScene& s) { return s.closed.load(); },
            "Whether close() was called.")
        .def(
            "close",
            [](PyScene& s) {
                py::gil_scoped_release release;
                s.close();
            },
            "Free the scene's GPU objects and built parts; every later use raises volclip.Error. "
            "Closing twice is fine.")
        .def(
            "__enter__",
            [](std::shared_ptr<PyScene> s) {
                s->requireOpen();
                return s;
            },
            "`with volclip.Scene(...) as scene:` closes the scene at the end of the block.")
        .def(
            "__exit__",
            [](PyScene& s, const py::args&) {
                py::gil_scoped_release release;
                s.close();
            },
            "Close the scene (see close()).")
        .def("__repr__", [](PyScene& s) {
            py::gil_scoped_release release;
            std::lock_guard lock(s.mutex);
            if (s.closed) return std::string("<volclip.Scene (closed)>");
            std::string text = "<volclip.Scene of " + s.built.volumeName;
            if (s.built.labelMap) text += " with labels";
            if (!s.built.clips.empty())
                text += ", " + std::to_string(s.built.clips.objects.size()) + " clip object(s)";
            if (!s.built.tags.empty()) text += ", tags";
            if (!s.built.fade.empty()) text += ", fade";
            // The spec's count: the overlays asked for, whatever the build made of them.
            if (!s.spec.overlays.empty())
                text += ", " + std::to_string(s.spec.overlays.size()) + " overlay(s)";
            return text + ">";
        });
}

} // namespace

void addScene(py::module_& m)
{
    SceneClass sceneClass(m, "Scene", R"doc(
A scene to render: a volume, optionally a label map, a transfer function, clip objects, tags and
fading, built by volclip's scene library as `volclip render` builds it (labels -> surface ->
distance field ...), once: renders with another camera rebuild nothing.

    scene = volclip.Scene(vol, labels, clips=[volclip.Clip.labels([37, 38], mode="probe")])
    rgba = scene.render(size=(512, 512), azimuth=60, elevation=20)

volume: a Volume, a nibabel image (read as Volume.from_nibabel reads it) or a path (str or
    os.PathLike, loaded with load_volume).
labels: a LabelMap, a nibabel image (LabelMap.from_nibabel) or a path (loaded with
    load_labels), for label clips, tags and fading.
tf: transfer function preset: mr-default, mr-brain, mr-translucent or mip; window, level:
    its intensity window (scanner units; default from the darkest voxel to the 99.9th
    percentile).
clips: a list of Clip (at most 4 objects and 6 planes). csg: for each clip object after the
    first, how it joins those before it: "union" (default), "intersection", "difference".
tags: a Tags; fade: a Fade.
overlays: a list of Overlay (at most 4; later ones drawn over earlier ones): statistical maps or
    second modalities in colour on the anatomy, each on its own grid.
step: sample distance in voxels; shading: gradient shading (default: the preset's).
clip_resolution: voxel techniques' clip volume resolution (0: the volume's grid); smooth:
    smoothing iterations of label surfaces; decimate: fraction of a label surface's triangles
    kept (0 automatic); surface_shading: light the cut face with the clip surface normal;
    clip_overlay: draw the clip meshes over the picture, "off" (default), "translucent" or
    "wireframe" (the old name overlay= still works, with a DeprecationWarning);
    peel_layers: depth-peel cap.
progress: progress(stage: str, fraction: float), called during the build (with the GIL); an
    exception it raises cancels the build and propagates.

The build runs without the GIL. Warnings of the build (a clip object outside the volume, ...)
are issued as UserWarning. Bad input raises volclip.Error with the command line's message,
naming the argument ("clips[1]: ..."). close() (or a `with` block) frees the GPU objects;
a closed scene raises volclip.Error "the scene is closed".
)doc");
    m.attr("_default_peel_layers") = render::kDefaultPeelLayers;
    m.def(
        "_render_band_pixels",
        [](std::int64_t pixels) { return renderBandPixels().exchange(pixels); }, py::arg("pixels"),
        "For the tests: GPU renders of more than 4 * pixels are drawn in bands of about that many "
        "pixels, with a check for Ctrl-C between them (0: never in bands). Returns the old value.");
    m.def(
        "_last_render_bands", [] { return lastRenderBands().load(); },
        "For the tests: the bands of rows the last GPU render drew (1: drawn whole).");
    addSceneConstruction(sceneClass);
    addSceneRendering(sceneClass);
    addSceneMovies(sceneClass);
    addSceneAccess(sceneClass);
}

} // namespace volclip::python
