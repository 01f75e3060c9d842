#include "volclip/scene/Scene.h"

#include "volclip/io/Mesh.h"
#include "volclip/io/Phantom.h"
#include "volclip/io/RawImage.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Resample.h"
#include "volclip/segmentation/Surface.h"
#include "volclip/segmentation/TagVolume.h"

#include <algorithm>
#include <limits>
#include <map>
#include <set>

namespace volclip::scene {

namespace fs = std::filesystem;

namespace {

/// Label surfaces of up to this many triangles are decimated to it for clipping: each depth
/// layer renders the whole mesh, and a smoothed surface has far more triangles than its shape
/// needs (AAL hippocampi: 19 216 -> 6 000 changes the volume by 0.3 %).
constexpr std::size_t kAutomaticClipTriangles = 6000;
constexpr std::size_t kLargestAutomaticDecimation = 60000;

void boundsOf(const io::Mesh& mesh, glm::dvec3& lo, glm::dvec3& hi)
{
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
}

/// A build's stages in order, each with its share of the whole, so the fraction reported
/// grows with the work done.
class Stages {
public:
    explicit Stages(const Progress& progress) : progress_(progress) {}

    /// Start a stage of weight `share` (of 1): reports it, or throws Cancelled.
    void begin(std::string_view name, double share)
    {
        if (progress_.cancel && progress_.cancel->load()) throw Cancelled();
        if (progress_.report) progress_.report(name, std::min(done_, 1.0));
        done_ += share;
    }
    /// Skip a stage that has nothing to do.
    void skip(double share) { done_ += share; }
    void finish()
    {
        if (progress_.cancel && progress_.cancel->load()) throw Cancelled();
        if (progress_.report) progress_.report("done", 1.0);
    }

private:
    const Progress& progress_;
    double done_ = 0.0;
};

/// A label map that lies wholly outside the volume cannot clip, tag or fade any of it: most
/// likely a map of another subject or space, so it is refused rather than ignored.
void requireOverlap(const io::Grid& volume, const io::Grid& labels, const fs::path& labelsPath)
{
    glm::dvec3 volumeLow, volumeHigh, labelsLow, labelsHigh;
    volume.worldBox(volumeLow, volumeHigh);
    labels.worldBox(labelsLow, labelsHigh);
    if (glm::all(glm::lessThan(labelsLow, volumeHigh)) &&
        glm::all(glm::lessThan(volumeLow, labelsHigh)))
        return;
    throw Error(labelsPath.string() + ": the label map's grid (world box " +
                formatNumbers({labelsLow.x, labelsLow.y, labelsLow.z}) + " to " +
                formatNumbers({labelsHigh.x, labelsHigh.y, labelsHigh.z}) +
                " mm) does not overlap the volume's (" +
                formatNumbers({volumeLow.x, volumeLow.y, volumeLow.z}) + " to " +
                formatNumbers({volumeHigh.x, volumeHigh.y, volumeHigh.z}) +
                " mm): is it of another subject or space?");
}

void checkPlanes(const std::vector<render::ClipPlane>& planes)
{
    if (int(planes.size()) > render::kMaxClipPlanes)
        throw SpecError("clip.planes",
                        "at most " + std::to_string(render::kMaxClipPlanes) + " clip planes");
    for (std::size_t i = 0; i < planes.size(); ++i)
        if (glm::length(planes[i].normalWorld) == 0.0)
            throw SpecError("clip.planes[" + std::to_string(i) + "]", "the normal is zero");
}

/// The volume of a spec, with the warnings it gives.
struct LoadedVolume {
    std::shared_ptr<const io::Volume> volume;
    std::string name;
    std::vector<std::string> warnings;
};

LoadedVolume loadVolume(const SceneSpec& spec)
{
    LoadedVolume loaded;
    fs::path path = spec.volume;
    if (path.empty()) path = demoVolumePath();
    if (path.empty()) {
        loaded.volume = std::make_shared<io::Volume>(io::makePhantom().volume);
        loaded.name = "phantom";
        return loaded;
    }
    const io::RawImage raw =
        io::readImage(path, io::ImageReadOptions{spec.frame.value_or(0), spec.series});
    if (raw.frames > 1 && !spec.frame)
        loaded.warnings.push_back(path.string() + " has " + std::to_string(raw.frames) +
                                  " frames (4D); showing frame 0");
    io::Volume volume = io::volumeFromRaw(raw, path.string());
    const glm::ivec3 dims = volume.grid.dims;
    if (glm::any(glm::greaterThan(dims, glm::ivec3(kMaxVolumeSide)))) {
        volume = segmentation::downsampledToFit(volume, kMaxVolumeSide);
        const glm::ivec3 fit = volume.grid.dims;
        loaded.warnings.push_back(
            path.string() + " has " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
            std::to_string(dims.z) + " voxels, more than " + std::to_string(kMaxVolumeSide) +
            " along an axis (the largest 3D texture every OpenGL 4.5 GPU holds); showing it "
            "downsampled to " +
            std::to_string(fit.x) + "x" + std::to_string(fit.y) + "x" + std::to_string(fit.z) +
            " (blocks of voxels averaged)");
    }
    loaded.volume = std::make_shared<io::Volume>(std::move(volume));
    loaded.name = path.string();
    return loaded;
}

/// The label map an object, tags or fading of the spec needs, or the error saying it is missing.
const io::LabelMap& requireLabels(const LabelInput& labels, const std::string& field,
                                  const std::string& what)
{
    if (!labels.map) throw SpecError(field, what + " need a label map (labels)");
    return *labels.map;
}

/// The window of the spec's transfer function over the volume's default.
render::Window windowFor(const TransferFunctionSpec& tf, const render::Window& volumeWindow)
{
    if (!tf.window && !tf.level) return volumeWindow;
    const double width = tf.window.value_or(volumeWindow.high - volumeWindow.low);
    const double level = tf.level.value_or(0.5 * (volumeWindow.low + volumeWindow.high));
    return render::Window::fromWidthLevel(width, level);
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Specs

render::TransferFunction TransferFunctionSpec::resolve(const render::Window& volumeWindow) const
{
    if (points) return *points;
    return render::transferFunctionPreset(preset, windowFor(*this, volumeWindow));
}

ClipObjectSpec ClipObjectSpec::ofLabels(LabelIds ids)
{
    ClipObjectSpec object;
    object.source = ClipSource::Labels;
    object.labels = std::move(ids);
    return object;
}

ClipObjectSpec ClipObjectSpec::ofMesh(fs::path file)
{
    ClipObjectSpec object;
    object.source = ClipSource::Mesh;
    object.mesh = std::move(file);
    return object;
}

ClipObjectSpec ClipObjectSpec::ofShape(const segmentation::Shape& shape)
{
    ClipObjectSpec object;
    object.source = ClipSource::Shape;
    object.shape = shape;
    return object;
}

std::string ClipObjectSpec::describe() const
{
    switch (source) {
    case ClipSource::Labels: return "labels " + segmentation::formatLabelIds(labels);
    case ClipSource::Mesh: return "mesh " + mesh.string();
    case ClipSource::Shape: return "shape " + shape.text();
    }
    return "?";
}

bool ClipSpec::sameGeometry(const ClipSpec& other) const
{
    return objects == other.objects && technique == other.technique &&
           resolution == other.resolution && smoothIterations == other.smoothIterations &&
           decimate == other.decimate;
}

// ---------------------------------------------------------------------------------------------
// Parts

fs::path demoVolumePath()
{
    const fs::path colin = "/usr/share/mricron/templates/ch2.nii.gz";
    return fs::exists(colin) ? colin : fs::path{};
}

render::Window defaultWindow(const io::Volume& volume)
{
    render::Window window{volume.minValue, volume.percentile(0.999)};
    if (!(window.high > window.low)) window.high = std::max(volume.maxValue, window.low + 1.0);
    return window;
}

render::OrbitCamera cameraFor(const CameraSpec& spec, const io::Grid& grid)
{
    render::OrbitCamera camera = render::OrbitCamera::framing(grid);
    camera.azimuthDeg = spec.azimuthDeg;
    camera.elevationDeg = spec.elevationDeg;
    camera.zoom = spec.zoom;
    const glm::dvec3 up = spec.viewUp;
    // The view direction at azimuth 0 is anterior; an up along it leaves no picture plane.
    if (glm::length(up) == 0.0 ||
        glm::length(glm::cross(up, camera.front)) < 1e-6 * glm::length(up))
        throw SpecError("camera.view_up", formatNumbers({up.x, up.y, up.z}) +
                                              ": must not be zero or point along the view "
                                              "direction (0,1,0)");
    camera.viewUp = up;
    if (spec.targetMm) camera.target = *spec.targetMm;
    return camera;
}

glm::dmat4 clipTransform(const ClipSpec& clip, const render::ClipSet& clips)
{
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    for (const render::ClipObject& object : clips.objects)
        if (object.mesh) boundsOf(*object.mesh, lo, hi);
    if (!(lo.x <= hi.x)) return glm::dmat4(1.0);
    return render::transformAboutCentre(0.5 * (lo + hi), clip.translateMm, clip.rotateDeg,
                                        clip.scale);
}

void applyClipAppearance(const ClipSpec& clip, render::ClipSet& clips)
{
    checkPlanes(clip.planes);
    clips.planes = clip.planes;
    clips.mode = clip.mode;
    clips.maxPeelLayers = clip.peelLayers;
    clips.surfaceShadingVoxels = clip.surfaceShading ? 3.0f : 0.0f;
    clips.overlayOpacity = clip.overlay == OverlayStyle::Off ? 0.0f : clip.overlayOpacity;
    clips.overlayWireframe = clip.overlay == OverlayStyle::Wireframe;
    const glm::dmat4 worldFromObject = clipTransform(clip, clips);
    for (render::ClipObject& object : clips.objects) object.worldFromObject = worldFromObject;
}

render::ClipSet buildClipSet(const ClipSpec& spec, const io::Volume& volume,
                             const LabelInput& labelInput, const Progress& progress,
                             std::vector<std::string>* warnings)
{
    render::ClipSet clips;
    checkPlanes(spec.planes);
    if (int(spec.objects.size()) > render::kMaxClipObjects)
        throw SpecError("clip.objects",
                        "at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    const io::Grid clipGrid = spec.resolution > 0
                                  ? segmentation::gridWithResolution(volume.grid, spec.resolution)
                                  : volume.grid;
    const glm::dvec3 spacing = clipGrid.spacingMm();
    const float band = float(4.0 * std::min({spacing.x, spacing.y, spacing.z}));
    Stages stages(progress);
    const double share = spec.objects.empty() ? 0.0 : 1.0 / double(spec.objects.size());

    for (std::size_t i = 0; i < spec.objects.size(); ++i) {
        const ClipObjectSpec& object = spec.objects[i];
        const std::string field = "clip.objects[" + std::to_string(i) + "]";
        stages.begin("clip object " + std::to_string(i + 1) + " of " +
                         std::to_string(spec.objects.size()),
                     share);
        render::ClipObject clip;
        clip.technique = object.technique.value_or(spec.technique);
        clip.operation = object.operation;
        const bool voxel = !render::isDepthTechnique(clip.technique);
        std::optional<segmentation::Mask> maskOnClipGrid;
        switch (object.source) {
        case ClipSource::Labels: {
            const io::LabelMap& labels =
                requireLabels(labelInput, field + ".labels", "clip objects of labels");
            if (object.labels.empty()) throw SpecError(field + ".labels", "no labels given");
            segmentation::requirePresent(object.labels, labels, labelInput.name);
            segmentation::SurfaceOptions surface;
            surface.smoothIterations = spec.smoothIterations;
            // The mesh comes from the label map's own grid; the field from the labels resampled
            // onto the clip grid, so both sit where the labels are in the world.
            io::Mesh mesh = segmentation::surfaceFromMask(
                segmentation::maskOfLabels(labels, object.labels), surface);
            double keep = spec.decimate;
            const std::size_t triangles = mesh.triangles.size();
            if (keep == 0.0 && triangles > kAutomaticClipTriangles &&
                triangles <= kLargestAutomaticDecimation)
                keep = double(kAutomaticClipTriangles) / double(triangles);
            if (keep > 0.0 && keep < 1.0) mesh = segmentation::decimateMesh(mesh, keep);
            clip.mesh = std::make_shared<io::Mesh>(std::move(mesh));
            if (voxel)
                maskOnClipGrid = segmentation::maskOfLabels(
                    segmentation::resampleNearest(labels, clipGrid), object.labels);
            break;
        }
        case ClipSource::Mesh: {
            auto mesh = std::make_shared<io::Mesh>(io::readMesh(object.mesh));
            segmentation::requireClosedManifold(*mesh, object.mesh.string());
            clip.mesh = std::move(mesh);
            break;
        }
        case ClipSource::Shape:
            clip.mesh = std::make_shared<io::Mesh>(object.shape.mesh(96));
            break;
        }
        if (voxel) {
            segmentation::DistanceField distances;
            if (maskOnClipGrid)
                distances = segmentation::distanceFromMask(*maskOnClipGrid, band);
            else if (object.source == ClipSource::Shape)
                distances = segmentation::distanceFromShape(object.shape, clipGrid, band);
            else
                distances = segmentation::distanceFromMesh(*clip.mesh, clipGrid, band);
            const bool distance = clip.technique == render::ClipTechnique::VoxelDistance;
            clip.volume = std::make_shared<io::ClipVolume>(segmentation::clipFieldFrom(
                distances, distance ? segmentation::ClipFieldKind::Distance
                                    : segmentation::ClipFieldKind::Binary));
        }
        clips.objects.push_back(std::move(clip));
    }
    applyClipAppearance(spec, clips);
    if (warnings) addOutsideWarnings(spec, clips, volume, *warnings);
    return clips;
}

void addOutsideWarnings(const ClipSpec& spec, const render::ClipSet& clips,
                        const io::Volume& volume, std::vector<std::string>& warnings)
{
    // A clip object that misses the volume box is allowed, but almost surely a mistake.
    const glm::dmat4 voxelFromWorld = volume.grid.voxelFromWorld();
    for (std::size_t i = 0; i < clips.objects.size() && i < spec.objects.size(); ++i) {
        const render::ClipObject& clip = clips.objects[i];
        glm::dvec3 lo(std::numeric_limits<double>::infinity());
        glm::dvec3 hi(-std::numeric_limits<double>::infinity());
        for (const glm::vec3& p : clip.mesh->positions) {
            const glm::dvec3 v(voxelFromWorld * clip.worldFromObject *
                               glm::dvec4(glm::dvec3(p), 1.0));
            lo = glm::min(lo, v);
            hi = glm::max(hi, v);
        }
        const glm::dvec3 boxHi = glm::dvec3(volume.grid.dims) - 0.5;
        if (glm::any(glm::lessThan(hi, glm::dvec3(-0.5))) || glm::any(glm::greaterThan(lo, boxHi)))
            warnings.push_back("clip object " + spec.objects[i].describe() +
                               " lies outside the volume");
    }
}

render::TagSet buildTagSet(const TagSpec& spec, const io::Volume& volume,
                           const LabelInput& labelInput, const std::optional<io::LabelTable>& table,
                           const render::Window& window)
{
    render::TagSet set;
    if (!spec.enabled) return set;
    const io::LabelMap& map = requireLabels(labelInput, "tags", "tags");
    const std::string& mapName = labelInput.name;
    std::vector<std::uint16_t> ids = spec.labels;
    if (ids.empty()) {
        ids = map.distinctLabels();
        if (ids.empty()) throw Error(mapName + ": no labels to tag");
    } else {
        segmentation::requirePresent(ids, map, mapName);
    }
    if (int(ids.size()) > render::kMaxTags)
        throw Error(mapName + ": " + std::to_string(ids.size()) + " labels are more than the " +
                    std::to_string(render::kMaxTags) + " tags one render holds");
    std::set<std::uint16_t> unclipped;
    for (std::uint16_t id : spec.unclipped) {
        if (!std::binary_search(ids.begin(), ids.end(), id))
            throw SpecError("tags.unclipped", "label " + std::to_string(id) + " is not tagged");
        unclipped.insert(id);
    }

    // Tag i + 1 for ids[i]; every other label untagged.
    std::vector<std::uint16_t> tagOf(65536, 0);
    std::map<std::uint16_t, std::uint16_t> groupOf;
    for (std::size_t i = 0; i < ids.size(); ++i) {
        tagOf[ids[i]] = std::uint16_t(i + 1);
        groupOf[ids[i]] = std::uint16_t(i + 1);
        render::TagStyle style;
        style.colour = io::paletteColour(ids[i]);
        if (table) {
            const auto entry = table->entries.find(ids[i]);
            if (entry != table->entries.end()) {
                style.name = entry->second.name;
                if (entry->second.hasColour)
                    style.colour = glm::vec3(entry->second.colour) / 255.0f;
            }
        }
        if (style.name.empty()) style.name = "label " + std::to_string(ids[i]);
        style.opacity = spec.opacity;
        style.clipped = !unclipped.count(ids[i]);
        set.styles.push_back(style);
    }
    // Later styles win.
    for (std::size_t s = 0; s < spec.styles.size(); ++s) {
        const TagStyleSpec& style = spec.styles[s];
        render::TransferFunction tf;
        if (style.tf) tf = style.tf->resolve(window);
        for (std::uint16_t id : style.labels) {
            if (tagOf[id] == 0)
                throw SpecError("tags.styles[" + std::to_string(s) + "]",
                                segmentation::formatLabelIds(style.labels) + ": label " +
                                    std::to_string(id) + " is not tagged");
            render::TagStyle& target = set.styles[tagOf[id] - 1];
            if (style.colour) target.colour = *style.colour;
            if (style.opacity) target.opacity = *style.opacity;
            if (style.visible) target.visible = *style.visible;
            if (style.clipped) target.clipped = *style.clipped;
            if (style.tf) target.tf = tf;
        }
    }
    set.tags =
        std::make_shared<io::LabelMap>(segmentation::makeTagVolume(map, volume.grid, groupOf));
    set.untagged.visible = spec.untagged == Untagged::Shown;
    set.smoothBoundaries = spec.boundaries == TagBoundaries::Smooth;
    return set;
}

render::FadeField buildFadeField(const FadeSpec& spec, const io::Volume& volume,
                                 const LabelInput& labelInput)
{
    render::FadeField fade;
    if (spec.labels.empty()) return fade;
    const io::LabelMap& labels = requireLabels(labelInput, "fade.labels", "fading");
    segmentation::requirePresent(spec.labels, labels, labelInput.name);
    // Fading is smooth by nature: a coarser grid than the volume's is enough (and small).
    const int longest = std::max({volume.grid.dims.x, volume.grid.dims.y, volume.grid.dims.z});
    const io::Grid grid =
        segmentation::gridWithResolution(volume.grid, std::min(spec.resolution, longest));
    const segmentation::Mask focus =
        segmentation::maskOfLabels(segmentation::resampleNearest(labels, grid), spec.labels);
    if (focus.count() == 0)
        throw SpecError("fade.labels", segmentation::formatLabelIds(spec.labels) +
                                           ": the labels vanish on the fade grid; raise the fade "
                                           "resolution");
    const segmentation::DistanceField distance =
        segmentation::distanceFromMask(focus, spec.widthMm);
    fade.grid = grid;
    fade.weights = segmentation::fadeWeights(distance, spec.widthMm, spec.context);
    return fade;
}

// ---------------------------------------------------------------------------------------------
// The builder

struct SceneBuilder::Cache {
    // Each part with the spec it was made from.
    struct VolumeKey {
        fs::path path;
        std::optional<int> frame;
        std::string series;
        bool operator==(const VolumeKey&) const = default;
    };
    std::optional<VolumeKey> volumeKey;
    LoadedVolume volume;

    std::optional<fs::path> labelsKey;
    std::shared_ptr<const io::LabelMap> labelMap;
    std::optional<std::pair<fs::path, fs::path>> tableKey;
    std::optional<io::LabelTable> labelTable;
    int tableVersion = 0;

    // Valid for the volume and label map above.
    int inputsVersion = 0;
    std::optional<std::pair<int, ClipSpec>> clipKey;
    render::ClipSet clips;
    std::optional<std::tuple<int, int, TagSpec, render::Window>> tagKey;
    render::TagSet tags;
    std::optional<std::pair<int, FadeSpec>> fadeKey;
    render::FadeField fade;
};

SceneBuilder::SceneBuilder() : cache_(std::make_unique<Cache>()) {}
SceneBuilder::~SceneBuilder() = default;

Scene SceneBuilder::build(const SceneSpec& spec, const Progress& progress)
{
    // Work on a copy, so a failed or cancelled build leaves the cache as it was.
    Cache next = *cache_;
    Counts counts = counts_;
    Stages stages(progress);

    const Cache::VolumeKey volumeKey{spec.volume, spec.frame, spec.series};
    if (next.volumeKey != volumeKey) {
        stages.begin("reading the volume", 0.3);
        next.volume = loadVolume(spec);
        next.volumeKey = volumeKey;
        ++next.inputsVersion;
        ++counts.volumeReads;
    } else {
        stages.skip(0.3);
    }
    const io::Volume& volume = *next.volume.volume;

    if (next.labelsKey != spec.labels) {
        stages.begin("reading the label map", 0.1);
        next.labelMap = spec.labels.empty()
                            ? nullptr
                            : std::make_shared<const io::LabelMap>(io::readLabelMap(spec.labels));
        next.labelsKey = spec.labels;
        ++next.inputsVersion;
        if (next.labelMap) ++counts.labelReads;
    } else {
        stages.skip(0.1);
    }
    if (next.labelMap) requireOverlap(volume.grid, next.labelMap->grid, spec.labels);
    const std::pair tableKey{spec.labels, spec.labelTable};
    if (next.tableKey != tableKey) {
        next.labelTable.reset();
        // A table names the labels of a label map: without one it is not read.
        if (!spec.labels.empty())
            next.labelTable = spec.labelTable.empty() ? io::findLabelTableBeside(spec.labels)
                                                      : io::readLabelTable(spec.labelTable);
        next.tableKey = tableKey;
        ++next.tableVersion;
    }
    const LabelInput labelInput{next.labelMap.get(), spec.labels.string()};

    Scene scene;
    scene.volume = next.volume.volume;
    scene.volumeName = next.volume.name;
    scene.window = windowFor(spec.tf, defaultWindow(volume));
    if (spec.tf.points && (spec.tf.window || spec.tf.level))
        throw SpecError("transfer_function.window",
                        "the transfer function has control points in scanner units; give a "
                        "preset too to lay one over a window");
    scene.tf = spec.tf.resolve(scene.window);
    scene.camera = cameraFor(spec.camera, volume.grid);
    scene.settings.size = spec.render.size;
    scene.settings.stepVoxels = spec.render.stepVoxels;
    scene.settings.shading = spec.render.shading.value_or(scene.tf.shading);
    scene.settings.background = spec.render.background;

    // What applyClipAppearance sets does not key the cache: ClipSpec::sameGeometry says what does.
    if (!next.clipKey || next.clipKey->first != next.inputsVersion ||
        !next.clipKey->second.sameGeometry(spec.clip)) {
        stages.begin("building the clip objects", 0.4);
        Progress inner;
        inner.cancel = progress.cancel;
        if (progress.report) {
            const double start = 0.4;
            inner.report = [&progress, start](std::string_view stage, double fraction) {
                progress.report(stage, start + 0.4 * fraction);
            };
        }
        next.clips = buildClipSet(spec.clip, volume, labelInput, inner);
        next.clipKey.emplace(next.inputsVersion, spec.clip);
        ++counts.clipBuilds;
    } else {
        stages.skip(0.4);
    }
    scene.clips = next.clips;
    applyClipAppearance(spec.clip, scene.clips);
    std::vector<std::string> clipWarnings;
    addOutsideWarnings(spec.clip, scene.clips, volume, clipWarnings);

    const std::tuple tagKey{next.inputsVersion, next.tableVersion, spec.tags, scene.window};
    if (next.tagKey != tagKey) {
        stages.begin("tagging the labels", 0.15);
        next.tags = buildTagSet(spec.tags, volume, labelInput, next.labelTable, scene.window);
        next.tagKey = tagKey;
        if (spec.tags.enabled) ++counts.tagBuilds;
    } else {
        stages.skip(0.15);
    }
    scene.tags = next.tags;

    const std::pair fadeKey{next.inputsVersion, spec.fade};
    if (next.fadeKey != fadeKey) {
        stages.begin("fading", 0.05);
        next.fade = buildFadeField(spec.fade, volume, labelInput);
        next.fadeKey = fadeKey;
        if (!spec.fade.labels.empty()) ++counts.fadeBuilds;
    } else {
        stages.skip(0.05);
    }
    scene.fade = next.fade;
    scene.labelMap = next.labelMap;
    scene.labelTable = next.labelTable;
    scene.warnings = next.volume.warnings;
    scene.warnings.insert(scene.warnings.end(), clipWarnings.begin(), clipWarnings.end());
    stages.finish();

    *cache_ = std::move(next);
    counts_ = counts;
    return scene;
}

Scene build(const SceneSpec& spec, const Progress& progress)
{
    SceneBuilder builder;
    return builder.build(spec, progress);
}

} // namespace volclip::scene
