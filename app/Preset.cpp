#include "Preset.h"

#include "volclip/io/Error.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Shape.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

namespace volclip::app {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Where a bare file name of a preset is looked up after the preset's own folder.
std::vector<fs::path> dataFolders()
{
    std::vector<fs::path> folders;
    if (const char* env = std::getenv("VOLCLIP_DATA")) {
        std::stringstream list(env);
        for (std::string folder; std::getline(list, folder, ':');)
            if (!folder.empty()) folders.emplace_back(folder);
    }
    folders.emplace_back("/usr/share/mricron/templates");
    return folders;
}

/// Reads one JSON object of a preset, naming every key it complains about by its path
/// (`clip.objects[1].technique`); `finish` rejects the keys it was not asked for.
class Reader {
public:
    Reader(const json& value, std::string path, const fs::path& file)
        : value_(value), path_(std::move(path)), file_(file)
    {
        if (!value_.is_object()) failHere("expected an object { ... }");
    }

    bool has(const char* key) const { return value_.contains(key); }

    [[noreturn]] void fail(const std::string& key, const std::string& problem) const
    {
        throw Error(file_.string() + ": " + pathOf(key) + ": " + problem);
    }
    [[noreturn]] void failHere(const std::string& problem) const
    {
        throw Error(file_.string() + ": " + (path_.empty() ? "the preset" : path_) + ": " + problem);
    }
    std::string pathOf(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

    const json& take(const char* key)
    {
        // Callers ask has() first for optional keys: a key taken without is required.
        if (!value_.contains(key)) fail(key, "missing (required here)");
        used_.insert(key);
        return value_.at(key);
    }

    std::string string(const char* key)
    {
        const json& v = take(key);
        if (!v.is_string()) fail(key, "expected a string");
        return v.get<std::string>();
    }
    std::string choice(const char* key, const std::vector<std::string>& allowed)
    {
        const std::string v = string(key);
        if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        fail(key, "\"" + v + "\" is not one of " + list);
    }
    double number(const char* key, double lo, double hi)
    {
        const json& v = take(key);
        if (!v.is_number()) fail(key, "expected a number");
        const double x = v.get<double>();
        if (!(x >= lo && x <= hi))
            fail(key, formatNumbers({x}) + " is outside " + formatNumbers({lo}) + " .. " +
                          formatNumbers({hi}));
        return x;
    }
    int integer(const char* key, int lo, int hi)
    {
        const json& v = take(key);
        if (!v.is_number_integer()) fail(key, "expected a whole number");
        const auto x = v.get<long long>();
        if (x < lo || x > hi)
            fail(key, std::to_string(x) + " is outside " + std::to_string(lo) + " .. " +
                          std::to_string(hi));
        return int(x);
    }
    bool boolean(const char* key)
    {
        const json& v = take(key);
        if (!v.is_boolean()) fail(key, "expected true or false");
        return v.get<bool>();
    }
    std::vector<double> numbers(const char* key, std::size_t count)
    {
        const json& v = take(key);
        const auto problem = "expected " + std::to_string(count) + " numbers [...]";
        if (!v.is_array() || v.size() != count) fail(key, problem);
        std::vector<double> out;
        for (const json& x : v) {
            if (!x.is_number()) fail(key, problem);
            out.push_back(x.get<double>());
        }
        return out;
    }
    /// [r, g, b] with each in 0..1, or "#rrggbb".
    glm::vec3 colour(const char* key)
    {
        const json& v = take(key);
        try {
            if (v.is_string()) return parseColour(v.get<std::string>(), pathOf(key));
        } catch (const Error& e) {
            throw Error(file_.string() + ": " + e.what());
        }
        used_.erase(key);
        const std::vector<double> c = numbers(key, 3);
        for (double x : c)
            if (!(x >= 0.0 && x <= 1.0)) fail(key, "each of r, g, b must be in 0..1");
        return glm::vec3(glm::dvec3(c[0], c[1], c[2]));
    }
    /// Label IDs as --clip-labels takes them ("37,38,41-44"), checked.
    std::string labelIds(const char* key)
    {
        const std::string v = string(key);
        try {
            segmentation::parseLabelIds(v, pathOf(key));
        } catch (const Error& e) {
            throw Error(file_.string() + ": " + e.what());
        }
        return v;
    }
    /// An existing file: absolute, beside the preset, or in a data folder.
    std::string file(const char* key, bool folderAllowed = false)
    {
        const fs::path given = string(key);
        std::vector<fs::path> candidates;
        if (given.is_absolute()) {
            candidates.push_back(given);
        } else {
            candidates.push_back(file_.parent_path() / given);
            for (const fs::path& folder : dataFolders()) candidates.push_back(folder / given);
        }
        std::error_code error;
        for (const fs::path& candidate : candidates)
            if (fs::is_regular_file(candidate, error) || (folderAllowed && fs::is_directory(candidate, error)))
                return candidate.lexically_normal().string();
        std::string looked;
        for (const fs::path& candidate : candidates)
            looked += (looked.empty() ? "" : ", ") + candidate.lexically_normal().string();
        fail(key, given.string() + " not found (looked for " + looked + ")");
    }
    Reader object(const char* key) { return Reader(take(key), pathOf(key), file_); }
    std::vector<Reader> objects(const char* key)
    {
        const json& v = take(key);
        if (!v.is_array()) fail(key, "expected a list [ {...}, ... ]");
        std::vector<Reader> out;
        for (std::size_t i = 0; i < v.size(); ++i)
            out.emplace_back(v[i], pathOf(key) + "[" + std::to_string(i) + "]", file_);
        return out;
    }

    void finish() const
    {
        for (auto it = value_.begin(); it != value_.end(); ++it)
            if (!used_.count(it.key())) fail(it.key(), "unknown key");
    }

    const fs::path& presetFile() const { return file_; }

private:
    const json& value_;
    std::string path_;
    fs::path file_;
    std::set<std::string> used_;
};

TfChoice readTransferFunction(Reader r)
{
    TfChoice tf;
    if (r.has("points")) {
        if (r.has("preset")) r.fail("preset", "give a preset or points, not both");
        render::TransferFunction custom;
        for (Reader point : r.objects("points")) {
            render::TfPoint p;
            p.value = point.number("value", -1e30, 1e30);
            p.colour = point.has("colour") ? glm::dvec3(point.colour("colour")) : glm::dvec3(1.0);
            p.opacity = point.number("opacity", 0.0, 1.0);
            point.finish();
            if (!custom.points.empty() && !(p.value > custom.points.back().value))
                point.failHere("values must increase from point to point");
            custom.points.push_back(p);
        }
        if (custom.points.empty()) r.fail("points", "needs at least one point");
        if (r.has("mode"))
            custom.mode = r.choice("mode", {"composite", "mip"}) == "mip"
                              ? render::RenderMode::MaximumIntensity
                              : render::RenderMode::Composite;
        tf.custom = custom;
    } else {
        if (r.has("mode")) r.fail("mode", "only with points (a preset has its own mode)");
        if (r.has("preset")) tf.preset = r.choice("preset", render::transferFunctionPresetNames());
    }
    for (const char* key : {"window", "level"})
        if (tf.custom && r.has(key)) r.fail(key, "only with a preset (points are in scanner units)");
    if (r.has("window")) tf.window = r.number("window", 1e-9, 1e30);
    if (r.has("level")) tf.level = r.number("level", -1e30, 1e30);
    r.finish();
    return tf;
}

json transferFunctionJson(const TfChoice& tf)
{
    json out = json::object();
    if (tf.custom) {
        json points = json::array();
        for (const render::TfPoint& p : tf.custom->points)
            points.push_back({{"value", p.value},
                              {"colour", {p.colour.r, p.colour.g, p.colour.b}},
                              {"opacity", p.opacity}});
        out["points"] = points;
        out["mode"] = tf.custom->mode == render::RenderMode::MaximumIntensity ? "mip" : "composite";
    } else {
        out["preset"] = tf.preset;
    }
    if (tf.window) out["window"] = *tf.window;
    if (tf.level) out["level"] = *tf.level;
    return out;
}

void readClip(Reader r, ClipOptions& clip)
{
    if (r.has("technique")) clip.technique = r.choice("technique", render::clipTechniqueNames());
    if (r.has("mode")) clip.mode = r.choice("mode", {"probe", "cut"});
    clip.planes.clear();
    if (r.has("planes"))
        for (Reader p : r.objects("planes")) {
            const auto point = p.numbers("point", 3);
            const auto normal = p.numbers("normal", 3);
            if (normal[0] == 0.0 && normal[1] == 0.0 && normal[2] == 0.0)
                p.fail("normal", "must not be zero");
            p.finish();
            clip.planes.push_back(formatNumbers({point[0], point[1], point[2], normal[0], normal[1], normal[2]}));
        }
    if (int(clip.planes.size()) > render::kMaxClipPlanes)
        r.fail("planes", "at most " + std::to_string(render::kMaxClipPlanes) + " clip planes");
    if (!r.has("objects") && clip.planes.empty())
        r.failHere("needs \"objects\": [ {\"labels\": \"37,38\"}, ... ] or \"planes\"");
    clip.objects.clear();
    if (r.has("objects")) for (Reader o : r.objects("objects")) {
        ClipObjectOptions object;
        int sources = 0;
        if (o.has("labels")) object.labels = o.labelIds("labels"), ++sources;
        if (o.has("mesh")) object.mesh = o.file("mesh"), ++sources;
        if (o.has("shape")) {
            object.shape = o.string("shape");
            try {
                segmentation::Shape::parse(object.shape, o.pathOf("shape"));
            } catch (const Error& e) {
                throw Error(o.presetFile().string() + ": " + e.what());
            }
            ++sources;
        }
        if (sources != 1) o.failHere("give exactly one of labels, mesh and shape");
        if (o.has("operation"))
            object.operation = o.choice("operation", {"union", "intersection", "difference"});
        if (o.has("technique")) object.technique = o.choice("technique", render::clipTechniqueNames());
        o.finish();
        clip.objects.push_back(object);
    }
    if (clip.objects.empty() && clip.planes.empty()) r.fail("objects", "needs at least one clip object");
    if (int(clip.objects.size()) > render::kMaxClipObjects)
        r.fail("objects", "at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    if (r.has("transform")) {
        Reader t = r.object("transform");
        if (t.has("translate")) {
            const auto v = t.numbers("translate", 3);
            clip.translate = formatNumbers({v[0], v[1], v[2]});
        }
        if (t.has("rotate")) {
            const auto v = t.numbers("rotate", 3);
            clip.rotate = formatNumbers({v[0], v[1], v[2]});
        }
        if (t.has("scale")) clip.scale = t.number("scale", 1e-6, 1e6);
        t.finish();
    }
    if (r.has("surface_shading")) clip.surfaceShading = r.boolean("surface_shading") ? "on" : "off";
    if (r.has("overlay")) clip.overlay = r.choice("overlay", {"off", "translucent", "wireframe"});
    if (r.has("overlay_opacity")) clip.overlayOpacity = float(r.number("overlay_opacity", 0.01, 1.0));
    if (r.has("resolution")) clip.resolution = r.integer("resolution", 0, 1024);
    if (r.has("peel_layers")) clip.peelLayers = r.integer("peel_layers", 2, 64);
    if (r.has("decimate")) {
        clip.decimate = r.number("decimate", 0.0, 1.0);
        if (clip.decimate > 0.0 && clip.decimate < 0.001)
            r.fail("decimate", "0 (automatic) or a fraction of the triangles, 0.001 .. 1");
    }
    r.finish();
}

void readTags(Reader r, TagOptions& tags)
{
    tags.tags = !r.has("enabled") || r.boolean("enabled") ? "on" : "off";
    if (r.has("labels")) tags.tagLabels = r.labelIds("labels");
    if (r.has("untagged")) tags.untagged = r.choice("untagged", {"shown", "hidden"});
    if (r.has("boundaries")) tags.boundaries = r.choice("boundaries", {"smooth", "nearest"});
    if (r.has("unclipped")) tags.unclipped = r.labelIds("unclipped");
    if (r.has("opacity")) tags.opacity = float(r.number("opacity", 0.0, 10.0));
    tags.styles.clear();
    if (r.has("styles"))
        for (Reader s : r.objects("styles")) {
            TagStyleOptions style;
            if (!s.has("labels")) s.failHere("needs \"labels\": the tagged labels it styles");
            style.labels = s.labelIds("labels");
            if (s.has("colour")) style.colour = s.colour("colour");
            if (s.has("opacity")) style.opacity = float(s.number("opacity", 0.0, 10.0));
            if (s.has("visible")) style.visible = s.boolean("visible");
            if (s.has("clipped")) style.clipped = s.boolean("clipped");
            if (s.has("transfer_function"))
                style.tf = readTransferFunction(s.object("transfer_function"));
            s.finish();
            tags.styles.push_back(style);
        }
    r.finish();
}

void readFade(Reader r, FadeOptions& fade)
{
    if (!r.has("labels")) r.failHere("needs \"labels\": the focus labels");
    fade.labels = r.labelIds("labels");
    if (r.has("width_mm")) fade.widthMm = float(r.number("width_mm", 0.1, 500.0));
    if (r.has("context")) fade.context = float(r.number("context", 0.0, 1.0));
    if (r.has("resolution")) fade.resolution = r.integer("resolution", 4, 1024);
    r.finish();
}

/// `path` as a preset at `presetFile` names it: a bare name for files in a data folder, else
/// relative to the preset's folder.
std::string pathForPreset(const std::string& path, const fs::path& presetFile)
{
    if (path.empty()) return path;
    std::error_code error;
    const fs::path file = fs::weakly_canonical(path, error);
    for (const fs::path& folder : dataFolders()) {
        const fs::path canonicalFolder = fs::weakly_canonical(folder, error);
        if (!error && file.parent_path() == canonicalFolder) return file.filename().string();
    }
    const fs::path folder = fs::weakly_canonical(fs::absolute(presetFile).parent_path(), error);
    const fs::path relative = file.lexically_relative(folder);
    return relative.empty() ? file.string() : relative.generic_string();
}

json vectorJson(const std::string& text, const std::string& flag)
{
    const glm::dvec3 v = parseVector(text, flag);
    return {v.x, v.y, v.z};
}

} // namespace

std::vector<fs::path> presetFolders()
{
    std::vector<fs::path> candidates;
    if (const char* env = std::getenv("VOLCLIP_PRESETS")) candidates.emplace_back(env);
    std::error_code error;
    const fs::path exe = fs::read_symlink("/proc/self/exe", error);
    if (!error) candidates.push_back(exe.parent_path() / "../share/volclip/presets");
#ifdef VOLCLIP_SOURCE_PRESETS
    candidates.emplace_back(VOLCLIP_SOURCE_PRESETS);
#endif
    std::vector<fs::path> folders;
    for (const fs::path& folder : candidates)
        if (fs::is_directory(folder, error)) folders.push_back(folder.lexically_normal());
    return folders;
}

std::vector<std::string> shippedPresetNames()
{
    for (const fs::path& folder : presetFolders()) {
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

fs::path findPreset(const std::string& fileOrName)
{
    std::error_code error;
    if (fs::is_regular_file(fileOrName, error)) return fileOrName;
    const bool isName = fileOrName.find('/') == std::string::npos &&
                        fs::path(fileOrName).extension() != ".json" && !fileOrName.empty();
    if (isName)
        for (const fs::path& folder : presetFolders())
            if (fs::is_regular_file(folder / (fileOrName + ".json"), error))
                return folder / (fileOrName + ".json");
    std::string names;
    for (const std::string& name : shippedPresetNames()) names += (names.empty() ? "" : ", ") + name;
    throw Error("--preset " + fileOrName + ": no such file" +
                (isName ? " or shipped preset (shipped: " + (names.empty() ? "none found" : names) + ")"
                        : ""));
}

void applyPreset(const fs::path& file, SceneOptions& options)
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
        r.failHere("not a volclip preset (no \"volclip_preset\": " + std::to_string(kPresetVersion) +
                   " key)");
    const int version = r.integer("volclip_preset", 1, 1 << 20);
    if (version > kPresetVersion)
        r.fail("volclip_preset", "version " + std::to_string(version) +
                                     " is newer than this volclip reads (" +
                                     std::to_string(kPresetVersion) + ")");
    if (r.has("name")) r.string("name");
    if (r.has("description")) r.string("description");
    // A DICOM series is a folder.
    if (r.has("volume")) options.volumePath = r.file("volume", true);
    if (r.has("volume_frame")) options.frame = r.integer("volume_frame", 0, 1 << 30);
    if (r.has("volume_series")) options.series = r.string("volume_series");
    if (r.has("labels")) options.clip.labelsPath = r.file("labels");
    if (r.has("label_table")) options.tags.labelTable = r.file("label_table");
    if (r.has("transfer_function")) options.tf = readTransferFunction(r.object("transfer_function"));
    if (r.has("render")) {
        Reader s = r.object("render");
        if (s.has("size")) {
            const json& size = s.take("size");
            if (!size.is_array() || size.size() != 2 || !size[0].is_number_integer() ||
                !size[1].is_number_integer())
                s.fail("size", "expected [width, height]");
            options.size = std::to_string(size[0].get<long long>()) + "x" +
                           std::to_string(size[1].get<long long>());
            try {
                parseSize(options.size, s.pathOf("size"));
            } catch (const Error& e) {
                throw Error(file.string() + ": " + e.what());
            }
        }
        if (s.has("step")) options.stepVoxels = float(s.number("step", 0.01, 8.0));
        if (s.has("shading")) options.shading = s.boolean("shading") ? "on" : "off";
        if (s.has("background")) {
            const glm::vec3 c = s.colour("background");
            options.background = formatNumbers({c.r, c.g, c.b});
        }
        s.finish();
    }
    if (r.has("camera")) {
        Reader c = r.object("camera");
        if (c.has("azimuth")) options.azimuthDeg = c.number("azimuth", -3600.0, 3600.0);
        if (c.has("elevation")) options.elevationDeg = c.number("elevation", -90.0, 90.0);
        if (c.has("zoom")) options.zoom = c.number("zoom", 1e-3, 1e3);
        if (c.has("view_up")) {
            const auto v = c.numbers("view_up", 3);
            options.viewUp = formatNumbers({v[0], v[1], v[2]});
        }
        if (c.has("target")) {
            const auto v = c.numbers("target", 3);
            options.target = formatNumbers({v[0], v[1], v[2]});
        }
        c.finish();
    }
    if (r.has("clip")) readClip(r.object("clip"), options.clip);
    if (r.has("tags")) readTags(r.object("tags"), options.tags);
    if (r.has("fade")) readFade(r.object("fade"), options.fade);
    r.finish();
}

json presetFromOptions(const SceneOptions& options, const fs::path& presetFile)
{
    json preset = {{"volclip_preset", kPresetVersion}};
    preset["name"] = presetFile.stem().string();
    if (!options.volumePath.empty()) preset["volume"] = pathForPreset(options.volumePath, presetFile);
    if (options.frame) preset["volume_frame"] = *options.frame;
    if (!options.series.empty()) preset["volume_series"] = options.series;
    if (!options.clip.labelsPath.empty())
        preset["labels"] = pathForPreset(options.clip.labelsPath, presetFile);
    if (!options.tags.labelTable.empty())
        preset["label_table"] = pathForPreset(options.tags.labelTable, presetFile);
    preset["transfer_function"] = transferFunctionJson(options.tf);
    const glm::ivec2 size = parseSize(options.size, "--size");
    const glm::vec3 background = parseColour(options.background, "--background");
    preset["render"] = {{"size", {size.x, size.y}},
                        {"step", options.stepVoxels},
                        {"background", {background.r, background.g, background.b}}};
    if (!options.shading.empty()) preset["render"]["shading"] = options.shading == "on";
    preset["camera"] = {{"azimuth", options.azimuthDeg},
                        {"elevation", options.elevationDeg},
                        {"zoom", options.zoom},
                        {"view_up", vectorJson(options.viewUp, "--view-up")}};
    if (!options.target.empty()) preset["camera"]["target"] = vectorJson(options.target, "--camera-target");
    const ClipOptions& clip = options.clip;
    if (clip.any() || !clip.planes.empty()) {
        json objects = json::array();
        for (const ClipObjectOptions& o : clip.any() ? clip.objectList() : std::vector<ClipObjectOptions>{}) {
            json object = json::object();
            if (!o.labels.empty()) object["labels"] = o.labels;
            if (!o.mesh.empty()) object["mesh"] = pathForPreset(o.mesh, presetFile);
            if (!o.shape.empty()) object["shape"] = o.shape;
            object["operation"] = o.operation;
            if (!o.technique.empty()) object["technique"] = o.technique;
            objects.push_back(object);
        }
        preset["clip"] = {
            {"technique", clip.technique},
            {"mode", clip.mode},
            {"objects", objects},
            {"transform", {{"translate", vectorJson(clip.translate, "--clip-translate")},
                           {"rotate", vectorJson(clip.rotate, "--clip-rotate")},
                           {"scale", clip.scale}}},
            {"surface_shading", clip.surfaceShading == "on"},
            {"overlay", clip.overlay == "on" ? "translucent" : clip.overlay},
            {"overlay_opacity", clip.overlayOpacity},
            {"resolution", clip.resolution},
            {"peel_layers", clip.peelLayers},
            {"decimate", clip.decimate},
        };
        if (objects.empty()) preset["clip"].erase("objects");
        if (!clip.planes.empty()) {
            json planes = json::array();
            for (const std::string& text : clip.planes) {
                const render::ClipPlane p = parseClipPlane(text, "--clip-plane");
                planes.push_back({{"point", {p.pointWorld.x, p.pointWorld.y, p.pointWorld.z}},
                                  {"normal", {p.normalWorld.x, p.normalWorld.y, p.normalWorld.z}}});
            }
            preset["clip"]["planes"] = planes;
        }
    }
    const TagOptions& tags = options.tags;
    if (tags.tags == "on") {
        json t = {{"enabled", true},
                  {"untagged", tags.untagged},
                  {"boundaries", tags.boundaries},
                  {"opacity", tags.opacity}};
        if (!tags.tagLabels.empty()) t["labels"] = tags.tagLabels;
        if (!tags.unclipped.empty()) t["unclipped"] = tags.unclipped;
        json styles = json::array();
        for (const TagStyleOptions& style : tags.allStyles()) {
            json s = {{"labels", style.labels}};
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
    if (!options.fade.labels.empty())
        preset["fade"] = {{"labels", options.fade.labels},
                          {"width_mm", options.fade.widthMm},
                          {"context", options.fade.context},
                          {"resolution", options.fade.resolution}};
    return preset;
}

} // namespace volclip::app
