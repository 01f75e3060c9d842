#include "volclip/scene/Preset.h"

#include "JsonText.h"
#include "MovieJson.h"
#include "PresetReader.h"

#include "volclip/core/Error.h"
#include "volclip/core/Text.h"
#include "volclip/io/AtomicFile.h"
#include "volclip/io/Folders.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Shape.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <limits>
#include <set>

namespace volclip::scene {

namespace fs = std::filesystem;
using detail::Reader;
using nlohmann::json;

namespace {

TransferFunctionSpec readTransferFunction(Reader r)
{
    TransferFunctionSpec tf;
    if (r.has("points")) {
        if (r.has("preset")) r.fail("preset", "give a preset or points, not both");
        render::TransferFunction points;
        for (Reader point : r.objects("points")) {
            render::TfPoint p;
            p.value = point.number("value", -1e30, 1e30);
            p.colour = point.has("colour") ? glm::dvec3(point.colour("colour")) : glm::dvec3(1.0);
            p.opacity = point.number("opacity", 0.0, 1.0);
            point.finish();
            if (!points.points.empty() && !(p.value > points.points.back().value))
                point.failHere("values must increase from point to point");
            points.points.push_back(p);
        }
        if (points.points.empty()) r.fail("points", "needs at least one point");
        if (r.has("mode"))
            points.mode = r.choice("mode", {"composite", "mip"}) == "mip"
                              ? render::RenderMode::MaximumIntensity
                              : render::RenderMode::Composite;
        tf.points = points;
    } else {
        if (r.has("mode")) r.fail("mode", "only with points (a preset has its own mode)");
        if (r.has("preset")) tf.preset = r.named<render::TfPreset>("preset");
    }
    for (const char* key : {"window", "level"})
        if (tf.points && r.has(key))
            r.fail(key, "only with a preset (points are in scanner units)");
    if (r.has("window")) tf.window = r.number("window", 1e-9, 1e30);
    if (r.has("level")) tf.level = r.number("level", -1e30, 1e30);
    r.finish();
    return tf;
}

json transferFunctionJson(const TransferFunctionSpec& tf)
{
    json out = json::object();
    if (tf.points) {
        json points = json::array();
        for (const render::TfPoint& p : tf.points->points)
            points.push_back({{"value", p.value},
                              {"colour", {p.colour.r, p.colour.g, p.colour.b}},
                              {"opacity", p.opacity}});
        out["points"] = points;
        out["mode"] = tf.points->mode == render::RenderMode::MaximumIntensity ? "mip" : "composite";
    } else {
        out["preset"] = nameOf(tf.preset);
    }
    if (tf.window) out["window"] = *tf.window;
    if (tf.level) out["level"] = *tf.level;
    return out;
}

void readClip(Reader r, ClipSpec& clip)
{
    if (r.has("technique")) clip.technique = r.named<render::ClipTechnique>("technique");
    if (r.has("mode")) clip.mode = r.named<render::ClipMode>("mode");
    clip.planes.clear();
    if (r.has("planes"))
        for (Reader p : r.objects("planes")) {
            const glm::dvec3 point = p.vector("point");
            const glm::dvec3 normal = p.vector("normal");
            if (normal == glm::dvec3(0.0)) p.fail("normal", "must not be zero");
            p.finish();
            clip.planes.push_back({point, normal});
        }
    if (int(clip.planes.size()) > render::kMaxClipPlanes)
        r.fail("planes", "at most " + std::to_string(render::kMaxClipPlanes) + " clip planes");
    if (!r.has("objects") && clip.planes.empty())
        r.failHere("needs \"objects\": [ {\"labels\": \"37,38\"}, ... ] or \"planes\"");
    clip.objects.clear();
    if (r.has("objects"))
        for (Reader o : r.objects("objects")) {
            ClipObjectSpec object;
            int sources = 0;
            if (o.has("labels")) {
                const LabelSelection labels = o.labelSelection("labels");
                object = ClipObjectSpec::ofLabels(labels.ids);
                object.labelNames = labels.names;
                ++sources;
            }
            if (o.has("mesh")) object = ClipObjectSpec::ofMesh(o.file("mesh")), ++sources;
            if (o.has("shape")) {
                const std::string shape = o.string("shape");
                try {
                    object = ClipObjectSpec::ofShape(
                        segmentation::Shape::parse(shape, o.pathOf("shape")));
                } catch (const Error& e) {
                    throw Error(o.presetFile().string() + ": " + e.what());
                }
                ++sources;
            }
            if (sources != 1) o.failHere("give exactly one of labels, mesh and shape");
            if (o.has("operation")) object.operation = o.named<render::ClipOperation>("operation");
            if (o.has("technique")) object.technique = o.named<render::ClipTechnique>("technique");
            o.finish();
            clip.objects.push_back(object);
        }
    if (clip.objects.empty() && clip.planes.empty())
        r.fail("objects", "needs at least one clip object");
    if (int(clip.objects.size()) > render::kMaxClipObjects)
        r.fail("objects", "at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    if (r.has("transform")) {
        Reader t = r.object("transform");
        if (t.has("translate")) clip.translateMm = t.vector("translate");
        if (t.has("rotate")) clip.rotateDeg = t.vector("rotate");
        if (t.has("scale")) clip.scale = t.number("scale", 1e-6, 1e6);
        t.finish();
    }
    if (r.has("surface_shading")) clip.surfaceShading = r.boolean("surface_shading");
    if (r.has("overlay")) clip.overlay = r.named<OverlayStyle>("overlay");
    if (r.has("overlay_opacity")) clip.overlayOpacity = r.floatNumber("overlay_opacity", 0.01, 1.0);
    if (r.has("resolution")) clip.resolution = r.integer("resolution", 0, 1024);
    if (r.has("peel_layers")) clip.peelLayers = r.integer("peel_layers", 2, 64);
    if (r.has("decimate")) {
        clip.decimate = r.number("decimate", 0.0, 1.0);
        if (clip.decimate > 0.0 && clip.decimate < 0.001)
            r.fail("decimate", "0 (automatic) or a fraction of the triangles, 0.001 .. 1");
    }
    r.finish();
}

void readTags(Reader r, TagSpec& tags)
{
    tags.enabled = !r.has("enabled") || r.boolean("enabled");
    if (r.has("labels")) {
        const LabelSelection labels = r.labelSelection("labels");
        tags.labels = labels.ids;
        tags.labelNames = labels.names;
    }
    if (r.has("untagged")) tags.untagged = r.named<Untagged>("untagged");
    if (r.has("boundaries")) tags.boundaries = r.named<TagBoundaries>("boundaries");
    if (r.has("unclipped")) {
        const LabelSelection unclipped = r.labelSelection("unclipped");
        tags.unclipped = unclipped.ids;
        tags.unclippedNames = unclipped.names;
    }
    if (r.has("opacity")) tags.opacity = r.floatNumber("opacity", 0.0, 10.0);
    tags.styles.clear();
    if (r.has("styles"))
        for (Reader s : r.objects("styles")) {
            TagStyleSpec style;
            if (!s.has("labels")) s.failHere("needs \"labels\": the tagged labels it styles");
            const LabelSelection labels = s.labelSelection("labels");
            style.labels = labels.ids;
            style.labelNames = labels.names;
            if (s.has("colour")) style.colour = s.colour("colour");
            if (s.has("opacity")) style.opacity = s.floatNumber("opacity", 0.0, 10.0);
            if (s.has("visible")) style.visible = s.boolean("visible");
            if (s.has("clipped")) style.clipped = s.boolean("clipped");
            if (s.has("transfer_function"))
                style.tf = readTransferFunction(s.object("transfer_function"));
            s.finish();
            tags.styles.push_back(style);
        }
    r.finish();
}

/// `"frame": "volume"` or `"frame": {"labels": ..., "margin": 1.2}` of a camera.
CameraFrameSpec readCameraFrame(Reader& c)
{
    CameraFrameSpec frame;
    if (c.take("frame").is_string()) {
        c.choice("frame", {"volume"});
        return frame;
    }
    Reader f = c.object("frame");
    if (!f.has("labels")) f.failHere("needs \"labels\": the structures to frame (or \"volume\")");
    const LabelSelection labels = f.labelSelection("labels");
    frame.labels = labels.ids;
    frame.labelNames = labels.names;
    if (f.has("margin")) frame.margin = f.number("margin", 0.1, 100.0);
    f.finish();
    return frame;
}

std::vector<MeasurementSpec> readMeasurements(Reader& r)
{
    std::vector<MeasurementSpec> measurements;
    for (Reader m : r.objects("measurements")) {
        MeasurementSpec measurement;
        measurement.kind = m.named<MeasurementKind>("type");
        measurement.pointsMm = m.points("points");
        const std::size_t wanted = measurement.kind == MeasurementKind::Distance ? 2 : 3;
        if (measurement.pointsMm.size() != wanted)
            m.fail("points",
                   std::string(measurement.kind == MeasurementKind::Angle ? "an " : "a ") +
                       nameOf(measurement.kind) + " has " + std::to_string(wanted) +
                       " points, not " + std::to_string(measurement.pointsMm.size()));
        // Written for a reader of the file; recomputed from the points.
        if (m.has("value")) m.number("value", -1e300, 1e300);
        m.finish();
        measurements.push_back(std::move(measurement));
    }
    return measurements;
}

void readViewer(Reader r, ViewerSpec& viewer)
{
    if (r.has("slice_window")) {
        const std::vector<double> window = r.numbers("slice_window", 2);
        if (!(window[0] > 0.0) || !std::isfinite(window[0]) || !std::isfinite(window[1]))
            r.fail("slice_window", "expected [width, level], the width above 0");
        viewer.sliceWindow = window[0];
        viewer.sliceLevel = window[1];
    }
    if (r.has("crosshair")) {
        viewer.crosshairMm = r.vector("crosshair");
        const glm::dvec3& c = *viewer.crosshairMm;
        if (!std::isfinite(c.x) || !std::isfinite(c.y) || !std::isfinite(c.z))
            r.fail("crosshair", "expected finite numbers [x, y, z]");
    }
    if (r.has("layout")) viewer.layout = r.choice("layout", viewerLayoutNames());
    if (r.has("focus")) viewer.focus = r.choice("focus", viewerViewNames());
    r.finish();
}

void readFade(Reader r, FadeSpec& fade)
{
    if (!r.has("labels")) r.failHere("needs \"labels\": the focus labels");
    const LabelSelection labels = r.labelSelection("labels");
    fade.labels = labels.ids;
    fade.labelNames = labels.names;
    if (r.has("width_mm")) fade.widthMm = r.floatNumber("width_mm", 0.1, 500.0);
    if (r.has("context")) fade.context = r.floatNumber("context", 0.0, 1.0);
    if (r.has("resolution")) fade.resolution = r.integer("resolution", 4, 1024);
    r.finish();
}

/// The thresholds of an overlay: low, or [low, high] where null leaves one at its default.
void readThreshold(Reader& o, OverlaySpec& overlay)
{
    const json& v = o.take("threshold");
    const std::string problem = "expected a threshold LOW or [LOW, HIGH], each 0 .. 1e30";
    const auto limit = [&](const json& x) -> std::optional<float> {
        if (x.is_null()) return std::nullopt;
        if (!x.is_number()) o.fail("threshold", problem);
        // Kept as floats and compared as floats, as validate bounds them.
        const auto f = float(x.get<double>());
        if (!(f >= 0.0f && f <= 1e30f)) o.fail("threshold", problem);
        return f;
    };
    if (v.is_number()) {
        overlay.low = limit(v);
    } else if (v.is_array() && v.size() == 2) {
        overlay.low = limit(v[0]);
        overlay.high = limit(v[1]);
    } else {
        o.fail("threshold", problem);
    }
    if (overlay.low && overlay.high && *overlay.low > *overlay.high)
        o.fail("threshold", "the low threshold is above the high one");
}

std::vector<OverlaySpec> readOverlays(Reader& r)
{
    std::vector<OverlaySpec> overlays;
    for (Reader o : r.objects("overlays")) {
        OverlaySpec overlay;
        if (!o.has("file")) o.failHere("needs \"file\": the image of the overlay");
        overlay.file = o.file("file");
        if (o.has("frame")) overlay.frame = o.integer("frame", 0, std::numeric_limits<int>::max());
        if (o.has("colours")) overlay.colours = o.colourMap("colours");
        if (o.has("negative_colours")) overlay.negativeColours = o.colourMap("negative_colours");
        if (o.has("threshold")) readThreshold(o, overlay);
        if (o.has("opacity")) overlay.opacity = o.floatNumber("opacity", 0.0, 1.0);
        if (o.has("style")) overlay.mode = o.named<render::OverlayMode>("style");
        if (o.has("clipped")) overlay.clipped = o.boolean("clipped");
        o.finish();
        overlays.push_back(std::move(overlay));
    }
    if (overlays.size() > std::size_t(render::kMaxOverlays))
        r.fail("overlays", "at most " + std::to_string(render::kMaxOverlays) + " overlays");
    return overlays;
}

/// Labels as a preset writes them: "37,38,Hippocampus_L", or a list when a name would not read
/// back from that (a comma in it, digits alone, blanks around it).
json labelsJson(const LabelIds& ids, const std::vector<std::string>& names)
{
    const bool plain = std::all_of(names.begin(), names.end(), [](const std::string& name) {
        return name.find(',') == std::string::npos && trim(name) == name &&
               name.find_first_not_of("0123456789- \t") != std::string::npos;
    });
    if (plain) return formatLabelSelection({ids, names});
    json list = json::array();
    if (!ids.empty()) list.push_back(segmentation::formatLabelIds(ids));
    for (const std::string& name : names) list.push_back(name);
    return list;
}

/// `path` as a preset at `presetFile` names it: a bare name for files in a data folder, else
/// relative to the preset's folder.
std::string pathForPreset(const std::string& path, const fs::path& presetFile)
{
    if (path.empty()) return path;
    std::error_code error;
    const fs::path file = fs::weakly_canonical(path, error);
    for (const fs::path& folder : io::dataFolders()) {
        const fs::path canonicalFolder = fs::weakly_canonical(folder, error);
        if (!error && file.parent_path() == canonicalFolder) return file.filename().string();
    }
    const fs::path folder = fs::weakly_canonical(fs::absolute(presetFile).parent_path(), error);
    const fs::path relative = file.lexically_relative(folder);
    return relative.empty() ? file.string() : relative.generic_string();
}

} // namespace

std::vector<std::string> shippedPresetNames()
{
    for (const fs::path& folder : io::presetFolders()) {
        std::vector<std::string> names;
        std::error_code error;
        for (const auto& entry : fs::directory_iterator(folder, error))
            if (entry.is_regular_file() && entry.path().extension() == ".json")
                names.push_back(entry.path().stem().string());
        if (!names.empty()) {
            std::sort(names.begin(), names.end());
            return names;
        }
    }
    return {};
}

fs::path findPreset(const std::string& fileOrName, const std::string& what)
{
    std::error_code error;
    if (fs::is_regular_file(fileOrName, error)) return fileOrName;
    const bool isName = fileOrName.find('/') == std::string::npos &&
                        fs::path(fileOrName).extension() != ".json" && !fileOrName.empty();
    if (isName)
        for (const fs::path& folder : io::presetFolders())
            if (fs::is_regular_file(folder / (fileOrName + ".json"), error))
                return folder / (fileOrName + ".json");
    std::string names;
    for (const std::string& name : shippedPresetNames())
        names += (names.empty() ? "" : ", ") + name;
    throw Error(
        what + " " + fileOrName + ": no such file" +
        (isName ? " or shipped preset (shipped: " + (names.empty() ? "none found" : names) + ")"
                : ""));
}

void applyPreset(const fs::path& file, SceneSpec& spec)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file.string() + ": cannot be read");
    json root;
    try {
        root = json::parse(in);
    } catch (const json::exception& e) { // parse errors, and numbers out of range (1e999)
        throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
    }
    Reader r(root, "", file);
    if (!r.has("volclip_preset"))
        r.failHere("not a volclip preset (no \"volclip_preset\": " +
                   std::to_string(kPresetVersion) + " key)");
    const int version = r.integer("volclip_preset", 1, 1 << 20);
    if (version > kPresetVersion)
        r.fail("volclip_preset", "version " + std::to_string(version) +
                                     " is newer than this volclip reads (" +
                                     std::to_string(kPresetVersion) + ")");
    if (r.has("name")) r.string("name");
    if (r.has("description")) r.string("description");
    // A DICOM series is a folder.
    if (r.has("volume")) spec.volume = r.file("volume", true);
    if (r.has("volume_frame")) spec.frame = r.integer("volume_frame", 0, 1 << 30);
    if (r.has("volume_series")) spec.series = r.string("volume_series");
    if (r.has("labels")) spec.labels = r.file("labels");
    if (r.has("label_table")) spec.labelTable = r.file("label_table");
    if (r.has("more_labels")) {
        spec.moreLabels.clear();
        for (const std::string& path : r.files("more_labels")) spec.moreLabels.push_back(path);
    }
    if (r.has("transfer_function")) spec.tf = readTransferFunction(r.object("transfer_function"));
    if (r.has("render")) {
        Reader s = r.object("render");
        if (s.has("size")) {
            const json& size = s.take("size");
            if (!size.is_array() || size.size() != 2 || !size[0].is_number_integer() ||
                !size[1].is_number_integer())
                s.fail("size", "expected [width, height]");
            try {
                spec.render.size = parseSize(std::to_string(size[0].get<long long>()) + "x" +
                                                 std::to_string(size[1].get<long long>()),
                                             s.pathOf("size"));
            } catch (const Error& e) {
                throw Error(file.string() + ": " + e.what());
            }
        }
        if (s.has("step")) spec.render.stepVoxels = s.floatNumber("step", 0.01, 8.0);
        if (s.has("shading")) spec.render.shading = s.boolean("shading");
        if (s.has("background")) spec.render.background = s.colour("background");
        if (s.has("colour_bar")) spec.render.colourBar = s.boolean("colour_bar");
        s.finish();
    }
    if (r.has("camera")) {
        Reader c = r.object("camera");
        if (c.has("azimuth")) spec.camera.azimuthDeg = c.number("azimuth", -3600.0, 3600.0);
        if (c.has("elevation")) spec.camera.elevationDeg = c.number("elevation", -90.0, 90.0);
        if (c.has("zoom")) spec.camera.zoom = c.number("zoom", 1e-3, 1e3);
        if (c.has("view_up")) spec.camera.viewUp = c.vector("view_up");
        if (c.has("target")) spec.camera.targetMm = c.vector("target");
        if (c.has("frame")) spec.camera.frame = readCameraFrame(c);
        c.finish();
    }
    if (r.has("clip")) readClip(r.object("clip"), spec.clip);
    if (r.has("tags")) readTags(r.object("tags"), spec.tags);
    if (r.has("fade")) readFade(r.object("fade"), spec.fade);
    if (r.has("overlays")) spec.overlays = readOverlays(r);
    if (r.has("measurements")) spec.measurements = readMeasurements(r);
    if (r.has("viewer")) readViewer(r.object("viewer"), spec.viewer);
    if (r.has("movie")) detail::readMovie(r.object("movie"), spec.movie);
    r.finish();
}

SceneSpec loadPreset(const fs::path& file)
{
    SceneSpec spec;
    applyPreset(file, spec);
    return spec;
}

namespace {

/// The spec as the JSON of a preset at `presetFile` (presetText's).
json presetJson(const SceneSpec& spec, const fs::path& presetFile)
{
    json preset = {{"volclip_preset", kPresetVersion}};
    preset["name"] = presetFile.stem().string();
    if (!spec.volume.empty()) preset["volume"] = pathForPreset(spec.volume.string(), presetFile);
    if (spec.frame) preset["volume_frame"] = *spec.frame;
    if (!spec.series.empty()) preset["volume_series"] = spec.series;
    if (!spec.labels.empty()) preset["labels"] = pathForPreset(spec.labels.string(), presetFile);
    if (!spec.labelTable.empty())
        preset["label_table"] = pathForPreset(spec.labelTable.string(), presetFile);
    if (!spec.moreLabels.empty()) {
        json paths = json::array();
        for (const fs::path& path : spec.moreLabels)
            paths.push_back(pathForPreset(path.string(), presetFile));
        preset["more_labels"] = paths;
    }
    preset["transfer_function"] = transferFunctionJson(spec.tf);
    const RenderSpec& render = spec.render;
    preset["render"] = {
        {"size", {render.size.x, render.size.y}},
        {"step", render.stepVoxels},
        {"background", {render.background.r, render.background.g, render.background.b}},
        {"colour_bar", render.colourBar}};
    if (render.shading) preset["render"]["shading"] = *render.shading;
    const CameraSpec& camera = spec.camera;
    preset["camera"] = {{"azimuth", camera.azimuthDeg},
                        {"elevation", camera.elevationDeg},
                        {"view_up", {camera.viewUp.x, camera.viewUp.y, camera.viewUp.z}}};
    // A frame sets the target and zoom for each subject: they are not the preset's.
    if (camera.frame) {
        const CameraFrameSpec& frame = *camera.frame;
        preset["camera"]["frame"] =
            frame.volume() ? json("volume")
                           : json{{"labels", labelsJson(frame.labels, frame.labelNames)},
                                  {"margin", frame.margin}};
    } else {
        preset["camera"]["zoom"] = camera.zoom;
        if (camera.targetMm)
            preset["camera"]["target"] = {camera.targetMm->x, camera.targetMm->y,
                                          camera.targetMm->z};
    }
    const ClipSpec& clip = spec.clip;
    if (clip.any() || !clip.planes.empty()) {
        json objects = json::array();
        for (const ClipObjectSpec& o : clip.objects) {
            json object = json::object();
            switch (o.source) {
            case ClipSource::Labels: object["labels"] = labelsJson(o.labels, o.labelNames); break;
            case ClipSource::Mesh:
                if (o.meshData)
                    throw Error(presetFile.string() + ": clip object " + o.describe() +
                                " is a mesh in memory, with no file for a preset to name; write "
                                "it to a mesh file and clip with that");
                object["mesh"] = pathForPreset(o.mesh.string(), presetFile);
                break;
            case ClipSource::Shape: object["shape"] = o.shape.text(); break;
            }
            object["operation"] = nameOf(o.operation);
            if (o.technique) object["technique"] = nameOf(*o.technique);
            objects.push_back(object);
        }
        preset["clip"] = {
            {"technique", nameOf(clip.technique)},
            {"mode", nameOf(clip.mode)},
            {"objects", objects},
            {"transform",
             {{"translate", {clip.translateMm.x, clip.translateMm.y, clip.translateMm.z}},
              {"rotate", {clip.rotateDeg.x, clip.rotateDeg.y, clip.rotateDeg.z}},
              {"scale", clip.scale}}},
            {"surface_shading", clip.surfaceShading},
            {"overlay", nameOf(clip.overlay)},
            {"overlay_opacity", clip.overlayOpacity},
            {"resolution", clip.resolution},
            {"peel_layers", clip.peelLayers},
            {"decimate", clip.decimate},
        };
        if (objects.empty()) preset["clip"].erase("objects");
        if (!clip.planes.empty()) {
            json planes = json::array();
            for (const render::ClipPlane& p : clip.planes)
                planes.push_back({{"point", {p.pointWorld.x, p.pointWorld.y, p.pointWorld.z}},
                                  {"normal", {p.normalWorld.x, p.normalWorld.y, p.normalWorld.z}}});
            preset["clip"]["planes"] = planes;
        }
    }
    const TagSpec& tags = spec.tags;
    if (tags.enabled) {
        json t = {{"enabled", true},
                  {"untagged", nameOf(tags.untagged)},
                  {"boundaries", nameOf(tags.boundaries)},
                  {"opacity", tags.opacity}};
        if (!tags.labels.empty() || !tags.labelNames.empty())
            t["labels"] = labelsJson(tags.labels, tags.labelNames);
        if (!tags.unclipped.empty() || !tags.unclippedNames.empty())
            t["unclipped"] = labelsJson(tags.unclipped, tags.unclippedNames);
        json styles = json::array();
        for (const TagStyleSpec& style : tags.styles) {
            json s = {{"labels", labelsJson(style.labels, style.labelNames)}};
            if (style.colour) s["colour"] = {style.colour->r, style.colour->g, style.colour->b};
            if (style.opacity) s["opacity"] = *style.opacity;
            if (style.visible) s["visible"] = *style.visible;
            if (style.clipped) s["clipped"] = *style.clipped;
            if (style.tf) s["transfer_function"] = transferFunctionJson(*style.tf);
            styles.push_back(s);
        }
        if (!styles.empty()) t["styles"] = styles;
        preset["tags"] = t;
    }
    if (spec.fade.any())
        preset["fade"] = {{"labels", labelsJson(spec.fade.labels, spec.fade.labelNames)},
                          {"width_mm", spec.fade.widthMm},
                          {"context", spec.fade.context},
                          {"resolution", spec.fade.resolution}};
    if (!spec.overlays.empty()) {
        json overlays = json::array();
        // A colour table file relative to the preset, as other files are; a built-in name as is.
        const auto colourMapJson = [&](const std::string& nameOrFile) {
            return valueNamed<render::ColourMapName>(nameOrFile)
                       ? nameOrFile
                       : pathForPreset(nameOrFile, presetFile);
        };
        for (const OverlaySpec& o : spec.overlays) {
            if (o.data)
                throw Error(presetFile.string() + ": overlay " + o.file.string() +
                            " is values in memory, with no file for a preset to name; write it "
                            "to an image file and overlay that");
            json overlay = {{"file", pathForPreset(o.file.string(), presetFile)},
                            {"colours", colourMapJson(o.colours)},
                            {"negative_colours", colourMapJson(o.negativeColours)},
                            {"opacity", o.opacity},
                            {"style", nameOf(o.mode)},
                            {"clipped", o.clipped}};
            if (o.frame) overlay["frame"] = *o.frame;
            if (o.low && o.high)
                overlay["threshold"] = {*o.low, *o.high};
            else if (o.low)
                overlay["threshold"] = *o.low;
            else if (o.high)
                overlay["threshold"] = {nullptr, *o.high};
            overlays.push_back(overlay);
        }
        preset["overlays"] = overlays;
    }
    if (!spec.measurements.empty()) {
        json measurements = json::array();
        for (const MeasurementSpec& m : spec.measurements) {
            json points = json::array();
            for (const glm::dvec3& p : m.pointsMm) points.push_back({p.x, p.y, p.z});
            measurements.push_back(
                {{"type", nameOf(m.kind)}, {"points", points}, {"value", m.value()}});
        }
        preset["measurements"] = measurements;
    }
    const ViewerSpec& viewer = spec.viewer;
    if (viewer != ViewerSpec{}) {
        json v = json::object();
        if (viewer.sliceWindow && viewer.sliceLevel)
            v["slice_window"] = {*viewer.sliceWindow, *viewer.sliceLevel};
        if (viewer.crosshairMm)
            v["crosshair"] = {viewer.crosshairMm->x, viewer.crosshairMm->y, viewer.crosshairMm->z};
        if (!viewer.layout.empty()) v["layout"] = viewer.layout;
        if (!viewer.focus.empty()) v["focus"] = viewer.focus;
        preset["viewer"] = v;
    }
    if (spec.movie != MovieSpec{}) preset["movie"] = detail::movieJson(spec.movie);
    return preset;
}

} // namespace

std::string presetText(const SceneSpec& spec, const fs::path& presetFile)
{
    return dumpJson(presetJson(spec, presetFile), 2) + "\n";
}

void savePreset(const SceneSpec& spec, const fs::path& presetFile)
{
    io::writeTextAtomically(presetFile, presetText(spec, presetFile));
}

SceneSpec portableSpec(const SceneSpec& spec, const io::LabelTable& table,
                       const std::string& tableName, const SceneSpec* given)
{
    SceneSpec portable = spec;
    // The names as given (with their alternatives) over the IDs they were resolved to.
    if (given) {
        for (std::size_t i = 0; i < portable.clip.objects.size() && i < given->clip.objects.size();
             ++i) {
            portable.clip.objects[i].labels = given->clip.objects[i].labels;
            portable.clip.objects[i].labelNames = given->clip.objects[i].labelNames;
        }
        TagSpec& tags = portable.tags;
        tags.labels = given->tags.labels;
        tags.labelNames = given->tags.labelNames;
        tags.unclipped = given->tags.unclipped;
        tags.unclippedNames = given->tags.unclippedNames;
        for (std::size_t i = 0; i < tags.styles.size() && i < given->tags.styles.size(); ++i) {
            tags.styles[i].labels = given->tags.styles[i].labels;
            tags.styles[i].labelNames = given->tags.styles[i].labelNames;
        }
        portable.fade.labels = given->fade.labels;
        portable.fade.labelNames = given->fade.labelNames;
        if (portable.camera.frame && given->camera.frame) {
            portable.camera.frame->labels = given->camera.frame->labels;
            portable.camera.frame->labelNames = given->camera.frame->labelNames;
        }
    }
    const auto byName = [&](LabelIds& ids, std::vector<std::string>& names) {
        for (std::uint16_t id : ids) {
            const auto entry = table.entries.find(id);
            if (entry == table.entries.end() || entry->second.name.empty())
                throw Error(tableName + ": label " + std::to_string(id) +
                            " has no name, and a portable preset names its labels");
            const std::string& name = entry->second.name;
            // The name must lead back to this label.
            const auto named = segmentation::labelIdNamed(name, table);
            if (named != id)
                throw Error(tableName + ": label " + std::to_string(id) + " is named " + name +
                            ", as label " + std::to_string(named.value_or(0)) +
                            " is: a portable preset cannot tell them apart");
            if (name.find_first_not_of("0123456789- \t") == std::string::npos)
                throw Error(tableName + ": label " + std::to_string(id) + " is named " + name +
                            ", which reads as IDs: a portable preset cannot name it");
            if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
        }
        ids.clear();
    };
    for (ClipObjectSpec& object : portable.clip.objects)
        if (object.source == ClipSource::Labels) byName(object.labels, object.labelNames);
    byName(portable.tags.labels, portable.tags.labelNames);
    byName(portable.tags.unclipped, portable.tags.unclippedNames);
    for (TagStyleSpec& style : portable.tags.styles) byName(style.labels, style.labelNames);
    byName(portable.fade.labels, portable.fade.labelNames);
    if (portable.camera.frame)
        byName(portable.camera.frame->labels, portable.camera.frame->labelNames);
    return portable;
}

} // namespace volclip::scene
