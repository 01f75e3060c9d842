// volclip.Clip, volclip.Tags, volclip.Fade and volclip.Scene: a scene::SceneSpec with data in
// memory, built by the scene library and rendered by the ray caster (or the CPU reference).

#include "Bindings.h"

#include "volclip/gl/Context.h"
#include "volclip/io/Image.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/JsonFile.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/SceneGpu.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Shape.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <thread>

#include <unistd.h>

namespace volclip::python {

namespace {

template <class Enum>
Enum named(const std::string& text, const std::string& what)
{
    return scene::parseNamed<Enum>(text, what);
}

double finite(double value, const std::string& what)
{
    if (!std::isfinite(value)) throw Error(what + ": must be a finite number");
    return value;
}

std::string vectorText(const glm::dvec3& v)
{
    return scene::formatNumbers({v.x, v.y, v.z});
}

// ---------------------------------------------------------------------------------------------
// Clip

struct PyClip {
    enum class Kind { Labels, Mesh, Shape, Plane };
    Kind kind = Kind::Shape;
    LabelChoice labels;
    fs::path meshPath;
    std::shared_ptr<const io::Mesh> mesh; ///< given as arrays
    segmentation::Shape shape;
    render::ClipPlane plane;
    render::ClipTechnique technique = render::ClipTechnique::DepthPeel;
    render::ClipMode mode = render::ClipMode::Cut;
    glm::dvec3 translate{0.0};
    glm::dvec3 rotate{0.0};
    double scale = 1.0;

    bool moved() const
    {
        return translate != glm::dvec3(0.0) || rotate != glm::dvec3(0.0) || scale != 1.0;
    }
    std::string describe() const
    {
        switch (kind) {
        case Kind::Labels: {
            std::string text = "labels ";
            std::vector<std::string> parts;
            if (!labels.ids.empty()) parts.push_back(segmentation::formatLabelIds(labels.ids));
            for (const std::string& name : labels.names) parts.push_back(name);
            for (std::size_t i = 0; i < parts.size(); ++i) text += (i ? "," : "") + parts[i];
            return text;
        }
        case Kind::Mesh:
            return mesh ? "mesh of " + std::to_string(mesh->positions.size()) + " vertices, " +
                              std::to_string(mesh->triangles.size()) + " triangles"
                        : "mesh " + meshPath.string();
        case Kind::Shape: return shape.text();
        case Kind::Plane:
            return "plane " + vectorText(plane.pointWorld) + " normal " +
                   vectorText(plane.normalWorld);
        }
        return "?";
    }
};

std::shared_ptr<PyClip> clipOf(PyClip::Kind kind, const std::string& technique,
                               const std::string& mode)
{
    auto clip = std::make_shared<PyClip>();
    clip->kind = kind;
    clip->technique = named<render::ClipTechnique>(technique, "technique");
    clip->mode = named<render::ClipMode>(mode, "mode");
    return clip;
}

void requireMovable(const PyClip& clip)
{
    if (clip.kind == PyClip::Kind::Plane)
        throw Error("a clip plane has no transform: make another Clip.plane(point, normal)");
}

// ---------------------------------------------------------------------------------------------
// Tags and Fade

struct PyTags {
    LabelChoice labels;
    scene::Untagged untagged = scene::Untagged::Shown;
    scene::TagBoundaries boundaries = scene::TagBoundaries::Smooth;
    LabelChoice unclipped;
    float opacity = 1.0f;
    std::vector<std::pair<LabelChoice, render::TfPreset>> tfs;
    std::vector<std::pair<LabelChoice, glm::vec3>> colours;
    std::vector<std::pair<LabelChoice, float>> opacities;
    LabelChoice hidden;
};

struct PyFade {
    LabelChoice labels;
    float width = 15.0f;
    float context = 0.15f;
    int resolution = 128;
};

/// The entries of a dict {ids or name: value} in order.
template <class Value, class Convert>
std::vector<std::pair<LabelChoice, Value>> labelDict(const py::object& object,
                                                     const std::string& what, Convert convert)
{
    std::vector<std::pair<LabelChoice, Value>> out;
    if (object.is_none()) return out;
    if (!py::isinstance<py::dict>(object))
        throw py::type_error(what + ": expected a dict {label id, name or tuple of them: value}");
    for (const auto& [key, value] : py::reinterpret_borrow<py::dict>(object)) {
        LabelChoice labels = labelChoiceFrom(key, what, false);
        const std::string keyText = std::string(py::repr(key));
        out.emplace_back(std::move(labels), convert(value, what + "[" + keyText + "]"));
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Scene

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
    std::vector<std::size_t> objectClip; ///< clip.objects[i] is clips[objectClip[i]]
    std::vector<std::size_t> planeClip;  ///< clip.planes[i] is clips[planeClip[i]]

    std::unique_ptr<scene::SceneBuilder> builder = std::make_unique<scene::SceneBuilder>();
    std::optional<scene::SceneSpec> builtSpec;
    scene::Scene built;
    std::unique_ptr<render::RayCaster> rayCaster;
    bool uploaded = false;
    scene::SceneSpec lastSpec; ///< of the last render: what save_preset saves
    bool rendered = false;

    ~PyScene()
    {
        // Called with the GIL (a render never waits for it while it holds the GL mutex).
        if (rayCaster) {
            GlLock gl;
            rayCaster.reset();
        }
    }

    void requireOpen() const
    {
        if (closed) throw Error("the scene is closed");
    }

    /// The spec with the live clips' transform and mode.
    scene::SceneSpec currentSpec() const
    {
        scene::SceneSpec out = spec;
        if (!liveClips) return out;
        const PyClip* moved = nullptr;
        std::size_t movedIndex = 0;
        const PyClip* first = nullptr;
        std::size_t firstIndex = 0;
        for (std::size_t i = 0; i < clips.size(); ++i) {
            const PyClip& clip = *clips[i];
            if (clip.kind == PyClip::Kind::Plane) continue;
            if (!first) {
                first = &clip;
                firstIndex = i;
            } else if (clip.mode != first->mode) {
                throw Error("clips[" + std::to_string(i) + "]: mode " + nameOf(clip.mode) +
                            " differs from clips[" + std::to_string(firstIndex) + "]'s " +
                            nameOf(first->mode) + ": one scene clips in one mode");
            }
            if (!clip.moved()) continue;
            if (!moved) {
                moved = &clip;
                movedIndex = i;
            } else if (clip.translate != moved->translate || clip.rotate != moved->rotate ||
                       clip.scale != moved->scale) {
                throw Error("clips[" + std::to_string(i) + "]: its transform differs from clips[" +
                            std::to_string(movedIndex) +
                            "]'s: the clip objects of a scene move together (one transform about "
                            "their common centre); set it on one clip, or the same on all");
            }
        }
        if (first) out.clip.mode = first->mode;
        if (moved) {
            out.clip.translateMm = moved->translate;
            out.clip.rotateDeg = moved->rotate;
            out.clip.scale = moved->scale;
        } else {
            out.clip.translateMm = glm::dvec3(0.0);
            out.clip.rotateDeg = glm::dvec3(0.0);
            out.clip.scale = 1.0;
        }
        return out;
    }

    /// "clip.objects[1].labels" -> "clips[2].labels": a spec field as the Python call names it.
    std::string pythonField(const std::string& field) const
    {
        for (const auto& [prefix, map] : {std::pair{std::string("clip.objects"), &objectClip},
                                          std::pair{std::string("clip.planes"), &planeClip}}) {
            if (field.compare(0, prefix.size(), prefix) != 0) continue;
            std::string rest = field.substr(prefix.size());
            if (liveClips && rest.size() > 2 && rest[0] == '[') {
                const std::size_t close = rest.find(']');
                const std::size_t index = std::stoul(rest.substr(1, close - 1));
                if (index < map->size())
                    return "clips[" + std::to_string((*map)[index]) + "]" + rest.substr(close + 1);
            }
            return liveClips ? "clips" + rest : field;
        }
        if (field == "transfer_function.window") return "window/level";
        return field;
    }

    /// Build what `next` needs unless the last build made it (camera and render settings
    /// aside). Without the GIL, with the scene's mutex.
    void ensureBuilt(const scene::SceneSpec& next, const scene::Progress& progress)
    {
        scene::SceneSpec a = next, b = builtSpec.value_or(scene::SceneSpec{});
        a.camera = b.camera = {};
        a.render = b.render = {};
        if (builtSpec && a == b) return;
        try {
            built = builder->build(next, inputs, progress);
        } catch (const scene::SpecError& e) {
            throw Error(pythonField(e.field()) + ": " + e.problem());
        }
        builtSpec = next;
        uploaded = false;
    }

    /// The built scene's camera and settings for a spec of the same build: what the builder
    /// sets from the camera and render parts.
    void applyView(const scene::SceneSpec& next)
    {
        try {
            built.camera = scene::cameraFor(next.camera, built.volume->grid);
        } catch (const scene::SpecError& e) {
            throw Error(pythonField(e.field()) + ": " + e.problem());
        }
        built.settings.size = next.render.size;
        built.settings.stepVoxels = next.render.stepVoxels;
        built.settings.shading = next.render.shading.value_or(built.tf.shading);
        built.settings.background = next.render.background;
        built.settings.opacityInAlpha = true;
    }

    /// Render with the GL context or the reference. Without the GIL, with the scene's mutex.
    io::Image renderNow(bool gpu, bool& peelCapReached, std::vector<std::string>& uploadWarnings)
    {
        if (!gpu)
            return reference::renderReference(*built.volume, built.tf, built.camera, built.settings,
                                              built.clips, built.tags, built.fade);
        GlLock gl;
        if (!rayCaster) {
            rayCaster = std::make_unique<render::RayCaster>(*built.volume);
            uploadWarnings = rayCaster->warnings();
            uploaded = false;
        }
        if (!uploaded) {
            scene::uploadScene(*rayCaster, built);
            uploaded = true;
        }
        io::Image image = rayCaster->render(built.camera, built.settings);
        peelCapReached = peelCapReached || rayCaster->clipPeelCapReached();
        return image;
    }

    void close()
    {
        std::lock_guard lock(mutex);
        if (rayCaster) {
            GlLock gl;
            rayCaster.reset();
        }
        builder.reset();
        built = {};
        inputs = {};
        closed = true;
    }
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

/// Rethrow what a build threw, as Python should see it: the progress callback's exception when
/// it cancelled the build.
[[noreturn]] void rethrowBuildError(ProgressBridge& bridge)
{
    try {
        throw;
    } catch (const scene::Cancelled&) {
        bridge.rethrowIfFailed();
        throw std::runtime_error("the build was cancelled");
    }
}

py::array imageArray(const io::Image& image)
{
    py::array_t<std::uint8_t> out(
        {py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(4)});
    std::memcpy(out.mutable_data(), image.rgba.data(), image.rgba.size());
    return out;
}

/// The camera and render settings of a render() call laid over the scene's spec.
struct View {
    glm::ivec2 size{512, 512};
    double azimuth = 0.0;
    double elevation = 0.0;
    double zoom = 1.0;
    glm::vec3 background{0.0f};
    bool gpu = true;
};

View viewFrom(const py::object& size, double azimuth, double elevation, double zoom,
              const py::object& background, const std::string& renderer)
{
    View view;
    if (py::isinstance<py::str>(size)) {
        view.size = scene::parseSize(size.cast<std::string>(), "size");
    } else {
        std::vector<long long> wh;
        try {
            wh = size.cast<std::vector<long long>>();
        } catch (const py::cast_error&) {
            throw py::type_error("size: expected (width, height)");
        }
        if (wh.size() != 2) throw Error("size: expected (width, height)");
        if (wh[0] < 1 || wh[1] < 1 || wh[0] > 16384 || wh[1] > 16384)
            throw Error("size (" + std::to_string(wh[0]) + ", " + std::to_string(wh[1]) +
                        "): width and height must be between 1 and 16384");
        view.size = {int(wh[0]), int(wh[1])};
    }
    view.azimuth = finite(azimuth, "azimuth");
    view.elevation = finite(elevation, "elevation");
    if (view.elevation < -90.0 || view.elevation > 90.0)
        throw Error("elevation " + scene::formatNumbers({elevation}) + ": must be in -90..90");
    view.zoom = finite(zoom, "zoom");
    if (!(view.zoom > 0.0)) throw Error("zoom " + scene::formatNumbers({zoom}) + ": must be > 0");
    view.background = colourFrom(background, "background");
    if (renderer == "gpu")
        view.gpu = true;
    else if (renderer == "reference")
        view.gpu = false;
    else
        throw Error("renderer " + renderer + ": expected one of gpu, reference");
    return view;
}

void applyViewToSpec(const View& view, scene::SceneSpec& spec)
{
    spec.render.size = view.size;
    spec.render.background = view.background;
    spec.camera.azimuthDeg = view.azimuth;
    spec.camera.elevationDeg = view.elevation;
    spec.camera.zoom = view.zoom;
}

void warnAll(const std::vector<std::string>& warnings)
{
    warnHeld();
    for (const std::string& warning : warnings)
        if (PyErr_WarnEx(PyExc_UserWarning, oneLine(warning).c_str(), 2) < 0)
            throw py::error_already_set();
}

/// Build a new scene's first scene (with the progress callback), then warn.
void buildFirst(PyScene& s, const py::object& progress)
{
    ProgressBridge bridge(progress);
    std::vector<std::string> warnings;
    try {
        py::gil_scoped_release release;
        std::lock_guard lock(s.mutex);
        const scene::SceneSpec spec = s.currentSpec();
        s.ensureBuilt(spec, bridge.progress());
        s.lastSpec = spec;
        warnings = s.built.warnings;
    } catch (...) {
        rethrowBuildError(bridge);
    }
    warnAll(warnings);
}

/// Render the views at `azimuths`, under the scene's mutex. With `perFrame`, each frame is
/// handed to it as soon as it is rendered (with the GIL, the mutex still held: every path takes
/// the mutex without the GIL, so this cannot deadlock) and none is returned.
std::vector<io::Image> renderViews(PyScene& s, const View& view,
                                   const std::vector<double>& azimuths,
                                   const std::function<void(const io::Image&)>& perFrame = {})
{
    s.requireOpen();
    scene::SceneSpec spec = s.currentSpec();
    applyViewToSpec(view, spec);
    std::vector<io::Image> images;
    bool peelCap = false;
    std::vector<std::string> uploadWarnings;
    int maxPeelLayers = 0;
    {
        py::gil_scoped_release release;
        std::lock_guard lock(s.mutex);
        s.requireOpen();
        s.ensureBuilt(spec, {});
        for (double azimuth : azimuths) {
            spec.camera.azimuthDeg = azimuth;
            s.applyView(spec);
            io::Image image = s.renderNow(view.gpu, peelCap, uploadWarnings);
            if (perFrame) {
                py::gil_scoped_acquire acquire;
                perFrame(image);
            } else {
                images.push_back(std::move(image));
            }
        }
        s.lastSpec = spec;
        s.rendered = true;
        maxPeelLayers = s.built.clips.maxPeelLayers;
    }
    warnAll(uploadWarnings);
    if (peelCap)
        warnAll({"depth-peel stopped at its cap of " + std::to_string(maxPeelLayers) +
                 " layers; raise peel_layers for exact clipping"});
    return images;
}

std::vector<std::uint8_t> pngBytes(const io::Image& image)
{
    static std::atomic<int> counter{0};
    const fs::path file =
        fs::temp_directory_path() / ("volclip-" + std::to_string(::getpid()) + "-" +
                                     std::to_string(counter.fetch_add(1)) + ".png");
    io::writePng(image, file);
    std::ifstream in(file, std::ios::binary);
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                    std::istreambuf_iterator<char>());
    std::error_code error;
    fs::remove(file, error);
    return bytes;
}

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

} // namespace

void addScene(py::module_& m)
{
    // ------------------------------------------------------------------------------ Clip
    py::class_<PyClip, std::shared_ptr<PyClip>> clip(m, "Clip", R"doc(
A clip object: labels of the scene's label map, a closed mesh, an analytic shape (sphere, box,
cylinder), or a clip plane. Make one with the static methods; give a list of them to Scene.

technique: depth-single, depth-pair, depth-peel (default; exact for any closed mesh),
    voxel-binary or voxel-distance (docs/clipping.md).
mode: "cut" removes the object's region, "probe" keeps only it. The clips of one scene share
    one mode.
translate, rotate, scale: the affine clip transform (mm; degrees about x, then y, then z; a
    factor), about the centre of the scene's clip objects, applied without re-meshing. The clip
    objects of a scene move together: set the transform on one of them (or the same on all).
    A scene reads them at each render, so changing them moves the clip of an existing scene.
)doc");
    clip.def_static(
            "labels",
            [](const py::object& labels, const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Labels, technique, mode);
                c->labels = labelChoiceFrom(labels, "Clip.labels", false);
                if (c->labels.empty()) throw Error("Clip.labels: no labels given");
                return c;
            },
            py::arg("labels"), py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            R"doc(
The smoothed surface of labels of the scene's label map: ids ([37, 38]) or names of its table
(["Hippocampus_L"]), resolved when the Scene is made.
)doc")
        .def_static(
            "mesh",
            [](const py::object& source, const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Mesh, technique, mode);
                if (isPathLike(source)) {
                    c->meshPath = pathFrom(source, "Clip.mesh");
                    requireExists(c->meshPath);
                    return c;
                }
                if (!py::isinstance<py::sequence>(source) || py::len(source) != 2)
                    throw py::type_error(
                        "Clip.mesh: expected a mesh file or (vertices, faces) arrays");
                const py::sequence pair = source.cast<py::sequence>();
                io::Mesh mesh = meshFromArrays(pair[0], pair[1]);
                segmentation::requireClosedManifold(mesh, "Clip.mesh");
                c->mesh = std::make_shared<const io::Mesh>(std::move(mesh));
                return c;
            },
            py::arg("mesh"), py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            R"doc(
A closed, 2-manifold triangle mesh in world mm: a file (.stl, .obj, .ply, .off) or a tuple
(vertices (N, 3), faces (M, 3) of vertex indices), such as volclip.mesh returns. A mesh with
holes raises volclip.Error (for a file, when the Scene is made).
)doc")
        .def_static(
            "sphere",
            [](const py::object& centre, double radius, const std::string& technique,
               const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Sphere;
                c->shape.centre = vectorFrom(centre, "Clip.sphere centre");
                if (!(std::isfinite(radius) && radius > 0.0))
                    throw Error("Clip.sphere radius: must be > 0");
                c->shape.radiusMm = radius;
                return c;
            },
            py::arg("centre"), py::arg("radius"), py::arg("technique") = "depth-peel",
            py::arg("mode") = "cut", "A sphere: centre (x, y, z) and radius, world mm.")
        .def_static(
            "box",
            [](const py::object& lo, const py::object& hi, const std::string& technique,
               const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Box;
                c->shape.boxMin = vectorFrom(lo, "Clip.box lo");
                c->shape.boxMax = vectorFrom(hi, "Clip.box hi");
                if (glm::any(glm::greaterThanEqual(c->shape.boxMin, c->shape.boxMax)))
                    throw Error("Clip.box: lo " + vectorText(c->shape.boxMin) +
                                " must be below hi " + vectorText(c->shape.boxMax) +
                                " along every axis");
                return c;
            },
            py::arg("lo"), py::arg("hi"), py::arg("technique") = "depth-peel",
            py::arg("mode") = "cut", "An axis-aligned box from corner lo to corner hi, world mm.")
        .def_static(
            "cylinder",
            [](const py::object& centre, double radius, const py::object& axis,
               const std::string& technique, const std::string& mode) {
                auto c = clipOf(PyClip::Kind::Shape, technique, mode);
                c->shape.kind = segmentation::Shape::Kind::Cylinder;
                c->shape.centre = vectorFrom(centre, "Clip.cylinder centre");
                if (!(std::isfinite(radius) && radius > 0.0))
                    throw Error("Clip.cylinder radius: must be > 0");
                c->shape.radiusMm = radius;
                int a = -1;
                if (py::isinstance<py::str>(axis)) {
                    const std::string text = axis.cast<std::string>();
                    a = text == "x" ? 0 : text == "y" ? 1 : text == "z" ? 2 : -1;
                } else if (PyIndex_Check(axis.ptr())) {
                    int overflow = 0;
                    const long long v = PyLong_AsLongLongAndOverflow(axis.ptr(), &overflow);
                    if (v == -1 && PyErr_Occurred()) throw py::error_already_set();
                    a = !overflow && v >= 0 && v <= 2 ? int(v) : -1;
                } else {
                    throw py::type_error("Clip.cylinder axis: expected \"x\", \"y\" or \"z\"");
                }
                if (a < 0)
                    throw Error("Clip.cylinder axis: expected \"x\", \"y\" or \"z\" (or 0, 1, 2)");
                c->shape.axis = a;
                return c;
            },
            py::arg("centre"), py::arg("radius"), py::arg("axis") = "z",
            py::arg("technique") = "depth-peel", py::arg("mode") = "cut",
            "An infinite cylinder along axis \"x\", \"y\" or \"z\" through centre, world mm.")
        .def_static(
            "plane",
            [](const py::object& point, const py::object& normal) {
                auto c = std::make_shared<PyClip>();
                c->kind = PyClip::Kind::Plane;
                c->plane.pointWorld = vectorFrom(point, "Clip.plane point");
                c->plane.normalWorld = vectorFrom(normal, "Clip.plane normal");
                if (glm::length(c->plane.normalWorld) == 0.0)
                    throw Error("Clip.plane normal: must not be zero");
                return c;
            },
            py::arg("point"), py::arg("normal"), R"doc(
A clip plane through point (world mm): the side the normal points to is kept, the other cut
away, whatever the mode and the other clips (at most 6 planes per scene).
)doc")
        .def_property_readonly(
            "kind",
            [](const PyClip& c) {
                static const char* names[] = {"labels", "mesh", "shape", "plane"};
                return std::string(names[int(c.kind)]);
            },
            "\"labels\", \"mesh\", \"shape\" or \"plane\".")
        .def_property(
            "technique", [](const PyClip& c) { return std::string(nameOf(c.technique)); },
            [](PyClip& c, const std::string& t) {
                c.technique = named<render::ClipTechnique>(t, "technique");
            },
            "The clip technique (a scene takes it when made).")
        .def_property(
            "mode", [](const PyClip& c) { return std::string(nameOf(c.mode)); },
            [](PyClip& c, const std::string& t) { c.mode = named<render::ClipMode>(t, "mode"); },
            "\"cut\" or \"probe\" (read at each render).")
        .def_property(
            "translate",
            [](const PyClip& c) {
                return py::make_tuple(c.translate.x, c.translate.y, c.translate.z);
            },
            [](PyClip& c, const py::object& v) {
                requireMovable(c);
                c.translate = vectorFrom(v, "translate");
            },
            "(x, y, z) mm the clip object is moved by.")
        .def_property(
            "rotate",
            [](const PyClip& c) { return py::make_tuple(c.rotate.x, c.rotate.y, c.rotate.z); },
            [](PyClip& c, const py::object& v) {
                requireMovable(c);
                c.rotate = vectorFrom(v, "rotate");
            },
            "(ax, ay, az) degrees, about x, then y, then z, about the clip objects' centre.")
        .def_property(
            "scale", [](const PyClip& c) { return c.scale; },
            [](PyClip& c, double v) {
                requireMovable(c);
                if (!(std::isfinite(v) && v > 0.0)) throw Error("scale: must be > 0");
                c.scale = v;
            },
            "A factor > 0 about the clip objects' centre.")
        .def("__repr__", [](const PyClip& c) {
            std::string text = "<volclip.Clip " + c.describe();
            if (c.kind != PyClip::Kind::Plane)
                text += std::string(", ") + nameOf(c.technique) + ", " + nameOf(c.mode);
            if (c.moved())
                text += ", translate " + vectorText(c.translate) + ", rotate " +
                        vectorText(c.rotate) + ", scale " + scene::formatNumbers({c.scale});
            return text + ">";
        });

    // ------------------------------------------------------------------------------ Tags
    py::class_<PyTags, std::shared_ptr<PyTags>>(m, "Tags", R"doc(
Volume tagging (paper section 7): each tagged label gets a transfer function of its own,
by default the base one tinted by the label's colour (its table's, else a palette).

labels: "all" (every label of the map) or ids/names to tag.
untagged: "shown" (with the base transfer function) or "hidden".
colours: {id: (r, g, b) in 0..1 or "#rrggbb"}: the tint of some tags.
transfer_functions: {id: "mr-translucent"}: a transfer function preset of their own.
unclipped: tagged labels the clip objects leave alone.
boundaries: "smooth" (a trilinear vote) or "nearest".
opacity: opacity scale of every tag; opacities: {id: scale} for some.
hidden: tagged labels not shown.
A key of the dicts may also be a name, or a tuple of ids.
)doc")
        .def(py::init([](const py::object& labels, const std::string& untagged,
                         const py::object& colours, const py::object& tfs,
                         const py::object& unclipped, const std::string& boundaries, double opacity,
                         const py::object& opacities, const py::object& hidden) {
                 auto t = std::make_shared<PyTags>();
                 t->labels = labelChoiceFrom(labels, "Tags labels", true);
                 t->untagged = named<scene::Untagged>(untagged, "Tags untagged");
                 t->boundaries = named<scene::TagBoundaries>(boundaries, "Tags boundaries");
                 t->unclipped = labelChoiceFrom(unclipped, "Tags unclipped", false);
                 if (!(std::isfinite(opacity) && opacity >= 0.0 && opacity <= 10.0))
                     throw Error("Tags opacity: must be 0..10");
                 t->opacity = float(opacity);
                 t->colours = labelDict<glm::vec3>(colours, "Tags colours", colourFrom);
                 t->tfs = labelDict<render::TfPreset>(
                     tfs, "Tags transfer_functions", [](const py::handle& v, const std::string& w) {
                         if (!py::isinstance<py::str>(v))
                             throw py::type_error(w + ": expected a transfer function name");
                         return named<render::TfPreset>(v.cast<std::string>(), w);
                     });
                 t->opacities = labelDict<float>(
                     opacities, "Tags opacities", [](const py::handle& v, const std::string& w) {
                         if (!PyFloat_Check(v.ptr()) && !PyIndex_Check(v.ptr()) &&
                             !py::hasattr(v, "__float__"))
                             throw py::type_error(w + ": expected a number, got " +
                                                  std::string(py::repr(v)));
                         const double o = v.cast<double>();
                         if (!(std::isfinite(o) && o >= 0.0 && o <= 10.0))
                             throw Error(w + ": must be 0..10");
                         return float(o);
                     });
                 t->hidden = labelChoiceFrom(hidden, "Tags hidden", false);
                 return t;
             }),
             py::arg("labels") = "all", py::arg("untagged") = "shown",
             py::arg("colours") = py::none(), py::arg("transfer_functions") = py::none(),
             py::arg("unclipped") = py::none(), py::arg("boundaries") = "smooth",
             py::arg("opacity") = 1.0, py::arg("opacities") = py::none(),
             py::arg("hidden") = py::none());

    // ------------------------------------------------------------------------------ Fade
    py::class_<PyFade, std::shared_ptr<PyFade>>(m, "Fade", R"doc(
Smooth fading, focus + context (paper section 7): samples inside the focus labels keep their
opacity; outside, it falls smoothly to `context` over `width` mm.

labels: ids or names of the focus. resolution: voxels along the fade field's longest side.
)doc")
        .def(py::init([](const py::object& labels, double width, double context, int resolution) {
                 auto f = std::make_shared<PyFade>();
                 f->labels = labelChoiceFrom(labels, "Fade labels", false);
                 if (f->labels.empty()) throw Error("Fade labels: no labels given");
                 if (!(std::isfinite(width) && width >= 0.1 && width <= 500.0))
                     throw Error("Fade width " + scene::formatNumbers({width}) +
                                 ": must be 0.1..500 mm");
                 if (!(std::isfinite(context) && context >= 0.0 && context <= 1.0))
                     throw Error("Fade context " + scene::formatNumbers({context}) +
                                 ": must be 0..1");
                 if (resolution < 4 || resolution > 1024)
                     throw Error("Fade resolution " + std::to_string(resolution) +
                                 ": must be 4..1024");
                 f->width = float(width);
                 f->context = float(context);
                 f->resolution = resolution;
                 return f;
             }),
             py::arg("labels"), py::arg("width") = 15.0, py::arg("context") = 0.15,
             py::arg("resolution") = 128);

    // ------------------------------------------------------------------------------ Scene
    py::class_<PyScene, std::shared_ptr<PyScene>> sceneClass(m, "Scene", R"doc(
A scene to render: a volume, optionally a label map, a transfer function, clip objects, tags and
fading, built by volclip's scene library as `volclip render` builds it (labels -> surface ->
distance field ...), once: renders with another camera rebuild nothing.

    scene = volclip.Scene(vol, labels, clips=[volclip.Clip.labels([37, 38], mode="probe")])
    rgba = scene.render(size=(512, 512), azimuth=60, elevation=20)

volume: a Volume (or a path, loaded with load_volume).
labels: a LabelMap (or a path, loaded with load_labels), for label clips, tags and fading.
tf: transfer function preset: mr-default, mr-brain, mr-translucent or mip; window, level:
    its intensity window (scanner units; default from the darkest voxel to the 99.9th
    percentile).
clips: a list of Clip (at most 4 objects and 6 planes). csg: for each clip object after the
    first, how it joins those before it: "union" (default), "intersection", "difference".
tags: a Tags; fade: a Fade.
step: sample distance in voxels; shading: gradient shading (default: the preset's).
clip_resolution: voxel techniques' clip volume resolution (0: the volume's grid); smooth:
    smoothing iterations of label surfaces; decimate: fraction of a label surface's triangles
    kept (0 automatic); surface_shading: light the cut face with the clip surface normal;
    overlay: "off", "translucent" or "wireframe" clip meshes; peel_layers: depth-peel cap.
progress: progress(stage: str, fraction: float), called during the build (with the GIL); an
    exception it raises cancels the build and propagates.

The build runs without the GIL. Warnings of the build (a clip object outside the volume, ...)
are issued as UserWarning. Bad input raises volclip.Error with the command line's message,
naming the argument ("clips[1]: ..."). close() (or a `with` block) frees the GPU objects;
a closed scene raises volclip.Error "the scene is closed".
)doc");
    sceneClass
        .def(py::init([](const py::object& volumeObject, const py::object& labelsObject,
                         const std::string& tf, const py::object& clipsObject,
                         const py::object& csgObject, const py::object& tagsObject,
                         const py::object& fadeObject, std::optional<double> window,
                         std::optional<double> level, double step, std::optional<bool> shading,
                         int clipResolution, int smooth, double decimate, bool surfaceShading,
                         const std::string& overlay, int peelLayers, const py::object& progress) {
                 auto s = std::make_shared<PyScene>();
                 s->volume = volumeArgument(volumeObject);
                 s->labels = labelsArgument(labelsObject);
                 s->inputs.volume = s->volume->volume;
                 s->inputs.volumeName = s->volume->name;
                 if (s->labels) {
                     s->inputs.labels = s->labels->map;
                     s->inputs.labelTable = s->labels->table;
                     s->inputs.labelsName = s->labels->name;
                 }
                 const std::optional<io::LabelTable> table =
                     s->labels ? s->labels->table : std::nullopt;
                 const std::string labelsName = s->labels ? s->labels->name : "(no label map)";
                 scene::SceneSpec& spec = s->spec;
                 // The spec names the files for save_preset; the builder reads the inputs.
                 spec.volume = s->volume->path;
                 spec.frame = s->volume->frame;
                 spec.series = s->volume->series;
                 if (s->labels) {
                     spec.labels = s->labels->path;
                     spec.labelTable = s->labels->tablePath;
                 }
                 spec.tf.preset = named<render::TfPreset>(tf, "tf");
                 if (window && !(std::isfinite(*window) && *window > 0.0))
                     throw Error("window: must be > 0");
                 if (level && !std::isfinite(*level)) throw Error("level: must be finite");
                 spec.tf.window = window;
                 spec.tf.level = level;
                 if (!(std::isfinite(step) && step >= 0.01 && step <= 8.0))
                     throw Error("step " + scene::formatNumbers({step}) + ": must be 0.01..8");
                 spec.render.stepVoxels = float(step);
                 spec.render.shading = shading;

                 // Clips.
                 s->liveClips = true;
                 if (!clipsObject.is_none()) {
                     if (py::isinstance<PyClip>(clipsObject)) {
                         s->clips.push_back(clipsObject.cast<std::shared_ptr<PyClip>>());
                     } else {
                         if (!py::isinstance<py::iterable>(clipsObject))
                             throw py::type_error("clips: expected a list of volclip.Clip");
                         for (const py::handle item : clipsObject) {
                             if (!py::isinstance<PyClip>(item))
                                 throw py::type_error(
                                     "clips: expected a list of volclip.Clip, got " +
                                     py::repr(item).cast<std::string>());
                             s->clips.push_back(item.cast<std::shared_ptr<PyClip>>());
                         }
                     }
                 }
                 for (std::size_t i = 0; i < s->clips.size(); ++i) {
                     const PyClip& c = *s->clips[i];
                     const std::string what = "clips[" + std::to_string(i) + "]";
                     scene::ClipObjectSpec object;
                     switch (c.kind) {
                     case PyClip::Kind::Plane:
                         spec.clip.planes.push_back(c.plane);
                         s->planeClip.push_back(i);
                         continue;
                     case PyClip::Kind::Labels:
                         if (!s->labels)
                             throw Error(what + ": clip objects of labels need a label map "
                                                "(labels=)");
                         object = scene::ClipObjectSpec::ofLabels(
                             resolveLabels(c.labels, table, labelsName, what));
                         break;
                     case PyClip::Kind::Mesh:
                         object = c.mesh ? scene::ClipObjectSpec::ofMesh(c.mesh, "array " + what)
                                         : scene::ClipObjectSpec::ofMesh(c.meshPath);
                         break;
                     case PyClip::Kind::Shape:
                         object = scene::ClipObjectSpec::ofShape(c.shape);
                         break;
                     }
                     object.technique = c.technique;
                     spec.clip.objects.push_back(object);
                     s->objectClip.push_back(i);
                 }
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
                         spec.clip.objects[i + 1].operation =
                             named<render::ClipOperation>(csg[i], "csg");
                 }
                 if (clipResolution < 0 || clipResolution > 1024)
                     throw Error("clip_resolution: must be 0..1024");
                 spec.clip.resolution = clipResolution;
                 if (smooth < 0 || smooth > 1000) throw Error("smooth: must be 0..1000");
                 spec.clip.smoothIterations = smooth;
                 if (!(decimate == 0.0 || (decimate >= 0.001 && decimate <= 1.0)))
                     throw Error("decimate: must be 0 (automatic) or 0.001..1");
                 spec.clip.decimate = decimate;
                 spec.clip.surfaceShading = surfaceShading;
                 spec.clip.overlay = named<scene::OverlayStyle>(overlay, "overlay");
                 if (peelLayers < 2 || peelLayers > 64) throw Error("peel_layers: must be 2..64");
                 spec.clip.peelLayers = peelLayers;

                 // Tags and fading.
                 if (!tagsObject.is_none()) {
                     if (!py::isinstance<PyTags>(tagsObject))
                         throw py::type_error("tags: expected a volclip.Tags");
                     const PyTags& t = *tagsObject.cast<std::shared_ptr<PyTags>>();
                     if (!s->labels) throw Error("tags: tags need a label map (labels=)");
                     scene::TagSpec& tags = spec.tags;
                     tags.enabled = true;
                     if (!t.labels.all)
                         tags.labels = resolveLabels(t.labels, table, labelsName, "Tags labels");
                     tags.untagged = t.untagged;
                     tags.boundaries = t.boundaries;
                     tags.unclipped =
                         resolveLabels(t.unclipped, table, labelsName, "Tags unclipped");
                     tags.opacity = t.opacity;
                     for (const auto& [which, preset] : t.tfs) {
                         scene::TagStyleSpec style;
                         style.labels =
                             resolveLabels(which, table, labelsName, "Tags transfer_functions");
                         style.tf.emplace();
                         style.tf->preset = preset;
                         tags.styles.push_back(style);
                     }
                     for (const auto& [which, colour] : t.colours) {
                         scene::TagStyleSpec style;
                         style.labels = resolveLabels(which, table, labelsName, "Tags colours");
                         style.colour = colour;
                         tags.styles.push_back(style);
                     }
                     for (const auto& [which, opacity] : t.opacities) {
                         scene::TagStyleSpec style;
                         style.labels = resolveLabels(which, table, labelsName, "Tags opacities");
                         style.opacity = opacity;
                         tags.styles.push_back(style);
                     }
                     if (!t.hidden.empty()) {
                         scene::TagStyleSpec style;
                         style.labels = resolveLabels(t.hidden, table, labelsName, "Tags hidden");
                         style.visible = false;
                         tags.styles.push_back(style);
                     }
                 }
                 if (!fadeObject.is_none()) {
                     if (!py::isinstance<PyFade>(fadeObject))
                         throw py::type_error("fade: expected a volclip.Fade");
                     const PyFade& f = *fadeObject.cast<std::shared_ptr<PyFade>>();
                     if (!s->labels) throw Error("fade: fading needs a label map (labels=)");
                     spec.fade.labels = resolveLabels(f.labels, table, labelsName, "Fade labels");
                     spec.fade.widthMm = f.width;
                     spec.fade.context = f.context;
                     spec.fade.resolution = f.resolution;
                 }
                 buildFirst(*s, progress);
                 return s;
             }),
             py::arg("volume"), py::arg("labels") = py::none(), py::arg("tf") = "mr-default",
             py::arg("clips") = py::none(), py::arg("csg") = py::none(),
             py::arg("tags") = py::none(), py::arg("fade") = py::none(), py::kw_only(),
             py::arg("window") = py::none(), py::arg("level") = py::none(), py::arg("step") = 0.5,
             py::arg("shading") = py::none(), py::arg("clip_resolution") = 0,
             py::arg("smooth") = 20, py::arg("decimate") = 0.0, py::arg("surface_shading") = true,
             py::arg("overlay") = "off", py::arg("peel_layers") = render::kDefaultPeelLayers,
             py::arg("progress") = py::none())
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
                s->liveClips = false;
                buildFirst(*s, progress);
                return s;
            },
            py::arg("preset"), py::arg("progress") = py::none(), R"doc(
The scene of a preset (docs/presets.md): a JSON file, or the name of a shipped one
(hippocampi-probe, left-hemisphere-cut, frontal-lobe-cut, hippocampi-focus-context). Its
files are read as `volclip render --preset` reads them. render() takes the camera and size
given to it, not the preset's (the preset's are the defaults of the CLI only).
)doc")
        .def(
            "render",
            [](PyScene& s, const py::object& size, double azimuth, double elevation, double zoom,
               const py::object& background, const std::string& renderer) {
                const View view = viewFrom(size, azimuth, elevation, zoom, background, renderer);
                return imageArray(renderViews(s, view, {view.azimuth}).front());
            },
            py::arg("size") = py::make_tuple(512, 512), py::arg("azimuth") = 0.0,
            py::arg("elevation") = 0.0, py::arg("zoom") = 1.0,
            py::arg("background") = py::make_tuple(0.0, 0.0, 0.0), py::arg("renderer") = "gpu",
            R"doc(
Render the scene; returns a new numpy uint8 array (height, width, 4): RGB as the PNG
`volclip render` writes for the same scene, background and size, and A the accumulated
opacity.

size: (width, height), each 1..16384 (or "512x512"). azimuth, elevation (-90..90): degrees of
the orbit camera about the volume's centre (azimuth 0 looks from the front); zoom > 0.
background: (r, g, b) in 0..1 or "#rrggbb".
renderer: "gpu" (the ray caster, on the module's one headless EGL context) or "reference"
(the CPU reference renderer: slow, for checks).

Runs without the GIL; renders from several threads take turns on the one context.
)doc")
        .def(
            "render_turntable",
            [](PyScene& s, int n, const py::object& size, double elevation, double zoom,
               const py::object& background, const std::string& renderer) {
                if (n < 1 || n > 36000)
                    throw Error("n " + std::to_string(n) + ": must be 1..36000");
                const View view = viewFrom(size, 0.0, elevation, zoom, background, renderer);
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
            py::arg("renderer") = "gpu", R"doc(
n frames of a turntable, frame k at azimuth k * 360 / n: a list of arrays as render() returns.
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
                    }
                    return last;
                });
                const io::Image image = renderViews(s, view, {view.azimuth}).front();
                std::vector<std::uint8_t> bytes;
                {
                    py::gil_scoped_release release;
                    bytes = pngBytes(image);
                }
                return py::bytes(reinterpret_cast<const char*>(bytes.data()), bytes.size());
            },
            "PNG bytes of the scene as last rendered (else 512x512 from the front): Jupyter "
            "shows a Scene as its picture.")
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
                io::checkOutputPath(path, {".json"}, "save_preset");
                const scene::SceneSpec current = s.currentSpec();
                scene::SceneSpec spec =
                    lockedRead(s, [&] { return s.rendered ? s.lastSpec : current; });
                spec.clip = current.clip;
                scene::writeJsonFile(path, scene::presetJson(spec, path));
            },
            py::arg("path"), R"doc(
Write the scene as a preset (JSON, docs/presets.md) that `volclip render --preset PATH` and
Scene.from_preset load, with the camera, size and background of the last render() (else the
defaults). Written atomically. A preset names files, so a scene whose volume or label map was
made from an array, or with a clip mesh given as arrays, cannot be saved: volclip.Error says
which (nothing is written).
)doc")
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
            return text + ">";
        });
}

} // namespace volclip::python
