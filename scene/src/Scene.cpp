#include "volclip/scene/Scene.h"

#include "volclip/io/Mesh.h"
#include "volclip/io/Phantom.h"
#include "volclip/io/RawImage.h"
#include "volclip/scene/Overlays.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Resample.h"
#include "volclip/segmentation/Surface.h"
#include "volclip/segmentation/TagVolume.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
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
/// grows with the work done. Stages skipped (their part re-used) count for nothing: a build that
/// only re-tags reports its tagging from 0 to nearly 1, not from 0.8 to 0.95, so that a front
/// end's bar fills with the work there is.
class Stages {
public:
    explicit Stages(const Progress& progress) : progress_(progress) {}

    /// Start a stage of weight `share` (of 1): reports it, or throws Cancelled.
    void begin(std::string_view name, double share)
    {
        if (progress_.cancel && progress_.cancel->load()) throw Cancelled();
        report(name, done_);
        done_ += share;
    }
    /// Skip a stage that has nothing to do.
    void skip(double share)
    {
        done_ += share;
        skipped_ += share;
    }
    /// The progress of the stage begun last, of `share`: its own fractions (0..1) reported
    /// as the part of the whole it is, cancelled with the build. Valid while this lives.
    Progress nested(double share) const
    {
        Progress inner;
        inner.cancel = progress_.cancel;
        if (progress_.report)
            inner.report = [this, start = done_ - share, share](std::string_view stage,
                                                                double fraction) {
                report(stage, start + share * fraction);
            };
        return inner;
    }
    void finish()
    {
        if (progress_.cancel && progress_.cancel->load()) throw Cancelled();
        if (progress_.report) progress_.report("done", 1.0);
    }

private:
    /// `done` of the whole, the skipped stages taken out.
    void report(std::string_view stage, double done) const
    {
        if (!progress_.report) return;
        const double toDo = 1.0 - skipped_;
        progress_.report(stage, toDo > 1e-9 ? std::clamp((done - skipped_) / toDo, 0.0, 1.0) : 1.0);
    }

    const Progress& progress_;
    double done_ = 0.0;
    double skipped_ = 0.0;
};

/// Why a label map cannot go with the volume, or "" when it can. A label map that lies wholly
/// outside the volume cannot clip, tag or fade any of it: most likely a map of another subject or
/// space, so it is refused rather than ignored.
std::string overlapProblem(const io::Grid& volume, const io::Grid& labels,
                           const std::string& what = "the label map")
{
    glm::dvec3 volumeLow, volumeHigh, labelsLow, labelsHigh;
    volume.worldBox(volumeLow, volumeHigh);
    labels.worldBox(labelsLow, labelsHigh);
    if (glm::all(glm::lessThan(labelsLow, volumeHigh)) &&
        glm::all(glm::lessThan(volumeLow, labelsHigh)))
        return "";
    return what + "'s grid (world box " + formatNumbers({labelsLow.x, labelsLow.y, labelsLow.z}) +
           " to " + formatNumbers({labelsHigh.x, labelsHigh.y, labelsHigh.z}) +
           " mm) does not overlap the volume's (" +
           formatNumbers({volumeLow.x, volumeLow.y, volumeLow.z}) + " to " +
           formatNumbers({volumeHigh.x, volumeHigh.y, volumeHigh.z}) +
           " mm): is it of another subject or space?";
}

void requireOverlap(const io::Grid& volume, const io::Grid& labels, const fs::path& labelsPath)
{
    const std::string problem = overlapProblem(volume, labels);
    if (!problem.empty()) throw Error(labelsPath.string() + ": " + problem);
}

/// A further label map (SceneSpec::moreLabels) as read, with the table beside it.
struct AddedLabels {
    fs::path path;
    std::shared_ptr<const io::LabelMap> map;
    std::optional<io::LabelTable> table;
};

/// The label maps of a spec merged into one.
struct MergedLabels {
    std::shared_ptr<const io::LabelMap> map;
    std::vector<LabelSource> sources;
    std::vector<std::string> warnings;
};

/// "lesions" of lesions.nii.gz or lesions.seg.nrrd: what names a label map in label names.
std::string fileStem(const fs::path& path)
{
    fs::path name = path.filename();
    if (name.extension() == ".gz") name = name.stem();
    if (name.extension() == ".nrrd" && name.stem().extension() == ".seg") name = name.stem();
    return name.stem().string();
}

std::string joinIds(const std::vector<std::uint16_t>& ids)
{
    std::string text;
    for (std::uint16_t id : ids) {
        if (!text.empty()) text += ',';
        text += std::to_string(id);
    }
    return text;
}

/// The first map with the further ones laid over it on its grid (docs/formats.md): each resampled
/// through its own transform (nearest voxel), a non-zero label over whatever lies below, an id
/// an earlier map has renumbered to the next id above every id of every map.
MergedLabels mergeLabelMaps(const fs::path& firstPath,
                            const std::shared_ptr<const io::LabelMap>& first,
                            const std::vector<AddedLabels>& added)
{
    MergedLabels merged;
    std::vector<std::vector<std::uint16_t>> idsOf{first->distinctLabels()};
    for (const AddedLabels& map : added) idsOf.push_back(map.map->distinctLabels());
    int highest = 0;
    for (const auto& ids : idsOf)
        if (!ids.empty()) highest = std::max(highest, int(ids.back()));

    // ownerOf[id]: the map whose label has `id` in the merged map, -1 for none yet.
    std::vector<int> ownerOf(65536, -1);
    const auto sourceOf = [&](std::size_t m) -> const fs::path& {
        return m == 0 ? firstPath : added[m - 1].path;
    };
    std::vector<std::vector<std::uint16_t>> mergedIdOf;
    for (std::size_t m = 0; m < idsOf.size(); ++m) {
        LabelSource source{sourceOf(m), idsOf[m].size(), {}};
        std::vector<std::uint16_t> mergedId(65536, 0);
        std::vector<std::uint16_t> renumbered, renumberedTo;
        std::set<int> takenFrom;
        for (std::uint16_t id : idsOf[m]) {
            int to = id;
            if (ownerOf[id] >= 0) {
                if (highest == 65535)
                    throw Error(sourceOf(m).string() +
                                ": the label maps have more labels than ids up to 65535");
                to = ++highest;
                renumbered.push_back(id);
                renumberedTo.push_back(std::uint16_t(to));
                takenFrom.insert(ownerOf[id]);
            }
            ownerOf[to] = int(m);
            mergedId[id] = std::uint16_t(to);
            source.mergedIds[id] = std::uint16_t(to);
        }
        if (!renumbered.empty()) {
            std::string owners;
            for (int owner : takenFrom) {
                if (!owners.empty()) owners += ", ";
                owners += sourceOf(std::size_t(owner)).string();
            }
            merged.warnings.push_back(
                sourceOf(m).string() + ": label" + (renumbered.size() > 1 ? "s " : " ") +
                joinIds(renumbered) + (renumbered.size() > 1 ? " are " : " is ") +
                joinIds(renumberedTo) + " here (ids already used by " + owners + ")");
        }
        merged.sources.push_back(std::move(source));
        mergedIdOf.push_back(std::move(mergedId));
    }
    if (added.empty()) {
        merged.map = first;
        return merged;
    }

    auto map = std::make_shared<io::LabelMap>(*first);
    for (std::size_t a = 0; a < added.size(); ++a) {
        const io::LabelMap onGrid = segmentation::resampleNearest(*added[a].map, map->grid);
        const std::vector<std::uint16_t>& mergedId = mergedIdOf[a + 1];
        std::size_t voxels = 0;
        for (std::size_t v = 0; v < onGrid.labels.size(); ++v)
            if (const std::uint16_t label = onGrid.labels[v]) {
                map->labels[v] = mergedId[label];
                ++voxels;
            }
        if (voxels == 0 && !idsOf[a + 1].empty())
            merged.warnings.push_back(added[a].path.string() +
                                      ": none of its labels lies on the grid of " +
                                      firstPath.string() + " (the first label map)");
    }
    merged.map = std::move(map);
    return merged;
}

std::string lowerCase(std::string text)
{
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

/// The table of merged labels: the first map's table, then each further map's names and colours
/// under the labels' merged ids. A name an earlier label has (ignoring case) is prefixed with the
/// map's file stem ("lesions: Lesion"), and so is "label N" for a renumbered label its table
/// names not, N its id in its own file.
std::optional<io::LabelTable> mergeLabelTables(const std::optional<io::LabelTable>& firstTable,
                                               const std::vector<AddedLabels>& added,
                                               const std::vector<LabelSource>& sources)
{
    if (added.empty()) return firstTable;
    io::LabelTable table = firstTable.value_or(io::LabelTable{});
    std::multiset<std::string> names; // of the table's entries, lower case
    for (const auto& [id, entry] : table.entries) names.insert(lowerCase(entry.name));
    for (std::size_t a = 0; a < added.size(); ++a) {
        const std::string stem = fileStem(added[a].path);
        for (const auto& [id, mergedId] : sources[a + 1].mergedIds) {
            // The voxels of mergedId are this label's now, whatever the first table said of it.
            if (const auto old = table.entries.find(mergedId); old != table.entries.end()) {
                names.erase(names.find(lowerCase(old->second.name)));
                table.entries.erase(old);
            }
            io::LabelEntry entry;
            if (added[a].table) {
                const auto found = added[a].table->entries.find(id);
                if (found != added[a].table->entries.end()) entry = found->second;
            }
            if (entry.name.empty() && mergedId != id)
                entry.name = stem + ": label " + std::to_string(id);
            else if (!entry.name.empty() && names.count(lowerCase(entry.name)))
                entry.name = stem + ": " + entry.name;
            if (entry.name.empty() && !entry.hasColour) continue;
            names.insert(lowerCase(entry.name));
            table.entries[mergedId] = entry;
        }
    }
    return table;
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
    // Of the grid as the file has it: downsampling below moves the voxel centres.
    if (io::isFreeSurferVolumePath(path))
        volume.surfaceCentreRas = io::freeSurferCentreRas(raw.grid);
    loaded.volume = std::make_shared<io::Volume>(std::move(volume));
    loaded.name = path.string();
    return loaded;
}

/// A volume longer than kMaxVolumeSide along an axis downsampled to fit (a copy; the one given
/// is kept as it is), with a warning; others as they are.
void fitToTextures(LoadedVolume& loaded)
{
    const glm::ivec3 dims = loaded.volume->grid.dims;
    if (!glm::any(glm::greaterThan(dims, glm::ivec3(kMaxVolumeSide)))) return;
    auto fitted = std::make_shared<io::Volume>(
        segmentation::downsampledToFit(*loaded.volume, kMaxVolumeSide));
    // Where a FreeSurfer surface's tkregister RAS lies: of the grid as given.
    fitted->surfaceCentreRas = loaded.volume->surfaceCentreRas;
    const glm::ivec3 fit = fitted->grid.dims;
    loaded.warnings.push_back(
        loaded.name + " has " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
        std::to_string(dims.z) + " voxels, more than " + std::to_string(kMaxVolumeSide) +
        " along an axis (the largest 3D texture every OpenGL 4.5 GPU holds); showing it "
        "downsampled to " +
        std::to_string(fit.x) + "x" + std::to_string(fit.y) + "x" + std::to_string(fit.z) +
        " (blocks of voxels averaged)");
    loaded.volume = std::move(fitted);
}

/// The label map an object, tags or fading of the spec needs, or the error saying it is missing.
const io::LabelMap& requireLabels(const LabelInput& labels, const std::string& field,
                                  const std::string& what)
{
    if (!labels.map) throw SpecError(field, what + " need a label map", "labels");
    return *labels.map;
}

/// The IDs of a selection of a spec, its names looked up in the label input's table.
LabelIds labelIdsOf(const LabelSelection& selection, const LabelInput& labels,
                    const std::string& field)
{
    if (selection.names.empty()) return selection.ids;
    return resolveLabels(selection, labels.table, field, labels.name);
}

void checkClipObjectCount(const std::vector<ClipObjectSpec>& objects)
{
    if (int(objects.size()) > render::kMaxClipObjects)
        throw SpecError("clip.objects",
                        "at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
}

/// IDs and names of one field of a spec resolved to IDs of the label input's table: the names
/// added to the IDs, and cleared.
void resolveNames(LabelIds& ids, std::vector<std::string>& names, const LabelInput& labels,
                  const std::string& field)
{
    if (names.empty()) return;
    ids = labelIdsOf({ids, names}, labels, field);
    names.clear();
}

/// The spec with the label names of its clip objects, tags, fading and camera frame resolved
/// to IDs of the label input's table.
SceneSpec withLabelNamesResolved(const SceneSpec& spec, const LabelInput& labels)
{
    SceneSpec resolved = spec;
    for (std::size_t i = 0; i < resolved.clip.objects.size(); ++i) {
        ClipObjectSpec& object = resolved.clip.objects[i];
        resolveNames(object.labels, object.labelNames, labels,
                     "clip.objects[" + std::to_string(i) + "].labels");
    }
    TagSpec& tags = resolved.tags;
    if (tags.enabled) {
        resolveNames(tags.labels, tags.labelNames, labels, "tags.labels");
        resolveNames(tags.unclipped, tags.unclippedNames, labels, "tags.unclipped");
        for (std::size_t i = 0; i < tags.styles.size(); ++i)
            resolveNames(tags.styles[i].labels, tags.styles[i].labelNames, labels,
                         "tags.styles[" + std::to_string(i) + "].labels");
    }
    resolveNames(resolved.fade.labels, resolved.fade.labelNames, labels, "fade.labels");
    if (resolved.camera.frame)
        resolveNames(resolved.camera.frame->labels, resolved.camera.frame->labelNames, labels,
                     "camera.frame.labels");
    return resolved;
}

/// The corners of the box of the voxels (their faces) of `ids` in `labels`, world mm; none when
/// no voxel has one of them.
std::optional<std::array<glm::dvec3, 8>> labelBoxCorners(const io::LabelMap& labels,
                                                         const LabelIds& ids)
{
    std::vector<bool> wanted(65536, false);
    for (std::uint16_t id : ids) wanted[id] = true;
    const glm::ivec3 dims = labels.grid.dims;
    glm::ivec3 lo(std::numeric_limits<int>::max());
    glm::ivec3 hi(std::numeric_limits<int>::min());
    std::size_t i = 0;
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x, ++i)
                if (wanted[labels.labels[i]]) {
                    lo = glm::min(lo, glm::ivec3(x, y, z));
                    hi = glm::max(hi, glm::ivec3(x, y, z));
                }
    if (lo.x > hi.x) return std::nullopt;
    std::array<glm::dvec3, 8> corners;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 voxel{(c & 1) ? hi.x + 0.5 : lo.x - 0.5, (c & 2) ? hi.y + 0.5 : lo.y - 0.5,
                               (c & 4) ? hi.z + 0.5 : lo.z - 0.5};
        corners[std::size_t(c)] = glm::dvec3(labels.grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
    }
    return corners;
}

/// The corners of a grid's box (voxel faces), world mm.
std::array<glm::dvec3, 8> gridBoxCorners(const io::Grid& grid)
{
    std::array<glm::dvec3, 8> corners;
    for (int c = 0; c < 8; ++c) {
        const glm::dvec3 voxel{(c & 1) ? grid.dims.x - 0.5 : -0.5,
                               (c & 2) ? grid.dims.y - 0.5 : -0.5,
                               (c & 4) ? grid.dims.z - 0.5 : -0.5};
        corners[std::size_t(c)] = glm::dvec3(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
    }
    return corners;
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

ClipObjectSpec ClipObjectSpec::ofMesh(std::shared_ptr<const io::Mesh> data, std::string name)
{
    VOLCLIP_CHECK(data != nullptr);
    ClipObjectSpec object;
    object.source = ClipSource::Mesh;
    object.mesh = std::move(name);
    object.meshData = std::move(data);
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
    case ClipSource::Labels: {
        return "labels " + formatLabelSelection({labels, labelNames});
    }
    case ClipSource::Mesh: return "mesh " + mesh.string();
    case ClipSource::Shape: return "shape " + shape.text();
    }
    return "?";
}

const std::vector<std::string>& viewerLayoutNames()
{
    static const std::vector<std::string> names{"large", "2x2", "1x3", "single"};
    return names;
}

const std::vector<std::string>& viewerViewNames()
{
    static const std::vector<std::string> names{"3d", "axial", "coronal", "sagittal"};
    return names;
}

double MeasurementSpec::value() const
{
    if (kind == MeasurementKind::Distance)
        return pointsMm.size() == 2 ? glm::length(pointsMm[1] - pointsMm[0]) : 0.0;
    if (pointsMm.size() != 3) return 0.0;
    const glm::dvec3 a = pointsMm[0] - pointsMm[1];
    const glm::dvec3 b = pointsMm[2] - pointsMm[1];
    const double lengths = glm::length(a) * glm::length(b);
    if (lengths == 0.0) return 0.0;
    return glm::degrees(std::acos(std::clamp(glm::dot(a, b) / lengths, -1.0, 1.0)));
}

/// Measurements of the right shape, inside the volume's box (half a voxel of slack, so a point
/// picked on the box's face is in): a SpecError naming the one that is not.
void checkMeasurements(const std::vector<MeasurementSpec>& measurements, const io::Grid& grid)
{
    glm::dvec3 low, high;
    grid.worldBox(low, high);
    const double slack =
        0.5 * std::max({grid.spacingMm().x, grid.spacingMm().y, grid.spacingMm().z});
    for (std::size_t i = 0; i < measurements.size(); ++i) {
        const MeasurementSpec& m = measurements[i];
        const std::string field = "measurements[" + std::to_string(i) + "]";
        const std::size_t wanted = m.kind == MeasurementKind::Distance ? 2 : 3;
        if (m.pointsMm.size() != wanted)
            throw SpecError(field + ".points",
                            std::string(m.kind == MeasurementKind::Angle ? "an " : "a ") +
                                nameOf(m.kind) + " has " + std::to_string(wanted) +
                                " points, not " + std::to_string(m.pointsMm.size()));
        for (std::size_t p = 0; p < m.pointsMm.size(); ++p) {
            const glm::dvec3& point = m.pointsMm[p];
            if (!glm::all(glm::greaterThanEqual(point, low - slack)) ||
                !glm::all(glm::lessThanEqual(point, high + slack)) ||
                !glm::all(glm::equal(point, point)))
                throw SpecError(field + ".points[" + std::to_string(p) + "]",
                                formatNumbers({point.x, point.y, point.z}) +
                                    " mm is outside the volume (" +
                                    formatNumbers({low.x, low.y, low.z}) + " .. " +
                                    formatNumbers({high.x, high.y, high.z}) + " mm)");
        }
    }
}

namespace {

// The checks of validate() beside the counts: the values of the fields, each SpecError naming
// its field as presets spell it.

/// A float as it was written: 0.01f as "0.01", not "0.00999999978".
std::string floatText(float value)
{
    char buffer[32];
    const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, result.ptr);
}

void requireRange(double value, double lo, double hi, const std::string& field)
{
    if (!(value >= lo && value <= hi))
        throw SpecError(field, formatNumbers({value}) + " is outside " + formatNumbers({lo}) +
                                   " .. " + formatNumbers({hi}));
}

void requireRange(int value, int lo, int hi, const std::string& field)
{
    if (value < lo || value > hi)
        throw SpecError(field, std::to_string(value) + " is outside " + std::to_string(lo) +
                                   " .. " + std::to_string(hi));
}

/// The window over a preset, and none over control points (in scanner units).
void checkTransferFunction(const TransferFunctionSpec& tf)
{
    if (tf.points && (tf.window || tf.level))
        throw SpecError(tf.window ? "transfer_function.window" : "transfer_function.level",
                        "the transfer function has control points in scanner units; give a "
                        "preset too to lay one over a window",
                        "transfer_function.preset");
    // The ranges a preset may hold (docs/presets.md), so that every spec saved loads back.
    if (tf.window) requireRange(*tf.window, 1e-9, 1e30, "transfer_function.window");
    if (tf.level) requireRange(*tf.level, -1e30, 1e30, "transfer_function.level");
}

/// The sample step and the orbit camera.
void checkView(const RenderSpec& render, const CameraSpec& camera)
{
    // A float, compared as one: the step 0.01 of a preset or a flag is 0.01f.
    if (!(render.stepVoxels >= 0.01f && render.stepVoxels <= 8.0f))
        throw SpecError("render.step", floatText(render.stepVoxels) + " is outside 0.01 .. 8");
    requireRange(camera.azimuthDeg, -3600.0, 3600.0, "camera.azimuth");
    requireRange(camera.elevationDeg, -90.0, 90.0, "camera.elevation");
    requireRange(camera.zoom, 1e-3, 1e3, "camera.zoom");
    if (camera.frame) requireRange(camera.frame->margin, 0.1, 100.0, "camera.frame.margin");
}

/// How clip geometry is made: the clip volume's resolution, the smoothing and decimation of
/// label surfaces, the depth-peel cap.
void checkClipNumbers(const ClipSpec& clip)
{
    requireRange(clip.resolution, 0, 1024, "clip.resolution");
    requireRange(clip.smoothIterations, 0, 1000, "clip.smooth_iterations");
    if (!(clip.decimate == 0.0 || (clip.decimate >= 0.001 && clip.decimate <= 1.0)))
        throw SpecError("clip.decimate", formatNumbers({clip.decimate}) +
                                             " is neither 0 (automatic) nor a fraction of the "
                                             "triangles, 0.001 .. 1");
    requireRange(clip.peelLayers, 2, 64, "clip.peel_layers");
}

/// Fading's width, context or resolution away from their defaults with no focus labels to fade
/// around: a SpecError naming the first of them.
void checkFadeHasLabels(const FadeSpec& fade)
{
    if (fade.any()) return;
    const FadeSpec defaults;
    const char* field = fade.widthMm != defaults.widthMm         ? "fade.width_mm"
                        : fade.context != defaults.context       ? "fade.context"
                        : fade.resolution != defaults.resolution ? "fade.resolution"
                                                                 : nullptr;
    if (field)
        throw SpecError(field, "the width, context and resolution of fading need focus labels",
                        "fade.labels");
}

/// "overlays[i]" and the overlay's file (or its name in memory), for its messages.
std::string overlayField(std::size_t i)
{
    return "overlays[" + std::to_string(i) + "]";
}

/// The number of overlays, and each one's source, frame, thresholds and opacity. Thresholds are
/// floats, compared as floats (as a preset reads them back), within a preset's bounds.
void checkOverlays(const std::vector<OverlaySpec>& overlays)
{
    if (overlays.size() > std::size_t(render::kMaxOverlays))
        throw SpecError("overlays", std::to_string(overlays.size()) + " overlays: at most " +
                                        std::to_string(render::kMaxOverlays));
    for (std::size_t i = 0; i < overlays.size(); ++i) {
        const OverlaySpec& overlay = overlays[i];
        const std::string field = overlayField(i);
        if (overlay.file.empty() && !overlay.data)
            throw SpecError(field + ".file", "no file given");
        const std::string name = overlay.file.string() + ": ";
        if (overlay.frame && *overlay.frame < 0)
            throw SpecError(field + ".frame", name + "frame " + std::to_string(*overlay.frame) +
                                                  " asked for (frames count from 0)");
        for (const auto& [value, which] :
             {std::pair{overlay.low, "low"}, std::pair{overlay.high, "high"}})
            if (value && !(*value >= 0.0f && *value <= 1e30f))
                throw SpecError(field + ".threshold",
                                name + "the " + which + " threshold " + floatText(*value) +
                                    " is outside 0 .. 1e30 (thresholds are of |value|)");
        if (overlay.low && overlay.high && *overlay.low > *overlay.high)
            throw SpecError(field + ".threshold",
                            name + "the low threshold " + floatText(*overlay.low) +
                                " is above the high one " + floatText(*overlay.high));
        if (!(overlay.opacity >= 0.0f && overlay.opacity <= 1.0f))
            throw SpecError(field + ".opacity",
                            name + floatText(overlay.opacity) + " is outside 0 .. 1");
        if (overlay.colours.empty()) throw SpecError(field + ".colours", name + "no colour map");
        if (overlay.negativeColours.empty())
            throw SpecError(field + ".negative_colours", name + "no colour map");
    }
}

} // namespace

void validate(const SceneSpec& spec, bool labelMapGiven)
{
    checkClipObjectCount(spec.clip.objects);
    checkPlanes(spec.clip.planes);
    const auto needLabels = [&](bool needed, const std::string& field, const std::string& what) {
        if (needed && !labelMapGiven) throw SpecError(field, what + " a label map", "labels");
    };
    for (std::size_t i = 0; i < spec.clip.objects.size(); ++i) {
        const ClipObjectSpec& object = spec.clip.objects[i];
        if (object.source != ClipSource::Labels) continue;
        const std::string field = "clip.objects[" + std::to_string(i) + "].labels";
        needLabels(true, field, "clip objects of labels need");
        if (object.labels.empty() && object.labelNames.empty())
            throw SpecError(field, "no labels given");
    }
    needLabels(spec.tags.enabled, "tags", "tags need");
    needLabels(spec.fade.any(), "fade.labels", "fading needs");
    if (spec.camera.frame && !spec.camera.frame->volume())
        needLabels(true, "camera.frame.labels", "framing on labels needs");
    if (!spec.moreLabels.empty() && !labelMapGiven)
        throw SpecError("more_labels",
                        "further label maps need a first one, on whose grid they are merged",
                        "labels");
    checkFadeHasLabels(spec.fade);
    checkTransferFunction(spec.tf);
    checkView(spec.render, spec.camera);
    checkClipNumbers(spec.clip);
    checkOverlays(spec.overlays);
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

// The camera's target and zoom set from its frame: the target at
/// the centre of the box, the zoom at which the box's projected corners, from the camera's
/// azimuth and elevation at its usual distance, reach 1/margin of the half width or height of a
/// picture of `size`.
void frameCamera(CameraSpec& camera, const io::Grid& volumeGrid, const LabelInput& labels,
                 glm::ivec2 size)
{
    if (!camera.frame) return;
    resolveNames(camera.frame->labels, camera.frame->labelNames, labels, "camera.frame.labels");
    const CameraFrameSpec& frame = *camera.frame;
    std::array<glm::dvec3, 8> corners = gridBoxCorners(volumeGrid);
    if (!frame.volume()) {
        const io::LabelMap& map = requireLabels(labels, "camera.frame.labels", "framing on labels");
        const auto found = labelBoxCorners(map, frame.labels);
        if (!found)
            throw SpecError("camera.frame.labels", "no voxel of label " +
                                                       segmentation::formatLabelIds(frame.labels) +
                                                       " in " + labels.name + ": nothing to frame");
        corners = *found;
    }
    glm::dvec3 centre(0.0);
    for (const glm::dvec3& corner : corners) centre += corner / 8.0;
    CameraSpec unframed = camera;
    unframed.frame.reset();
    unframed.targetMm = centre;
    unframed.zoom = 1.0;
    const render::OrbitCamera orbit = cameraFor(unframed, volumeGrid);
    const glm::dmat4 view = orbit.viewFromWorld();
    const double tanHalf = std::tan(glm::radians(0.5 * orbit.viewAngleDeg));
    const double aspect = double(size.x) / double(size.y);
    double extent = 0.0; // the largest |NDC| over the corners at zoom 1
    for (const glm::dvec3& corner : corners) {
        const glm::dvec3 v = glm::dvec3(view * glm::dvec4(corner, 1.0));
        const double depth = std::max(-v.z, 1e-3 * orbit.distanceMm);
        extent = std::max({extent, std::abs(v.x) / (depth * tanHalf * aspect),
                           std::abs(v.y) / (depth * tanHalf)});
    }
    camera.targetMm = centre;
    camera.zoom = std::clamp(extent > 0.0 ? 1.0 / (frame.margin * extent) : 1.0, 1e-3, 1e3);
}

glm::dmat4 clipTransform(const ClipLookSpec& clip, const render::ClipSet& clips)
{
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    for (const render::ClipObject& object : clips.objects)
        if (object.mesh) boundsOf(*object.mesh, lo, hi);
    if (!(lo.x <= hi.x)) return glm::dmat4(1.0);
    return render::transformAboutCentre(0.5 * (lo + hi), clip.translateMm, clip.rotateDeg,
                                        clip.scale);
}

void applyClipAppearance(const ClipLookSpec& clip, render::ClipSet& clips)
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

namespace {

/// buildClipSet without the warnings about objects outside the volume: `warnings` gets those
/// of reading the objects (a surface taken as scanner RAS).
render::ClipSet buildClipObjects(const ClipSpec& spec, const io::Volume& volume,
                                 const LabelInput& labelInput, const Progress& progress,
                                 std::vector<std::string>* warnings)
{
    render::ClipSet clips;
    checkPlanes(spec.planes);
    checkClipObjectCount(spec.objects);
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
            const LabelIds ids =
                labelIdsOf({object.labels, object.labelNames}, labelInput, field + ".labels");
            if (ids.empty()) throw SpecError(field + ".labels", "no labels given");
            segmentation::requirePresent(ids, labels, labelInput.name);
            segmentation::SurfaceOptions surface;
            surface.smoothIterations = spec.smoothIterations;
            // The mesh comes from the label map's own grid; the field from the labels resampled
            // onto the clip grid, so both sit where the labels are in the world.
            io::Mesh mesh =
                segmentation::surfaceFromMask(segmentation::maskOfLabels(labels, ids), surface);
            double keep = spec.decimate;
            const std::size_t triangles = mesh.triangles.size();
            if (keep == 0.0 && triangles > kAutomaticClipTriangles &&
                triangles <= kLargestAutomaticDecimation)
                keep = double(kAutomaticClipTriangles) / double(triangles);
            if (keep > 0.0 && keep < 1.0) mesh = segmentation::decimateMesh(mesh, keep);
            clip.mesh = std::make_shared<io::Mesh>(std::move(mesh));
            if (voxel)
                maskOnClipGrid = segmentation::maskOfLabels(
                    segmentation::resampleNearest(labels, clipGrid), ids);
            break;
        }
        case ClipSource::Mesh: {
            std::shared_ptr<const io::Mesh> mesh =
                object.meshData ? object.meshData
                                : std::make_shared<const io::Mesh>(io::readMesh(
                                      object.mesh, io::MeshReadOptions{volume.surfaceCentreRas}));
            if (warnings && !mesh->spaceWarning.empty()) warnings->push_back(mesh->spaceWarning);
            if (mesh->triangles.empty())
                throw SpecError(field + ".mesh", object.mesh.string() + ": holds no triangles");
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
            const bool distance = render::clipTechniqueTraits(clip.technique).distanceVolume;
            clip.volume = std::make_shared<io::ClipVolume>(segmentation::clipFieldFrom(
                distances, distance ? segmentation::ClipFieldKind::Distance
                                    : segmentation::ClipFieldKind::Binary));
        }
        clips.objects.push_back(std::move(clip));
    }
    applyClipAppearance(spec, clips);
    return clips;
}

} // namespace

render::ClipSet buildClipSet(const ClipSpec& spec, const io::Volume& volume,
                             const LabelInput& labelInput, const Progress& progress,
                             std::vector<std::string>* warnings)
{
    render::ClipSet clips = buildClipObjects(spec, volume, labelInput, progress, warnings);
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
    const LabelInput withTable{labelInput.map, labelInput.name, table ? &*table : nullptr};
    std::vector<std::uint16_t> ids =
        labelIdsOf({spec.labels, spec.labelNames}, withTable, "tags.labels");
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

namespace {

// Each stage's share of a build's progress; they add up to 1. Reading and building the clip
// objects take most of a typical build.
constexpr double kVolumeShare = 0.26;
constexpr double kLabelMapShare = 0.06;
constexpr double kOverlayShare = 0.04;    ///< all overlays together
constexpr double kMoreLabelsShare = 0.02; ///< all further label maps together
constexpr double kMergeShare = 0.02;
constexpr double kClipShare = 0.4;
constexpr double kTagShare = 0.15;
constexpr double kFadeShare = 0.05;

} // namespace

/// What a builder made, each part with the key of what it was made from: a part is made again
/// only when its key changes. Versions count the changes of the parts that others are made from.
struct SceneBuilder::Cache {
    struct VolumeKey {
        fs::path path;
        std::optional<int> frame;
        std::string series;
        const io::Volume* inMemory = nullptr;
        bool operator==(const VolumeKey&) const = default;
    };
    /// A label map: a file, or one in memory (address).
    struct LabelsKey {
        fs::path path;
        const io::LabelMap* inMemory = nullptr;
        bool operator==(const LabelsKey&) const = default;
    };
    struct TableKey {
        fs::path labels;
        fs::path table;
        bool operator==(const TableKey&) const = default;
    };
    struct MergeKey {
        int labelsVersion = 0;
        std::vector<fs::path> moreLabels;
        bool operator==(const MergeKey&) const = default;
    };
    struct MergedTableKey {
        int mergeVersion = 0;
        int firstTableVersion = 0;
        bool operator==(const MergedTableKey&) const = default;
    };
    // The parts made from the volume and the merged label map (inputsVersion) and their specs.
    struct ClipKey {
        int inputsVersion = 0;
        ClipGeometrySpec geometry; ///< objectsBuiltAlike; the look keys nothing
        bool operator==(const ClipKey&) const = default;
    };
    struct TagKey {
        int inputsVersion = 0;
        int tableVersion = 0;
        TagSpec tags;
        render::Window window;
        bool operator==(const TagKey&) const = default;
    };
    struct FadeKey {
        int inputsVersion = 0;
        FadeSpec fade;
        bool operator==(const FadeKey&) const = default;
    };

    std::optional<VolumeKey> volumeKey;
    LoadedVolume volume;
    render::Window volumeWindow; ///< defaultWindow(volume), once per volume

    std::optional<LabelsKey> labelsKey;
    std::shared_ptr<const io::LabelMap> firstLabels; ///< of `labels`, as read
    int labelsVersion = 0;
    std::optional<TableKey> tableKey;
    std::optional<io::LabelTable> firstTable;
    int firstTableVersion = 0;
    std::vector<AddedLabels> added; ///< of more_labels, as read

    // The maps merged: what the scene's parts read.
    std::optional<MergeKey> mergeKey;
    MergedLabels merged;
    int mergeVersion = 0;
    std::optional<MergedTableKey> mergedTableKey;
    std::optional<io::LabelTable> labelTable;
    int tableVersion = 0;

    int inputsVersion = 0;
    std::optional<ClipKey> clipKey;
    render::ClipSet clips;
    std::vector<std::string> clipBuildWarnings; ///< of building `clips` (a surface's space)
    std::optional<TagKey> tagKey;
    render::TagSet tags;
    std::optional<FadeKey> fadeKey;
    /// Shared: a build's copy of the cache does not copy the field (a byte per voxel).
    std::shared_ptr<const render::FadeField> fade = std::make_shared<render::FadeField>();

    /// An overlay's values: a file's frame, or values in memory (address). Its look (colours,
    /// thresholds, opacity, mode) keys nothing: it is laid over the values at each build.
    struct OverlayKey {
        fs::path file;
        std::optional<int> frame;
        /// Held, not only its address: a freed object's address may come again with other values.
        std::shared_ptr<const render::OverlayVolume> inMemory;
        bool operator==(const OverlayKey&) const = default;
    };
    struct ReadOverlay {
        OverlayKey key;
        std::shared_ptr<const render::OverlayVolume> volume;
    };
    std::vector<ReadOverlay> overlays; ///< of the last build's overlays, in its order

    void readVolume(const SceneSpec& spec, const SceneInputs& inputs, Stages& stages,
                    Counts& counts);
    void readFirstLabels(const SceneSpec& spec, const SceneInputs& inputs,
                         const fs::path& firstLabelsName, Stages& stages, Counts& counts);
    void readMoreLabels(const SceneSpec& spec, Stages& stages, Counts& counts);
    void mergeLabels(const SceneSpec& spec, const fs::path& firstLabelsName, Stages& stages,
                     Counts& counts);
    void buildClips(const ClipSpec& clip, const LabelInput& labels, Stages& stages, Counts& counts);
    void buildTags(const TagSpec& spec, const render::Window& window, const LabelInput& labels,
                   Stages& stages, Counts& counts);
    void buildFade(const FadeSpec& spec, const LabelInput& labels, Stages& stages, Counts& counts);
    void readOverlays(const std::vector<OverlaySpec>& specs, Stages& stages, Counts& counts);
};

void SceneBuilder::Cache::readVolume(const SceneSpec& spec, const SceneInputs& inputs,
                                     Stages& stages, Counts& counts)
{
    const VolumeKey key = inputs.volume ? VolumeKey{{}, {}, {}, inputs.volume.get()}
                                        : VolumeKey{spec.volume, spec.frame, spec.series};
    if (volumeKey == key) return stages.skip(kVolumeShare);
    stages.begin("reading the volume", kVolumeShare);
    if (inputs.volume)
        volume = LoadedVolume{inputs.volume, inputs.volumeName, {}};
    else
        volume = loadVolume(spec);
    fitToTextures(volume);
    volumeWindow = defaultWindow(*volume.volume);
    volumeKey = key;
    ++inputsVersion;
    if (!inputs.volume) ++counts.volumeReads;
}

void SceneBuilder::Cache::readFirstLabels(const SceneSpec& spec, const SceneInputs& inputs,
                                          const fs::path& firstLabelsName, Stages& stages,
                                          Counts& counts)
{
    const LabelsKey key{inputs.labels ? fs::path() : spec.labels, inputs.labels.get()};
    if (labelsKey != key) {
        // Named only when there is a map to read: the bar says what the build waits for.
        if (inputs.labels || !spec.labels.empty())
            stages.begin("reading the label map", kLabelMapShare);
        else
            stages.skip(kLabelMapShare);
        firstLabels = inputs.labels ? inputs.labels
                      : spec.labels.empty()
                          ? nullptr
                          : std::make_shared<const io::LabelMap>(io::readLabelMap(spec.labels));
        labelsKey = key;
        ++labelsVersion;
        if (firstLabels && !inputs.labels) ++counts.labelReads;
        if (inputs.labels) {
            // Given with the labels (the same object, the same names): no file to key it by.
            firstTable = inputs.labelTable;
            tableKey.reset();
            ++firstTableVersion;
        }
    } else {
        stages.skip(kLabelMapShare);
    }
    if (firstLabels) requireOverlap(volume.volume->grid, firstLabels->grid, firstLabelsName);
    const TableKey tableKeyNow{inputs.labels ? fs::path() : spec.labels,
                               inputs.labels ? fs::path() : spec.labelTable};
    if (!inputs.labels && tableKey != tableKeyNow) {
        firstTable.reset();
        // A table names the labels of a label map: without one it is not read.
        if (!spec.labels.empty())
            firstTable = spec.labelTable.empty() ? io::findLabelTableBeside(spec.labels)
                                                 : io::readLabelTable(spec.labelTable);
        tableKey = tableKeyNow;
        ++firstTableVersion;
    }
}

void SceneBuilder::Cache::readMoreLabels(const SceneSpec& spec, Stages& stages, Counts& counts)
{
    // Only the maps not read before are read.
    std::vector<AddedLabels> now;
    const double share =
        kMoreLabelsShare / double(std::max<std::size_t>(spec.moreLabels.size(), 1));
    for (std::size_t i = 0; i < spec.moreLabels.size(); ++i) {
        const fs::path& path = spec.moreLabels[i];
        const auto known = std::find_if(added.begin(), added.end(),
                                        [&](const AddedLabels& a) { return a.path == path; });
        if (known != added.end()) {
            now.push_back(*known);
            stages.skip(share);
        } else {
            stages.begin("reading label map " + std::to_string(i + 2) + " of " +
                             std::to_string(spec.moreLabels.size() + 1),
                         share);
            now.push_back({path, std::make_shared<const io::LabelMap>(io::readLabelMap(path)),
                           io::findLabelTableBeside(path)});
            ++counts.labelReads;
        }
        const std::string problem = overlapProblem(volume.volume->grid, now.back().map->grid);
        if (!problem.empty())
            throw SpecError("more_labels[" + std::to_string(i) + "]",
                            path.string() + ": " + problem);
    }
    if (spec.moreLabels.empty()) stages.skip(kMoreLabelsShare);
    added = now;
}

void SceneBuilder::Cache::mergeLabels(const SceneSpec& spec, const fs::path& firstLabelsName,
                                      Stages& stages, Counts& counts)
{
    const MergeKey key{labelsVersion, spec.moreLabels};
    if (mergeKey != key) {
        if (!added.empty())
            stages.begin("merging the label maps", kMergeShare);
        else
            stages.skip(kMergeShare);
        merged = firstLabels ? mergeLabelMaps(firstLabelsName, firstLabels, added) : MergedLabels{};
        mergeKey = key;
        ++mergeVersion;
        ++inputsVersion;
        if (!added.empty()) ++counts.labelMerges;
    } else {
        stages.skip(kMergeShare);
    }
    const MergedTableKey tableKeyNow{mergeVersion, firstTableVersion};
    if (mergedTableKey != tableKeyNow) {
        labelTable = mergeLabelTables(firstTable, added, merged.sources);
        mergedTableKey = tableKeyNow;
        ++tableVersion;
    }
}

namespace {

/// The geometry that builds the same clip objects as `geometry`: when every object has a depth
/// technique, their meshes are all there is, whichever depth technique each has.
ClipGeometrySpec objectsBuiltAlike(ClipGeometrySpec geometry)
{
    const auto depth = [&](const ClipObjectSpec& object) {
        return render::isDepthTechnique(object.technique.value_or(geometry.technique));
    };
    if (!std::all_of(geometry.objects.begin(), geometry.objects.end(), depth)) return geometry;
    geometry.technique = render::ClipTechnique::DepthPeel;
    for (ClipObjectSpec& object : geometry.objects) object.technique.reset();
    return geometry;
}

} // namespace

void SceneBuilder::Cache::buildClips(const ClipSpec& clip, const LabelInput& labels, Stages& stages,
                                     Counts& counts)
{
    const ClipKey key{inputsVersion, objectsBuiltAlike(clip.geometry())};
    if (clipKey == key) {
        // Each object with the technique asked for (the same, or another depth technique).
        for (std::size_t i = 0; i < clips.objects.size() && i < clip.objects.size(); ++i)
            clips.objects[i].technique = clip.objects[i].technique.value_or(clip.technique);
        return stages.skip(kClipShare);
    }
    stages.begin("building the clip objects", kClipShare);
    const Progress inner = stages.nested(kClipShare);
    clipBuildWarnings.clear();
    clips = buildClipObjects(clip, *volume.volume, labels, inner, &clipBuildWarnings);
    clipKey = key;
    ++counts.clipBuilds;
}

void SceneBuilder::Cache::buildTags(const TagSpec& spec, const render::Window& window,
                                    const LabelInput& labels, Stages& stages, Counts& counts)
{
    const TagKey key{inputsVersion, tableVersion, spec, window};
    if (tagKey == key) return stages.skip(kTagShare);
    stages.begin("tagging the labels", kTagShare);
    tags = buildTagSet(spec, *volume.volume, labels, labelTable, window);
    tagKey = key;
    if (spec.enabled) ++counts.tagBuilds;
}

void SceneBuilder::Cache::buildFade(const FadeSpec& spec, const LabelInput& labels, Stages& stages,
                                    Counts& counts)
{
    const FadeKey key{inputsVersion, spec};
    if (fadeKey == key) return stages.skip(kFadeShare);
    stages.begin("fading", kFadeShare);
    fade = std::make_shared<const render::FadeField>(buildFadeField(spec, *volume.volume, labels));
    fadeKey = key;
    if (spec.any()) ++counts.fadeBuilds;
}

namespace {

/// Frame `spec.frame` of the overlay's file, as an overlay volume. A frame the file lacks, or a
/// 4D file without a frame, is a SpecError of `field`.frame.
render::OverlayVolume readOverlayFile(const OverlaySpec& spec, const std::string& field)
{
    const std::string name = spec.file.string();
    io::RawImage raw;
    try {
        raw = io::readImage(spec.file, io::ImageReadOptions{spec.frame.value_or(0), {}});
    } catch (const Error& e) {
        // Every reader says a frame is out of range so ("frame 3 asked for, the file has 2
        // frames"): that is the frame's fault, not the file's.
        if (spec.frame && std::string_view(e.what()).find(" asked for, ") != std::string::npos)
            throw SpecError(field + ".frame", e.what());
        throw;
    }
    if (raw.frames > 1 && !spec.frame)
        throw SpecError(field + ".frame", name + " has " + std::to_string(raw.frames) +
                                              " frames: give its frame (0 to " +
                                              std::to_string(raw.frames - 1) + ")");
    if (glm::any(glm::greaterThan(raw.grid.dims, glm::ivec3(kMaxVolumeSide))))
        throw SpecError(field + ".file",
                        name + " has " + std::to_string(raw.grid.dims.x) + "x" +
                            std::to_string(raw.grid.dims.y) + "x" +
                            std::to_string(raw.grid.dims.z) + " voxels, more than " +
                            std::to_string(kMaxVolumeSide) +
                            " along an axis (the largest 3D texture every OpenGL 4.5 GPU holds)");
    return overlayVolumeFromRaw(raw, name);
}

/// Values given in memory, summarized: the renderers and the thresholds' defaults read maxAbs.
std::shared_ptr<const render::OverlayVolume>
summarizedOverlay(const std::shared_ptr<const render::OverlayVolume>& given,
                  const std::string& field)
{
    if (given->values.size() != given->grid.voxelCount())
        throw SpecError(field + ".data", std::to_string(given->values.size()) +
                                             " values for a grid of " +
                                             std::to_string(given->grid.voxelCount()) + " voxels");
    render::OverlayVolume summary;
    summary.values = given->values;
    render::summarize(summary);
    if (summary.maxAbs == given->maxAbs && summary.hasNegative == given->hasNegative) return given;
    summary.grid = given->grid;
    return std::make_shared<const render::OverlayVolume>(std::move(summary));
}

} // namespace

void SceneBuilder::Cache::readOverlays(const std::vector<OverlaySpec>& specs, Stages& stages,
                                       Counts& counts)
{
    // Only the overlays not read before are read; those no longer asked for are let go.
    std::vector<ReadOverlay> now;
    const double share = kOverlayShare / double(std::max<std::size_t>(specs.size(), 1));
    for (std::size_t i = 0; i < specs.size(); ++i) {
        const OverlaySpec& spec = specs[i];
        const std::string field = overlayField(i);
        const OverlayKey key =
            spec.data ? OverlayKey{{}, {}, spec.data} : OverlayKey{spec.file, spec.frame, nullptr};
        // Read before, or earlier in this build (one file shown twice, in two looks).
        std::shared_ptr<const render::OverlayVolume> known;
        for (const std::vector<ReadOverlay>* list : {&overlays, &now})
            for (const ReadOverlay& read : *list)
                if (!known && read.key == key) known = read.volume;
        if (known) {
            now.push_back({key, known});
            stages.skip(share);
        } else {
            stages.begin("reading overlay " + std::to_string(i + 1) + " of " +
                             std::to_string(specs.size()),
                         share);
            if (spec.data) {
                now.push_back({key, summarizedOverlay(spec.data, field)});
            } else {
                now.push_back({key, std::make_shared<const render::OverlayVolume>(
                                        readOverlayFile(spec, field))});
                ++counts.overlayReads;
            }
        }
        const render::OverlayVolume& volumeRead = *now.back().volume;
        const std::string name = spec.file.string();
        const std::string problem =
            overlapProblem(volume.volume->grid, volumeRead.grid, "the overlay");
        if (!problem.empty()) throw SpecError(field + ".file", name + ": " + problem);
        if (volumeRead.maxAbs == 0.0f &&
            std::none_of(volumeRead.values.begin(), volumeRead.values.end(),
                         [](float v) { return !std::isnan(v); }))
            throw SpecError(field + ".file",
                            name + ": has no value at all (every voxel is NaN): nothing to show");
    }
    if (specs.empty()) stages.skip(kOverlayShare);
    overlays = std::move(now);
}

SceneBuilder::SceneBuilder() : cache_(std::make_unique<Cache>()) {}
SceneBuilder::SceneBuilder(const SceneBuilder& other)
    : cache_(std::make_unique<Cache>(*other.cache_)), counts_(other.counts_)
{
}
SceneBuilder::~SceneBuilder() = default;

Scene SceneBuilder::build(const SceneSpec& spec, const Progress& progress)
{
    return build(spec, SceneInputs{}, progress);
}

Scene SceneBuilder::build(const SceneSpec& given, const SceneInputs& inputs,
                          const Progress& progress)
{
    validate(given, inputs.labels || !given.labels.empty());
    // Work on a copy, so a failed or cancelled build leaves the cache as it was.
    Cache next = *cache_;
    Counts counts = counts_;
    Stages stages(progress);

    next.readVolume(given, inputs, stages, counts);
    const io::Volume& volume = *next.volume.volume;
    checkMeasurements(given.measurements, volume.grid);
    // The first label map: the one in memory, or the spec's file.
    const fs::path firstLabelsName = inputs.labels ? fs::path(inputs.labelsName) : given.labels;
    next.readFirstLabels(given, inputs, firstLabelsName, stages, counts);
    next.readMoreLabels(given, stages, counts);
    next.mergeLabels(given, firstLabelsName, stages, counts);
    std::string labelsName = firstLabelsName.string();
    for (const fs::path& path : given.moreLabels) labelsName += " + " + path.string();
    const LabelInput labelInput{next.merged.map.get(), labelsName,
                                next.labelTable ? &*next.labelTable : nullptr};
    SceneSpec spec = withLabelNamesResolved(given, labelInput);
    if (spec.camera.frame) frameCamera(spec.camera, volume.grid, labelInput, spec.render.size);

    Scene scene;
    scene.volume = next.volume.volume;
    scene.volumeName = next.volume.name;
    scene.window = inputs.window.value_or(windowFor(spec.tf, next.volumeWindow));
    // A window given replaces the spec's: the transfer function's preset lies over it too.
    TransferFunctionSpec tf = spec.tf;
    if (inputs.window) {
        tf.window.reset();
        tf.level.reset();
    }
    scene.tf = tf.resolve(scene.window);
    scene.camera = cameraFor(spec.camera, volume.grid);
    scene.settings.size = spec.render.size;
    scene.settings.stepVoxels = spec.render.stepVoxels;
    scene.settings.shading = spec.render.shading.value_or(scene.tf.shading);
    scene.settings.background = spec.render.background;

    // Before the clip objects: a bad overlay is refused before the longest stage.
    next.readOverlays(spec.overlays, stages, counts);
    for (std::size_t i = 0; i < spec.overlays.size(); ++i)
        scene.overlays.overlays.push_back(
            overlayOf(spec.overlays[i], next.overlays[i].volume, overlayField(i)));
    next.buildClips(spec.clip, labelInput, stages, counts);
    scene.clips = next.clips;
    applyClipAppearance(spec.clip, scene.clips);
    std::vector<std::string> clipWarnings = next.clipBuildWarnings;
    addOutsideWarnings(spec.clip, scene.clips, volume, clipWarnings);
    next.buildTags(spec.tags, scene.window, labelInput, stages, counts);
    scene.tags = next.tags;
    next.buildFade(spec.fade, labelInput, stages, counts);
    scene.fade = *next.fade;

    scene.labelMap = next.merged.map;
    scene.labelTable = next.labelTable;
    scene.labelSources = next.merged.sources;
    scene.warnings = next.volume.warnings;
    scene.warnings.insert(scene.warnings.end(), next.merged.warnings.begin(),
                          next.merged.warnings.end());
    scene.warnings.insert(scene.warnings.end(), clipWarnings.begin(), clipWarnings.end());
    scene.spec = spec;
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
