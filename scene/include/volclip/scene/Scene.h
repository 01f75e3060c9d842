#pragma once

#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Camera.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/Fade.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/Tags.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/SceneSpec.h"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace volclip::scene {

/// One of the label maps merged into a scene's label map (SceneSpec::labels, then moreLabels).
struct LabelSource {
    std::filesystem::path path;
    std::size_t labelCount = 0; ///< the distinct non-zero ids of the file
    /// Each id of the file -> its id in the merged map: the same unless an earlier map has it.
    std::map<std::uint16_t, std::uint16_t> mergedIds;
};

/// A scene ready to render: what build() makes of a SceneSpec.
struct Scene {
    std::shared_ptr<const io::Volume> volume;
    std::string volumeName; ///< the file, or "phantom"
    render::Window window;  ///< the intensity window presets are laid over
    render::TransferFunction tf;
    render::OrbitCamera camera;
    render::RenderSettings settings;
    render::ClipSet clips;
    render::TagSet tags;
    render::FadeField fade;
    render::OverlaySet overlays;
    /// The label map and its table, when the spec names a label map: for slices and label lists.
    /// With more_labels, the maps merged on the grid of the first (docs/formats.md).
    std::shared_ptr<const io::LabelMap> labelMap;
    std::optional<io::LabelTable> labelTable;
    /// The label maps merged into labelMap, the first first; empty without a label map.
    std::vector<LabelSource> labelSources;
    /// What the user should hear about (a 4D volume shown at frame 0, a downsampled volume, a
    /// clip object outside the volume), for the front end to show.
    std::vector<std::string> warnings;
    /// The spec built, its label names resolved to IDs: what a front end keeps and saves.
    SceneSpec spec;
};

/// Bad input about one part of a spec: `field` is its key path as presets spell it
/// ("tags.unclipped", "clip.objects[1]"), so a front end can name its own flag for it instead.
class SpecError : public Error {
public:
    /// `needed`: the field whose absence is the problem ("labels" for tags without a label
    /// map), for the front end to name as well; "" when there is none.
    SpecError(std::string field, std::string problem, std::string needed = {})
        : Error(field + ": " + problem + (needed.empty() ? "" : " (" + needed + ")")),
          field_(std::move(field)), problem_(std::move(problem)), needed_(std::move(needed))
    {
    }
    const std::string& field() const { return field_; }
    const std::string& problem() const { return problem_; }
    const std::string& needed() const { return needed_; }

private:
    std::string field_;
    std::string problem_;
    std::string needed_;
};

/// Every check of a spec that needs no file, each naming the spec field as presets spell it: the
/// number of clip objects and planes, clip objects of labels, tags and fading without a label
/// map (`labelMapGiven`: the spec names one, or one is given in memory), further label maps
/// without a first, control points with a window, fading's width, context or resolution without
/// its labels, and the ranges of the values (`transfer_function.window` above 0,
/// `transfer_function.level` finite, `render.step` 0.01..8, `camera.azimuth` finite,
/// `camera.elevation` -90..90, `camera.zoom` above 0, `clip.resolution` 0..1024,
/// `clip.smooth_iterations` 0..1000, `clip.decimate` 0 or 0.001..1, `clip.peel_layers` 2..64;
/// at most render::kMaxOverlays `overlays`, each with a file or data, `overlays[i].frame` 0 or
/// more, `overlays[i].threshold` low and high 0..1e30 with low <= high, `overlays[i].opacity`
/// 0..1, colour maps named). The builder checks what needs the overlay's file: that it overlaps
/// the volume, has the frame asked for (a 4D file needs one), some value, and colour maps that
/// exist.
/// build() calls it first; front ends call it to refuse a spec before building, naming their own
/// flag or argument for the field, and check no value of it themselves.
void validate(const SceneSpec& spec, bool labelMapGiven);

/// Throws SpecError (`measurements[i].points...`) unless each measurement has the points its
/// kind needs, all inside `grid`'s box (half a voxel of slack). build() calls it.
void checkMeasurements(const std::vector<MeasurementSpec>& measurements, const io::Grid& grid);

/// Thrown by build() when its Progress asks it to stop. Not bad input: no Error.
class Cancelled : public std::exception {
public:
    const char* what() const noexcept override { return "cancelled"; }
};

/// How a build reports on itself and learns that it should stop.
struct Progress {
    /// Called from the building thread with the name of the stage starting ("reading the volume",
    /// "clip object 2 of 3") and the fraction of the whole build done before it (0..1).
    std::function<void(std::string_view stage, double fraction)> report;
    /// When set (from any thread) the build throws Cancelled at its next stage.
    const std::atomic<bool>* cancel = nullptr;
};

/// The most voxels along an axis of a volume the renderers take: GL_MAX_3D_TEXTURE_SIZE is at
/// least this on every OpenGL 4.5 GPU (llvmpipe's is this; NVIDIA's 16384). A fixed limit, not
/// this GPU's, so that a scene renders alike everywhere. Longer volumes are downsampled.
inline constexpr int kMaxVolumeSide = 2048;

/// Colin27 from mricron-data when installed, else empty (the phantom stands in).
std::filesystem::path demoVolumePath();

/// The default intensity window of a volume: from its darkest voxels to the 99.9th percentile.
render::Window defaultWindow(const io::Volume& volume);

/// Data given in memory (the Python module's arrays) instead of the spec's files: a volume
/// given stands for SceneSpec::volume (frame and series unused), a label map for
/// SceneSpec::labels (and label_table), whatever the spec's paths say. The names are what
/// messages and Scene::volumeName call them.
struct SceneInputs {
    std::shared_ptr<const io::Volume> volume;
    std::string volumeName = "array";
    std::shared_ptr<const io::LabelMap> labels;
    std::optional<io::LabelTable> labelTable;
    std::string labelsName = "label array";
    /// The intensity window presets are laid over (Scene::window), when the front end keeps one
    /// of its own: the viewer's, which stays when its opacity curve editor replaces the spec's
    /// window with control points. Unset: the spec's window, else the volume's default.
    std::optional<render::Window> window;
};

/// Builds scenes, keeping what it read and computed for the next build: a spec that differs
/// only in camera, render settings, clip transform or mode, or the look of its overlays (colours,
/// thresholds, opacity, mode), rebuilds nothing but the cheap parts, and one that only moves its
/// clip objects between depth techniques keeps their meshes. Not
/// thread-safe itself; one builder runs on one thread at a time (any thread).
class SceneBuilder {
public:
    SceneBuilder();
    ~SceneBuilder();
    /// A builder that holds what `other` holds (the same volume and label maps, not copies)
    /// and goes on from there on its own: for a build that may not be kept (the viewer's new
    /// scenes, kept only once the GPU takes them).
    SceneBuilder(const SceneBuilder& other);
    SceneBuilder& operator=(const SceneBuilder&) = delete;

    /// Load the files and build the clip set, tags and fade field. Throws Error (often
    /// SpecError) on bad input, Cancelled when asked to stop; a failed or cancelled build keeps
    /// what the builder had.
    Scene build(const SceneSpec& spec, const Progress& progress = {});
    /// The same, with data in memory standing for the spec's files (SceneInputs); the builder
    /// re-uses what it made of the same objects (compared by address).
    Scene build(const SceneSpec& spec, const SceneInputs& inputs, const Progress& progress = {});

    /// What the last builds had to compute: for tests of re-use.
    struct Counts {
        int volumeReads = 0;
        int labelReads = 0; ///< label map files read, more_labels' included
        int labelMerges = 0;
        int clipBuilds = 0;
        int tagBuilds = 0;
        int fadeBuilds = 0;
        int overlayReads = 0; ///< overlay files read (frames of them), not values in memory
    };
    const Counts& counts() const { return counts_; }

private:
    struct Cache;
    std::unique_ptr<Cache> cache_;
    Counts counts_;
};

/// One build without re-use.
Scene build(const SceneSpec& spec, const Progress& progress = {});

/// A label map and the name of its file (for messages); `map` null when the scene has none.
struct LabelInput {
    const io::LabelMap* map = nullptr;
    std::string name;
    /// The table that label names of the specs are looked up in; none: names are refused.
    const io::LabelTable* table = nullptr;
};

/// The parts of a scene as SceneBuilder builds them, for a front end that needs one alone
/// (bench times each technique's clip build, the demo cuts its pictures). A clip object that
/// misses the volume adds a warning to `warnings` when given.
render::ClipSet buildClipSet(const ClipSpec& clip, const io::Volume& volume,
                             const LabelInput& labels, const Progress& progress = {},
                             std::vector<std::string>* warnings = nullptr);
render::TagSet buildTagSet(const TagSpec& tags, const io::Volume& volume, const LabelInput& labels,
                           const std::optional<io::LabelTable>& table,
                           const render::Window& window);
render::FadeField buildFadeField(const FadeSpec& fade, const io::Volume& volume,
                                 const LabelInput& labels);

/// A warning for each clip object of `clips` (built from `clip`, its transform applied) that lies
/// wholly outside the volume's box.
void addOutsideWarnings(const ClipSpec& clip, const render::ClipSet& clips,
                        const io::Volume& volume, std::vector<std::string>& warnings);

/// Lay the spec's transform, mode, peel layers, surface shading and overlay over clip geometry
/// built from a spec of the same geometry (ClipSpec::geometry()): no rebuild.
void applyClipAppearance(const ClipLookSpec& clip, render::ClipSet& clips);

/// The transform the spec's translate, rotate and scale ask for, about the centre of the clip
/// objects' meshes (as buildClipSet places them).
glm::dmat4 clipTransform(const ClipLookSpec& clip, const render::ClipSet& clips);

/// The camera of the spec for a volume grid (a frame left aside: frameCamera resolves it).
render::OrbitCamera cameraFor(const CameraSpec& camera, const io::Grid& grid);

/// The camera's frame, when it has one, made its target and zoom, as build() does: the target
/// at the centre of the box of the frame's labels' voxels in `labels` (their names looked up in
/// its table; no labels: the volume's box), the zoom at which the box's corners, from the
/// camera's azimuth and elevation at its usual distance, reach 1/margin of the half width or
/// height of a picture of `size`. Throws SpecError (`camera.frame.labels`) for names the table
/// lacks, no label map, or labels with no voxel.
void frameCamera(CameraSpec& camera, const io::Grid& volumeGrid, const LabelInput& labels,
                 glm::ivec2 size);

} // namespace volclip::scene
