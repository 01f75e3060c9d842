#include "PyScene.h"

#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/scene/SceneGpu.h"
#include "volclip/scene/Text.h"

#include <cstring>
#include <fstream>
#include <iterator>

#include <unistd.h>

namespace volclip::python {

PyScene::~PyScene()
{
    if (rayCaster) {
        // Called with the GIL, which a banded render takes between its bands while it holds
        // the GL mutex: wait for the mutex without it.
        std::optional<py::gil_scoped_release> release;
        if (PyGILState_Check()) release.emplace();
        GlLock gl;
        rayCaster.reset();
    }
}

std::atomic<int>& lastRenderBands()
{
    static std::atomic<int> bands{0};
    return bands;
}

std::atomic<std::int64_t>& renderBandPixels()
{
    // llvmpipe draws about a million pixels a second on two cores: a band of 2^18 pixels
    // (64 rows of a 4096-wide picture) takes a quarter of a second or less there.
    static std::atomic<std::int64_t> pixels{std::int64_t(1) << 18};
    return pixels;
}

scene::SceneSpec PyScene::currentSpec() const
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

std::string PyScene::pythonField(const std::string& field) const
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
    // A tag style as the argument of Tags that made it: "tags.styles[0]" -> "tags.colours".
    if (field.rfind("tags.styles[", 0) == 0) {
        const std::size_t close = field.find(']');
        const std::size_t index = close == std::string::npos
                                      ? std::string::npos
                                      : std::stoul(field.substr(12, close - 12));
        if (index < tagStyleArguments.size()) {
            const std::string rest = field.substr(close + 1);
            return tagStyleArguments[index] + (rest == ".labels" ? "" : rest);
        }
        return field;
    }
    // An overlay's fields as Overlay's arguments: "overlays[1].low" -> "overlays[1].threshold".
    if (field.rfind("overlays[", 0) == 0) {
        const std::size_t close = field.find(']');
        if (close != std::string::npos) {
            static const std::pair<const char*, const char*> kOverlayArguments[] = {
                {".low", ".threshold"}, {".high", ".threshold"},
                {".mode", ".style"},    {".negativeColours", ".negative_colours"},
                {".file", ""},          {".data", ""},
            };
            const std::string rest = field.substr(close + 1);
            for (const auto& [specField, argument] : kOverlayArguments)
                if (rest == specField) return field.substr(0, close + 1) + argument;
        }
        return field;
    }
    // The arguments of Scene(...) and render() that set a field of the spec.
    static const std::pair<const char*, const char*> kArguments[] = {
        {"transfer_function.preset", "tf"},
        {"transfer_function.window", "window"},
        {"transfer_function.level", "level"},
        {"render.step", "step"},
        {"camera.azimuth", "azimuth"},
        {"camera.elevation", "elevation"},
        {"camera.zoom", "zoom"},
        {"camera.view_up", "view_up"},
        {"camera.viewUp", "view_up"},
        {"camera.target", "target"},
        {"clip.resolution", "clip_resolution"},
        {"clip.smooth_iterations", "smooth"},
        {"clip.decimate", "decimate"},
        {"clip.peel_layers", "peel_layers"},
        {"clip.overlay", "clip_overlay"},
        {"render.colour_bar", "colour_bar"},
        {"render.colourBar", "colour_bar"},
        {"tags", "tags"},
        {"fade.labels", "fade"},
    };
    for (const auto& [specField, argument] : kArguments)
        if (field == specField) return argument;
    return field;
}

Error PyScene::pythonError(const scene::SpecError& e) const
{
    // A preset's scene: all but render()'s camera comes from the file (as the CLI names it).
    if (!presetFile.empty() && e.field().rfind("camera.", 0) != 0)
        return Error(presetFile.string() + ": " + e.field() + ": " + e.problem() +
                     (e.needed().empty() ? "" : " (" + e.needed() + ")"));
    // A missing field that is an argument of Scene() is one to give: "(labels=)". Another
    // (label_table, which load_labels takes) is named as the spec names it.
    const std::string neededField = pythonField(e.needed());
    const bool argument = neededField == "labels" || neededField != e.needed();
    const std::string needed = neededField + (argument && !neededField.empty() ? "=" : "");
    return Error(pythonField(e.field()) + ": " + e.problem() +
                 (needed.empty() ? "" : " (" + needed + ")"));
}

void PyScene::ensureBuilt(const scene::SceneSpec& next, const scene::Progress& progress)
{
    scene::SceneSpec a = next, b = builtSpec.value_or(scene::SceneSpec{});
    a.camera = b.camera = {};
    a.render = b.render = {};
    if (builtSpec && a == b) return;
    try {
        built = builder->build(next, inputs, progress);
    } catch (const scene::SpecError& e) {
        throw pythonError(e);
    }
    builtSpec = next;
    uploaded = false;
}

void PyScene::applyView(const scene::SceneSpec& next)
{
    try {
        scene::CameraSpec camera = next.camera;
        const std::string labelsName =
            labels ? labels->name : built.spec.labels.filename().string();
        const scene::LabelInput labelInput{built.labelMap.get(), labelsName,
                                           built.labelTable ? &*built.labelTable : nullptr};
        scene::frameCamera(camera, built.volume->grid, labelInput, next.render.size);
        built.camera = scene::cameraFor(camera, built.volume->grid);
    } catch (const scene::SpecError& e) {
        throw pythonError(e);
    }
    built.settings.size = next.render.size;
    built.settings.stepVoxels = next.render.stepVoxels;
    built.settings.shading = next.render.shading.value_or(built.tf.shading);
    built.settings.background = next.render.background;
    built.settings.opacityInAlpha = true;
}

io::Image PyScene::renderNow(bool gpu, bool& peelCapReached,
                             std::vector<std::string>& uploadWarnings)
{
    if (!gpu)
        return reference::renderReference(
            {*built.volume, built.tf, built.camera, built.settings, built.clips, built.tags,
             built.fade, reference::ReferenceClipping::AsTechniques, built.overlays});
    GlLock gl;
    readyRayCaster(0, uploadWarnings);
    const glm::ivec2 size = built.settings.size;
    const std::int64_t bandPixels = renderBandPixels().load();
    std::optional<io::Image> image;
    lastRenderBands() = 1;
    if (bandPixels <= 0 || std::int64_t(size.x) * size.y <= 4 * bandPixels) {
        image = rayCaster->render(built.camera, built.settings);
    } else {
        // A large picture is drawn in bands, each waited for, with Python's signal handlers run
        // between them, so that Ctrl-C stops it within a band's time. The GIL is taken with the
        // GL mutex held: nothing waits for that mutex with the GIL (~PyScene gives it up).
        const int rows = int(std::max<std::int64_t>(4, bandPixels / size.x));
        render::DrawInBands bands;
        bands.firstRows = rows;
        bands.afterBand = [&](int, int) {
            glFinish();
            if (signals.raised()) return 0;
            ++lastRenderBands();
            return rows;
        };
        image = rayCaster->render(built.camera, built.settings, bands);
        if (!image) throw scene::Cancelled();
    }
    peelCapReached = peelCapReached || rayCaster->clipPeelCapReached();
    return std::move(*image);
}

bool PyScene::readyRayCaster(std::uint64_t owner, std::vector<std::string>& uploadWarnings)
{
    if (!rayCaster) {
        rayCaster = std::make_unique<render::RayCaster>(*built.volume);
        uploadWarnings = rayCaster->warnings();
        uploaded = false;
    }
    if (uploaded && rayCasterOwner == owner) return false;
    scene::uploadScene(*rayCaster, built);
    uploaded = true;
    rayCasterOwner = owner;
    return true;
}

void PyScene::close()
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

namespace {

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

} // namespace

std::uint64_t newMovieOwner()
{
    static std::atomic<std::uint64_t> next{1};
    return next.fetch_add(1);
}

void applyViewToSpec(const View& view, scene::SceneSpec& spec)
{
    spec.render.size = view.size;
    spec.render.background = view.background;
    spec.camera.azimuthDeg = view.azimuth;
    spec.camera.elevationDeg = view.elevation;
    spec.camera.zoom = view.zoom;
    spec.camera.targetMm = view.targetMm;
    spec.camera.viewUp = view.viewUp;
    spec.camera.frame = view.frame;
}

void warnAll(const std::vector<std::string>& warnings)
{
    warnHeld();
    for (const std::string& warning : warnings) warnUser(PyExc_UserWarning, warning);
}

py::array imageArray(const io::Image& image)
{
    py::array_t<std::uint8_t> out(
        {py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(4)});
    std::memcpy(out.mutable_data(), image.rgba.data(), image.rgba.size());
    return out;
}

py::array rgbArray(const io::Image& image)
{
    py::array_t<std::uint8_t> out(
        {py::ssize_t(image.height), py::ssize_t(image.width), py::ssize_t(3)});
    std::uint8_t* rgb = out.mutable_data();
    const std::size_t pixels = std::size_t(image.width) * std::size_t(image.height);
    for (std::size_t i = 0; i < pixels; ++i)
        for (std::size_t c = 0; c < 3; ++c) rgb[3 * i + c] = image.rgba[4 * i + c];
    return out;
}

View viewFrom(const py::object& size, double azimuth, double elevation, double zoom,
              const py::object& background, const std::string& renderer, const py::object& target,
              const py::object& viewUp, const py::object& frame, double frameMargin)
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
    // Their values are checked with the rest of the spec (renderViews).
    view.azimuth = azimuth;
    view.elevation = elevation;
    view.zoom = zoom;
    view.background = colourFrom(background, "background");
    if (!target.is_none()) view.targetMm = vectorFrom(target, "target");
    // Whether it leaves a picture plane is checked with the camera (PyScene::applyView).
    if (!viewUp.is_none()) view.viewUp = vectorFrom(viewUp, "view_up");
    if (!frame.is_none()) {
        // "volume", labels as text ("Hippocampus_L|Left-Hippocampus,38"), or a list of IDs and
        // names (each string one name).
        scene::CameraFrameSpec framing;
        framing.margin = frameMargin;
        const auto item = [&](const py::handle& value) {
            if (py::isinstance<py::bool_>(value) ||
                !(py::isinstance<py::int_>(value) || py::isinstance<py::str>(value)))
                throw py::type_error("frame: expected \"volume\", label IDs or names, got " +
                                     std::string(py::str(py::type::of(value).attr("__name__"))));
            if (py::isinstance<py::int_>(value)) {
                const long long id = value.cast<long long>();
                if (id < 1 || id > 65535)
                    throw Error("frame: label " + std::to_string(id) + " is outside 1..65535");
                framing.labels.push_back(std::uint16_t(id));
            } else {
                framing.labelNames.push_back(value.cast<std::string>());
            }
        };
        if (py::isinstance<py::str>(frame)) {
            const std::string text = frame.cast<std::string>();
            if (text != "volume") {
                const scene::LabelSelection selection = scene::parseLabelSelection(text, "frame");
                framing.labels = selection.ids;
                framing.labelNames = selection.names;
            }
        } else if (py::isinstance<py::list>(frame) || py::isinstance<py::tuple>(frame)) {
            for (const py::handle value : frame) item(value);
            if (framing.volume()) throw Error("frame: an empty list (give \"volume\" or labels)");
        } else {
            item(frame);
        }
        view.frame = framing;
    }
    if (renderer == "gpu")
        view.gpu = true;
    else if (renderer == "reference")
        view.gpu = false;
    else
        throw Error("renderer " + renderer + ": expected one of gpu, reference");
    return view;
}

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

std::vector<io::Image> renderViews(PyScene& s, const View& view,
                                   const std::vector<double>& azimuths,
                                   const std::function<void(const io::Image&)>& perFrame)
{
    s.requireOpen();
    scene::SceneSpec spec = s.currentSpec();
    applyViewToSpec(view, spec);
    // The camera of the call, checked with the rest of the spec (the build checked the scene's
    // own values, and does not run again for another camera).
    try {
        scene::validate(spec, s.labels != nullptr || !spec.labels.empty());
    } catch (const scene::SpecError& e) {
        throw s.pythonError(e);
    }
    std::vector<io::Image> images;
    bool peelCap = false;
    std::vector<std::string> uploadWarnings;
    int maxPeelLayers = 0;
    try {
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
    } catch (const scene::Cancelled&) {
        // A signal handler's exception (KeyboardInterrupt) stopped a banded render.
        s.signals.rethrowIfRaised();
        throw;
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

} // namespace volclip::python
