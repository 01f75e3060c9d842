#include "BenchCommand.h"
#include "DicomScanBench.h"
#include "JsonFile.h"
#include "ViewerBench.h"
#include "SceneFlags.h"
#include "SegmentationBench.h"
#include "Timing.h"
#include "VtkPeer.h"

#include "volclip/gl/Context.h"
#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"
#include "volclip/io/Image.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/io/Phantom.h"
#include "volclip/movie/MovieFrames.h"
#include "volclip/render/RayCaster.h"
#include "volclip/render/Trilinear.h"
#include "volclip/segmentation/LabelSelection.h"

#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

namespace volclip::app {

namespace {

double median(std::vector<double> values)
{
    if (values.empty()) return 0.0;
    std::sort(values.begin(), values.end());
    const std::size_t middle = values.size() / 2;
    return values.size() % 2 ? values[middle] : 0.5 * (values[middle - 1] + values[middle]);
}

struct Row {
    std::string scene;
    std::string renderer;
    std::string compositor;
    glm::ivec2 size;
    int frames;
    double fps;
    double ratio = 0.0; // over the no-clip row; 0 for no-clip and peer rows
    /// Clip rows: seconds to build the clip objects (label map -> mesh, decimation, and for the
    /// voxel techniques the distance field) and to upload them; 0 for the others.
    double buildSeconds = 0.0;
    /// Clip rows: the share of the picture's pixels the clip program drew (the rest miss every
    /// clip object: RayCaster::lastClipFootprint), averaged over the timed frames.
    double clipPixels = 0.0;
};

/// One scene rendered by both: volclip's fps over VTK's.
struct VersusRow {
    std::string scene;
    double volclipFps = 0.0;
    double vtkFps = 0.0;
};

nlohmann::json toJson(const Row& row)
{
    nlohmann::json json = {{"scene", row.scene},           {"renderer", row.renderer},
                           {"compositor", row.compositor}, {"size", {row.size.x, row.size.y}},
                           {"frames", row.frames},         {"fps", row.fps}};
    if (row.ratio > 0.0) json["ratio"] = row.ratio;
    if (row.buildSeconds > 0.0) json["build_s"] = row.buildSeconds;
    if (row.clipPixels > 0.0) json["clip_pixels"] = row.clipPixels;
    return json;
}

/// Median fps of `frames` frames orbiting by `stepDeg`, after one untimed frame.
double medianFps(render::RayCaster& rayCaster, const Scene& scene, int frames, double stepDeg)
{
    rayCaster.renderAndWait(scene.camera, scene.settings);
    std::vector<double> seconds;
    render::OrbitCamera camera = scene.camera;
    for (int frame = 0; frame < frames; ++frame) {
        camera.azimuthDeg = scene.camera.azimuthDeg + frame * stepDeg;
        const auto start = Clock::now();
        rayCaster.renderAndWait(camera, scene.settings);
        seconds.push_back(secondsSince(start));
    }
    return 1.0 / median(seconds);
}

/// Fps without and with a feature (`enable(false)`, `enable(true)`) at the same cameras, and
/// the ratio of the two.
struct PairedFps {
    double baseline = 0.0; ///< median fps without
    double fps = 0.0;      ///< median fps with
    double ratio = 0.0;    ///< median over the frame pairs of (time without) / (time with)
    /// Share of the pixels the clip program drew in the frames with (1 without clipping).
    double clipPixels = 0.0;
};

/// Frames interleaved in pairs at the same camera, the pair's order alternating (without, with;
/// with, without; ...), so that a shared machine's drifts, and whatever a frame inherits from
/// the one before it, land on both alike. Leaves the feature enabled.
PairedFps interleavedFps(render::RayCaster& rayCaster, const Scene& scene, int frames,
                         double stepDeg, const std::function<void(bool)>& enable)
{
    std::vector<double> seconds[2];
    std::vector<double> ratios;
    double clipPixels = 0.0;
    render::OrbitCamera camera = scene.camera;
    for (int frame = -1; frame < frames; ++frame) {
        camera.azimuthDeg = scene.camera.azimuthDeg + std::max(frame, 0) * stepDeg;
        double pair[2] = {0.0, 0.0};
        for (int turn = 0; turn < 2; ++turn) {
            const int with = (turn + std::max(frame, 0)) % 2;
            enable(with == 1);
            const auto start = Clock::now();
            rayCaster.renderAndWait(camera, scene.settings);
            pair[with] = secondsSince(start);
            if (with == 1 && frame >= 0) {
                const glm::ivec4 drawn = rayCaster.lastClipFootprint();
                clipPixels += double(drawn.z - drawn.x) * double(drawn.w - drawn.y) /
                              (double(scene.settings.size.x) * scene.settings.size.y) / frames;
            }
        }
        // Frame -1 compiles the shaders and is not timed.
        if (frame < 0) continue;
        seconds[0].push_back(pair[0]);
        seconds[1].push_back(pair[1]);
        ratios.push_back(pair[0] / pair[1]);
    }
    enable(true);
    return {1.0 / median(seconds[0]), 1.0 / median(seconds[1]), median(ratios), clipPixels};
}

/// A label map a bench row reads, with its name and table.
struct BenchLabels {
    std::shared_ptr<const io::LabelMap> map;
    std::string name;
    std::optional<io::LabelTable> table;
    scene::LabelInput input() const { return {map.get(), name, table ? &*table : nullptr}; }
};

BenchLabels readBenchLabels(const std::filesystem::path& path,
                            const std::filesystem::path& table = {})
{
    BenchLabels labels;
    labels.map = std::make_shared<const io::LabelMap>(io::readLabelMap(path));
    labels.name = path.string();
    labels.table = table.empty() ? io::findLabelTableBeside(path) : io::readLabelTable(table);
    return labels;
}

/// The label map of --labels, as the scene read it.
BenchLabels sceneLabels(const scene::SceneSpec& spec, const Scene& scene)
{
    return {scene.labelMap, spec.labels.string(), scene.labelTable};
}

const std::filesystem::path kAal = "/usr/share/mricron/templates/aal.nii.gz";

/// The tags of the tag row (`--tags on`): the labels of `--labels`, else every label of AAL (the
/// phantom's labels when mricron-data is missing).
render::TagSet benchTagSet(const scene::SceneSpec& spec, const Scene& scene)
{
    scene::TagSpec tags = spec.tags;
    tags.enabled = true;
    if (!spec.labels.empty()) {
        const BenchLabels labels = sceneLabels(spec, scene);
        return scene::buildTagSet(tags, *scene.volume, labels.input(), labels.table, scene.window);
    }
    if (scene.volumeName != "phantom" && std::filesystem::exists(kAal)) {
        const BenchLabels labels = readBenchLabels(kAal, spec.labelTable);
        return scene::buildTagSet(tags, *scene.volume, labels.input(), labels.table, scene.window);
    }
    render::TagSet set;
    const io::Phantom phantom = io::makePhantom(scene.volume->grid.dims.x);
    set.tags = std::make_shared<io::LabelMap>(phantom.labels);
    set.styles.resize(phantom.labels.distinctLabels().size());
    return set;
}

/// The clip objects of the clip rows and the label map they read: what the flags ask for, else
/// the AAL hippocampi (the phantom's when mricron-data is missing).
struct BenchClip {
    scene::ClipSpec clip;
    BenchLabels labels;
};

BenchClip benchClip(const scene::SceneSpec& spec, const Scene& scene)
{
    BenchClip bench;
    if (spec.clip.any()) {
        bench.clip = spec.clip;
        if (!spec.labels.empty()) bench.labels = sceneLabels(spec, scene);
        return bench;
    }
    if (scene.volumeName != "phantom" && std::filesystem::exists(kAal)) {
        bench.labels = readBenchLabels(kAal);
        bench.clip.objects = {scene::ClipObjectSpec::ofLabels({37, 38})};
    } else {
        bench.clip.objects = {
            scene::ClipObjectSpec::ofShape(segmentation::Shape::parse("sphere:-20,-5,-12,9"))};
    }
    return bench;
}

void printRows(const std::vector<Row>& rows)
{
    std::printf("\n%-20s %-9s %-10s %-11s %7s %9s %7s %9s %8s\n", "scene", "renderer", "compositor",
                "size", "frames", "fps", "ratio", "build s", "clip px");
    for (const Row& row : rows) {
        char ratio[32] = "";
        if (row.ratio > 0.0) std::snprintf(ratio, sizeof ratio, "%.2fx", row.ratio);
        char build[32] = "";
        if (row.buildSeconds > 0.0) std::snprintf(build, sizeof build, "%.3f", row.buildSeconds);
        char pixels[32] = "";
        if (row.clipPixels > 0.0)
            std::snprintf(pixels, sizeof pixels, "%.0f%%", 100.0 * row.clipPixels);
        std::printf("%-20s %-9s %-10s %-11s %7d %9.2f %7s %9s %8s\n", row.scene.c_str(),
                    row.renderer.c_str(), row.compositor.c_str(),
                    (std::to_string(row.size.x) + "x" + std::to_string(row.size.y)).c_str(),
                    row.frames, row.fps, ratio, build, pixels);
    }
}

/// The volume resampled trilinearly onto `dims` voxels over the same box (the paper's 256^3).
io::Volume resampledVolume(const io::Volume& volume, glm::ivec3 dims)
{
    io::Volume out;
    out.scale = volume.scale;
    out.offset = volume.offset;
    out.minValue = volume.minValue;
    out.maxValue = volume.maxValue;
    out.sourceType = volume.sourceType;
    out.grid.dims = dims;
    // Voxel corners stay on the box: new voxel v sits at old voxel (v + 0.5) * old / new - 0.5.
    const glm::dvec3 ratio = glm::dvec3(volume.grid.dims) / glm::dvec3(dims);
    glm::dmat4 oldFromNew(1.0);
    for (int axis = 0; axis < 3; ++axis) {
        oldFromNew[axis][axis] = ratio[axis];
        oldFromNew[3][axis] = 0.5 * ratio[axis] - 0.5;
    }
    out.grid.worldFromVoxel = volume.grid.worldFromVoxel * oldFromNew;
    out.stored.resize(out.grid.voxelCount());
    const glm::ivec3 last = volume.grid.dims - 1;
    const auto texel = [&](glm::ivec3 v) {
        v = glm::clamp(v, glm::ivec3(0), last);
        return float(volume.stored[volume.grid.index(v.x, v.y, v.z)]);
    };
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x) {
                const glm::vec3 at(oldFromNew * glm::dvec4(x, y, z, 1.0));
                out.stored[out.grid.index(x, y, z)] =
                    std::uint16_t(std::lround(render::trilinearAt(at, texel)));
            }
    return out;
}

/// The rows of the paper's Table 1 (no clipping, the voxelized clip object, depth-based probing
/// and cutting) and depth-peel, on the volume resampled to 256^3, at 512^2 and 1024^2.
std::vector<Row> table1Rows(const Scene& scene, const BenchClip& clip, int frames, double stepDeg,
                            const std::vector<glm::ivec2>& sizes,
                            const std::vector<std::string>& compositors)
{
    Scene paper;
    paper.volume =
        std::make_shared<const io::Volume>(resampledVolume(*scene.volume, {256, 256, 256}));
    paper.volumeName = scene.volumeName + " at 256^3";
    paper.tf = scene.tf;
    paper.camera = scene.camera;
    paper.settings = scene.settings;
    render::RayCaster rayCaster(*paper.volume);
    rayCaster.setTransferFunction(paper.tf);
    using render::ClipMode;
    using render::ClipTechnique;
    const std::pair<ClipTechnique, ClipMode> clipRows[] = {
        {ClipTechnique::VoxelBinary, ClipMode::Cut}, {ClipTechnique::VoxelDistance, ClipMode::Cut},
        {ClipTechnique::DepthPair, ClipMode::Probe}, {ClipTechnique::DepthPair, ClipMode::Cut},
        {ClipTechnique::DepthPeel, ClipMode::Probe}, {ClipTechnique::DepthPeel, ClipMode::Cut}};
    // Each clip set is built once, for both sizes.
    std::vector<render::ClipSet> clipSets;
    std::vector<double> buildSeconds;
    for (const auto& [technique, mode] : clipRows) {
        scene::ClipSpec spec = clip.clip;
        spec.technique = technique;
        spec.mode = mode;
        const auto buildStart = Clock::now();
        clipSets.push_back(scene::buildClipSet(spec, *paper.volume, clip.labels.input()));
        buildSeconds.push_back(secondsSince(buildStart));
    }
    std::vector<Row> rows;
    for (const std::string& compositor : compositors)
        for (const glm::ivec2 size : sizes) {
            paper.settings.size = size;
            paper.settings.compositor =
                compositor == "slices" ? render::Compositor::Slices : render::Compositor::RayCast;
            rayCaster.setClipSet({});
            rayCaster.renderAndWait(paper.camera, paper.settings); // shaders, framebuffer
            rows.push_back({"no-clip", "volclip", compositor, paper.settings.size, frames,
                            medianFps(rayCaster, paper, frames, stepDeg)});
            for (std::size_t i = 0; i < clipSets.size(); ++i) {
                const auto& [technique, mode] = clipRows[i];
                rayCaster.setClipSet(clipSets[i]);
                const PairedFps paired =
                    interleavedFps(rayCaster, paper, frames, stepDeg,
                                   [&](bool on) { rayCaster.setClipEnabled(on); });
                rows.push_back({std::string(nameOf(technique)) + "-" + nameOf(mode), "volclip",
                                compositor, paper.settings.size, frames, paired.fps, paired.ratio,
                                buildSeconds[i], paired.clipPixels});
            }
        }
    return rows;
}

/// The flags of `bench`.
struct BenchOptions {
    SceneFlags scene;
    int frames = 30;
    std::string json;
    bool vsVtk = false;
    bool table1 = false;
    std::string compositor = "raycast";
    bool noVtk = false;
    double azimuthStepDeg = 5.0;
    std::string saveFrames;
    bool segmentation = false;
    std::string dicomScan;
    bool clip = false;
    std::vector<std::string> clipRows;
    bool viewer = false;
    double dragSeconds = 3.0;
    int movieFrames = 0; ///< --movie N: a turntable of N frames, rendered and encoded
};

void addBenchFlags(CLI::App& command, BenchOptions& options)
{
    addSceneFlags(command, options.scene);
    command.add_option("--frames", options.frames, "timed frames per row (default 30)")
        ->check(CLI::Range(1, 100000));
    command.add_option("--json", options.json, "write the table as JSON");
    command.add_flag("--table1", options.table1,
                     "the rows of the paper's Table 1 and depth-peel on the volume resampled to "
                     "256^3, at 512x512 and 1024x1024 (or --size), both compositors");
    command
        .add_option("--compositor", options.compositor,
                    "raycast (default) or slices (the paper's view-aligned 3D-texture "
                    "slicing); --table1 runs both unless given")
        ->check(CLI::IsMember({"raycast", "slices"}));
    command.add_flag("--vs-vtk", options.vsVtk,
                     "with VTK, also one clip plane and every label with its own transfer "
                     "function (VTK's label-map mask); without it, VTK renders the no-clip scene");
    command.add_flag("--no-vtk", options.noVtk, "volclip only");
    command
        .add_option("--movie", options.movieFrames,
                    "rows of a turntable movie of N frames (360 takes a degree a frame): its "
                    "frames rendered alone (movie-render), and rendered and encoded to H.264 MP4 "
                    "beside it (movie-mp4), each over the scene's fps turning as the movie does")
        ->check(CLI::Range(2, 100000));
    command.add_option("--orbit", options.azimuthStepDeg, "azimuth step per frame, degrees");
    command.add_flag("--clip", options.clip,
                     "rows for every clip technique, probe and cut (default object: the AAL "
                     "hippocampi)");
    command.add_option("--clip-rows", options.clipRows,
                       "with --clip, only these rows, e.g. voxel-binary-cut depth-pair-probe");
    command.add_flag("--segmentation", options.segmentation,
                     "time label map -> mesh and -> distance field instead of rendering");
    command
        .add_option("--dicom-scan", options.dicomScan,
                    "time the scan of a DICOM folder tree (headers, series) instead of rendering")
        ->check(CLI::ExistingDirectory);
    command.add_flag("--viewer", options.viewer,
                     "the viewer under a scripted drag (orbit, clip object, transfer function "
                     "point) on left-hemisphere-cut at --size (default 512x512), under Xvfb "
                     "without a display: interface frame times, drag and full frame rates");
    command.add_option("--drag-seconds", options.dragSeconds, "with --viewer: each drag's time")
        ->check(CLI::Range(0.5, 60.0));
    command
        .add_option("--save-frames", options.saveFrames,
                    "folder for the last frame of each renderer (to check they agree)")
        ->check(CLI::ExistingDirectory);
}

/// --clip-rows names rows of --clip.
void checkClipRows(const BenchOptions& options)
{
    std::vector<std::string> clipRowNames;
    for (const std::string& technique : namesOf<render::ClipTechnique>())
        for (const std::string& mode : namesOf<render::ClipMode>())
            clipRowNames.push_back(technique + "-" + mode);
    for (const std::string& row : options.clipRows) {
        if (std::find(clipRowNames.begin(), clipRowNames.end(), row) == clipRowNames.end())
            throw Error("--clip-rows " + row +
                        ": not a clip row (TECHNIQUE-probe or "
                        "TECHNIQUE-cut, e.g. voxel-binary-cut)");
    }
    if (!options.clipRows.empty() && !options.clip) throw Error("--clip-rows needs --clip");
}

/// The seconds of loading the scene, uploading the volume and rendering the first frame.
struct PipelineSeconds {
    double load = 0.0;
    double upload = 0.0;
    double firstFrame = 0.0;
};

/// A rendering bench in progress: the scene and its ray caster (on `context`), and the rows
/// measured so far.
struct BenchRun {
    const BenchOptions& options;
    const scene::SceneSpec& spec; ///< with its tags and fading (the scene has neither)
    Scene& scene;
    gl::Context& context;
    render::RayCaster& rayCaster;
    std::vector<Row> rows;
    std::vector<VersusRow> versus;
    std::string vtkRenderer;

    /// The paired fps of the scene with the part that `enable` switches, interleaved with
    /// frames without it.
    PairedFps paired(const std::function<void(bool)>& enable)
    {
        return interleavedFps(rayCaster, scene, options.frames, options.azimuthStepDeg, enable);
    }
    void addRow(const std::string& name, const PairedFps& fps)
    {
        rows.push_back({name, "volclip", options.compositor, scene.settings.size, options.frames,
                        fps.fps, fps.ratio});
    }
    /// The last frame of the ray caster, as --save-frames keeps it.
    void saveVolclipFrame(const std::string& name)
    {
        if (!options.saveFrames.empty())
            io::writePng(rayCaster.render(scene.camera, scene.settings),
                         std::filesystem::path(options.saveFrames) / name);
    }
};

/// --table1: the paper's rows, printed and written as JSON.
int runTable1(BenchRun& run, const CLI::App& command, const std::string& glRenderer)
{
    const BenchOptions& options = run.options;
    const Scene& scene = run.scene;
    // The paper's sizes, and both compositors, unless asked for others.
    const std::vector<glm::ivec2> sizes = command.count("--size") > 0
                                              ? std::vector<glm::ivec2>{scene.settings.size}
                                              : std::vector<glm::ivec2>{{512, 512}, {1024, 1024}};
    const std::vector<std::string> compositors =
        command.count("--compositor") > 0 ? std::vector<std::string>{options.compositor}
                                          : std::vector<std::string>{"slices", "raycast"};
    const std::vector<Row> rows = table1Rows(scene, benchClip(run.spec, scene), options.frames,
                                             options.azimuthStepDeg, sizes, compositors);
    std::printf("volume     %s (%d x %d x %d) resampled to 256 x 256 x 256\n",
                scene.volumeName.c_str(), scene.volume->grid.dims.x, scene.volume->grid.dims.y,
                scene.volume->grid.dims.z);
    std::printf("machine    %s, %u CPUs\n", glRenderer.c_str(),
                std::thread::hardware_concurrency());
    printRows(rows);
    if (!options.json.empty()) {
        nlohmann::json json = {
            {"machine",
             {{"gl_renderer", glRenderer}, {"cpus", std::thread::hardware_concurrency()}}},
            {"volume", scene.volumeName},
            {"table1", true},
            {"rows", nlohmann::json::array()},
        };
        for (const Row& row : rows) json["rows"].push_back(toJson(row));
        writeJsonFile(options.json, json);
    }
    return 0;
}

/// --clip: a row for each technique and mode (or those of --clip-rows).
void addClipRows(BenchRun& run)
{
    const std::vector<std::string>& only = run.options.clipRows;
    BenchClip bench = benchClip(run.spec, run.scene);
    for (const auto& [technique, techniqueName] : NameTable<render::ClipTechnique>::entries)
        for (const auto& [mode, modeName] : NameTable<render::ClipMode>::entries) {
            const std::string row = std::string(techniqueName) + "-" + modeName;
            if (!only.empty() && std::find(only.begin(), only.end(), row) == only.end()) continue;
            bench.clip.technique = technique;
            bench.clip.mode = mode;
            // The ratio is over no-clip frames interleaved with the clip frames.
            const auto buildStart = Clock::now();
            run.rayCaster.setClipSet(
                scene::buildClipSet(bench.clip, *run.scene.volume, bench.labels.input()));
            glFinish();
            const double buildSeconds = secondsSince(buildStart);
            const PairedFps paired = run.paired([&](bool on) { run.rayCaster.setClipEnabled(on); });
            run.rows.push_back({row, "volclip", run.options.compositor, run.scene.settings.size,
                                run.options.frames, paired.fps, paired.ratio, buildSeconds,
                                paired.clipPixels});
        }
    run.rayCaster.setClipSet({});
}

/// The scene's tags, a row of their own against the same render without them.
void addTagRow(BenchRun& run)
{
    const render::TagSet tags = benchTagSet(run.spec, run.scene);
    run.rayCaster.setTagSet(tags);
    run.addRow("tags-" + std::to_string(tags.styles.size()),
               run.paired([&](bool on) { run.rayCaster.setTagsEnabled(on); }));
    run.rayCaster.setTagSet({});
}

/// The scene's fading, a row of its own against the same render without it.
void addFadeRow(BenchRun& run)
{
    const BenchLabels labels = sceneLabels(run.spec, run.scene);
    run.rayCaster.setFade(scene::buildFadeField(run.spec.fade, *run.scene.volume, labels.input()));
    run.addRow("fade", run.paired([&](bool on) { run.rayCaster.setFadeEnabled(on); }));
    run.rayCaster.setFade({});
}

/// The scene's overlays, a row of their own against the same render without them.
void addOverlayRow(BenchRun& run)
{
    run.rayCaster.setOverlays(run.scene.overlays);
    run.addRow("overlays-" + std::to_string(run.scene.overlays.overlays.size()),
               run.paired([&](bool on) { run.rayCaster.setOverlaysEnabled(on); }));
    run.rayCaster.setOverlays({});
}

/// --movie N: the turntable of N frames (one turn) rendered as `volclip movie` renders it, alone
/// and with MP4 encoding beside it, each against the scene's fps at the movie's cameras.
void addMovieRows(BenchRun& run)
{
    const int frames = run.options.movieFrames;
    // The scene of the no-clip row: nothing the rows after it add.
    scene::SceneSpec spec = run.spec;
    spec.clip = {};
    spec.tags = {};
    spec.fade = {};
    spec.overlays = {};
    spec.movie = {};
    spec.movie.fps = 30;
    spec.movie.durationS = double(frames) / 30.0;
    spec.movie.turntableDeg = 360.0;
    Scene scene = run.scene;
    scene.clips = {};
    scene.overlays = {};
    run.rayCaster.setClipSet({});
    run.rayCaster.setTagSet({});
    run.rayCaster.setFade({});
    run.rayCaster.setOverlays({});
    const double stepDeg = 360.0 / double(frames);
    const double sceneFps = medianFps(run.rayCaster, scene, frames, stepDeg);
    const auto add = [&](const std::string& name, double fps) {
        run.rows.push_back({name, "volclip", run.options.compositor, scene.settings.size, frames,
                            fps, fps / sceneFps});
    };
    movie::MovieFrames movieFrames(spec, scene, run.rayCaster);
    const auto start = Clock::now();
    for (int k = 0; k < movieFrames.count(); ++k) movieFrames.render(k);
    add("movie-render", double(frames) / secondsSince(start));
    const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                       ("volclip-bench-" + std::to_string(::getpid()) + ".mp4");
    const movie::MovieTimings timings = movie::writeMovie(movieFrames, file);
    std::error_code ignored;
    std::filesystem::remove(file, ignored);
    add("movie-mp4", double(timings.frames) / timings.totalS);
    std::printf("movie      %d frames: scene %.2f fps turning as the movie; encoding took %.2f s "
                "on its own thread beside %.2f s of rendering\n",
                frames, sceneFps, timings.encodeS, timings.renderS);
}

/// VTK's row of the scene (`name` "no-clip" for none of `clipping`): its fps.
double addVtkRow(BenchRun& run, const std::string& name, const PeerClipping& clipping = {})
{
    const BenchOptions& options = run.options;
    const Scene& scene = run.scene;
    // One thread cannot hold an EGL and a GLX context at once.
    run.context.releaseCurrent();
    const PeerRun peer = renderWithVtk(*scene.volume, scene.tf, scene.camera, scene.settings,
                                       options.frames, options.azimuthStepDeg, clipping);
    run.context.makeCurrent();
    // The renderer of VTK's first run (its no-clip row) is the one the table names.
    if (run.vtkRenderer.empty()) run.vtkRenderer = peer.glRenderer;
    if (!options.saveFrames.empty())
        io::writePng(peer.lastFrame,
                     std::filesystem::path(options.saveFrames) /
                         ("vtk-" + (name == "no-clip" ? "" : name + "-") + "last-frame.png"));
    run.rows.push_back({"vtk-" + name, "vtk", "raycast", scene.settings.size, options.frames,
                        1.0 / median(peer.frameSeconds)});
    return run.rows.back().fps;
}

/// --vs-vtk: one clip plane and every label with its own transfer function, both ways.
void addVersusVtkRows(BenchRun& run)
{
    const Scene& scene = run.scene;
    render::RayCaster& rayCaster = run.rayCaster;
    // One clip plane through the centre, the patient's right half (x > centre) cut away:
    // analytic in both (the rays' intervals end at the plane).
    const glm::dvec3 centre = scene.volume->grid.centreWorld();
    scene::ClipSpec plane;
    plane.planes = {render::ClipPlane{centre, {-1.0, 0.0, 0.0}}};
    rayCaster.setClipSet(scene::buildClipSet(plane, *scene.volume, {}));
    const PairedFps planeFps = run.paired([&](bool on) { rayCaster.setClipEnabled(on); });
    run.saveVolclipFrame("volclip-clip-plane-last-frame.png");
    rayCaster.setClipSet({});
    run.addRow("clip-plane", planeFps);
    PeerClipping vtkPlane;
    vtkPlane.planeOriginMm = centre;
    vtkPlane.planeNormal = {-1.0, 0.0, 0.0};
    run.versus.push_back({"clip-plane", planeFps.fps, addVtkRow(run, "clip-plane", vtkPlane)});

    // Every label of the label map with its own transfer function: volclip's tags, VTK's
    // label-map mask.
    render::TagSet tags = benchTagSet(run.spec, scene);
    tags.smoothBoundaries = run.spec.tags.boundaries != scene::TagBoundaries::Nearest;
    rayCaster.setTagSet(tags);
    const PairedFps tagFps = run.paired([&](bool on) { rayCaster.setTagsEnabled(on); });
    run.saveVolclipFrame("volclip-tags-last-frame.png");
    rayCaster.setTagSet({});
    const std::string tagScene = "tags-" + std::to_string(tags.styles.size());
    run.addRow(tagScene, tagFps);
    PeerClipping vtkMask;
    vtkMask.labels = tags.tags.get();
    for (const render::TagStyle& style : tags.styles)
        vtkMask.labelTfs.push_back(render::tagTransferFunction(scene.tf, style));
    run.versus.push_back({tagScene, tagFps.fps, addVtkRow(run, tagScene, vtkMask)});
}

void printBench(const BenchRun& run, const std::string& glRenderer, const PipelineSeconds& seconds)
{
    const Scene& scene = run.scene;
    std::printf("volume     %s (%d x %d x %d)\n", scene.volumeName.c_str(),
                scene.volume->grid.dims.x, scene.volume->grid.dims.y, scene.volume->grid.dims.z);
    std::printf("machine    %s, %u CPUs%s%s\n", glRenderer.c_str(),
                std::thread::hardware_concurrency(), run.vtkRenderer.empty() ? "" : "; VTK on ",
                run.vtkRenderer.c_str());
    std::printf("settings   tf %s, step %.2f voxels, shading %s, orbit %.1f deg/frame\n",
                (run.spec.tf.points ? "custom" : nameOf(run.spec.tf.preset)),
                scene.settings.stepVoxels, scene.settings.shading ? "on" : "off",
                run.options.azimuthStepDeg);
    std::printf("pipeline   load %.3f s, upload %.3f s, first frame %.3f s, GPU memory %.1f MiB\n",
                seconds.load, seconds.upload, seconds.firstFrame,
                double(run.rayCaster.gpuBytes()) / (1024.0 * 1024.0));
    printRows(run.rows);
    if (!run.versus.empty())
        std::printf("\n%-20s %12s %9s %9s\n", "volclip / vtk", "volclip fps", "vtk fps", "ratio");
    for (const VersusRow& row : run.versus)
        std::printf("%-20s %12.2f %9.2f %8.2fx\n", row.scene.c_str(), row.volclipFps, row.vtkFps,
                    row.volclipFps / row.vtkFps);
}

nlohmann::json benchJson(const BenchRun& run, const std::string& glRenderer,
                         const PipelineSeconds& seconds)
{
    nlohmann::json json = {
        {"machine",
         {{"gl_renderer", glRenderer},
          {"vtk_gl_renderer", run.vtkRenderer},
          {"cpus", std::thread::hardware_concurrency()}}},
        {"volume", run.scene.volumeName},
        {"pipeline",
         {{"load_s", seconds.load},
          {"upload_s", seconds.upload},
          {"first_frame_s", seconds.firstFrame},
          {"gpu_bytes", run.rayCaster.gpuBytes()}}},
        {"rows", nlohmann::json::array()},
    };
    for (const Row& row : run.rows) json["rows"].push_back(toJson(row));
    if (!run.versus.empty())
        json["volclip_over_vtk"] = run.versus.front().volclipFps / run.versus.front().vtkFps;
    json["vs_vtk"] = nlohmann::json::array();
    for (const VersusRow& row : run.versus)
        json["vs_vtk"].push_back({{"scene", row.scene},
                                  {"volclip_fps", row.volclipFps},
                                  {"vtk_fps", row.vtkFps},
                                  {"ratio", row.volclipFps / row.vtkFps}});
    return json;
}

/// The rendering bench: volclip's rows, VTK's, and their comparison.
int runRenderBench(const BenchOptions& options, const CLI::App& command)
{
    checkClipRows(options);
    PipelineSeconds seconds;
    const auto loadStart = Clock::now();
    // The tags, fading and overlays are rows of their own (against the same render without
    // them): the scene's overlays reach the ray caster in their row alone.
    const scene::SceneSpec spec = options.scene.finish(SceneFlags::Checks::AllButTags);
    scene::SceneSpec sceneSpec = spec;
    const bool tagRow = sceneSpec.tags.enabled;
    sceneSpec.tags = {};
    sceneSpec.fade = {};
    Scene scene = buildScene(sceneSpec);
    scene.settings.compositor =
        options.compositor == "slices" ? render::Compositor::Slices : render::Compositor::RayCast;
    seconds.load = secondsSince(loadStart);

    const auto context = gl::createHeadlessContext();
    const std::string glRenderer = context->renderer();
    const auto uploadStart = Clock::now();
    render::RayCaster rayCaster(*scene.volume);
    rayCaster.setTransferFunction(scene.tf);
    glFinish();
    seconds.upload = secondsSince(uploadStart);

    BenchRun run{options, spec, scene, *context, rayCaster, {}, {}, {}};
    if (options.table1) return runTable1(run, command, glRenderer);
    const auto firstStart = Clock::now();
    rayCaster.renderAndWait(scene.camera, scene.settings); // compiles the shaders too
    seconds.firstFrame = secondsSince(firstStart);

    run.rows.push_back({"no-clip", "volclip", options.compositor, scene.settings.size,
                        options.frames,
                        medianFps(rayCaster, scene, options.frames, options.azimuthStepDeg)});
    run.saveVolclipFrame("volclip-last-frame.png");
    if (options.clip) addClipRows(run);
    if (tagRow) addTagRow(run);
    if (spec.fade.any()) addFadeRow(run);
    if (!scene.overlays.empty()) addOverlayRow(run);
    if (options.movieFrames > 0) addMovieRows(run);
    if (!options.noVtk) addVtkRow(run, "no-clip");
    // --vs-vtk: two more scenes both ways, volclip's rows with their ratios over no clipping
    // and each scene's fps over VTK's.
    if (!run.vtkRenderer.empty())
        run.versus.push_back({"no-clip", run.rows.front().fps, run.rows.back().fps});
    if (options.vsVtk) addVersusVtkRows(run);

    printBench(run, glRenderer, seconds);
    if (!options.json.empty()) writeJsonFile(options.json, benchJson(run, glRenderer, seconds));
    return 0;
}

} // namespace

CommandRunner addBenchCommand(CLI::App& root)
{
    auto options = std::make_shared<BenchOptions>();
    CLI::App* command = root.add_subcommand(
        "bench", "Frames per second of volclip and of VTK's GPU ray caster, side by side");
    addBenchFlags(*command, *options);
    return [options, command] {
        if (!options->json.empty()) io::checkOutputPath(options->json, {".json"}, "--json");
        if (options->vsVtk && options->noVtk)
            throw Error("--vs-vtk and --no-vtk exclude each other");
        if (options->segmentation) return runSegmentationBench(options->json);
        if (!options->dicomScan.empty())
            return runDicomScanBench(options->dicomScan, options->json);
        if (options->viewer)
            return runViewerBench(options->scene.spec.render.size, options->dragSeconds,
                                  options->json);
        return runRenderBench(*options, *command);
    };
}

} // namespace volclip::app
