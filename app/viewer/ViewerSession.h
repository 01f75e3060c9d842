#pragma once

#include "Annotation.h"
#include "BuildWorker.h"
#include "UndoHistory.h"
#include "Timing.h"

#include "OpenData.h"
#include "ViewLayout.h"
#include "ViewRenderer.h"

#include "volclip/scene/Scene.h"
#include "volclip/scene/StandardViews.h"
#include "volclip/scene/SceneSpec.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/io/Image.h"
#include "volclip/reference/ReferenceRenderer.h"

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <future>
#include <map>
#include <mutex>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace volclip::render {
class RayCaster;
}

namespace volclip::app {

using scene::parseStandardView;
using scene::StandardView;
using scene::standardViewNames;

/// What the viewer shows of one label: in the slices' overlay and, when tagged, in 3D with its
/// own transfer function (paper §7).
struct LabelState {
    std::uint16_t id = 0;
    std::string name;
    glm::u8vec3 colour{200, 200, 200};
    bool shown = true;
    float opacity = 1.0f;
    bool tagged = false;
    bool keptInCut = false; // clipping leaves it alone ("keep the tumour while cutting the skull")
    double millilitres = 0.0; // its voxels times the label map's voxel volume
};

/// The interactive viewer's state and every action its panels, mouse and script take, without
/// a window: the scene spec stays the truth (so a preset saved from here renders the same with
/// `volclip render`), and each action redoes only what it changes. Moving the clip object
/// or the camera re-renders only; new clip geometry, tags and presets are built on a worker
/// thread while the old ones stay on screen, and applied by poll(). Requires the GL context that
/// was current at construction to be current in every member function.
class ViewerSession {
public:
    /// `builder`: the builder that built `scene`. Every later build (clip geometry, tags,
    /// presets, opened data, undo) goes through it on the worker and re-uses what it holds, as
    /// the CLI's and Python's builds do: a label map opened onto the volume shown does not read
    /// the volume again. None: a builder of its own, whose first build reads the files again.
    ViewerSession(scene::SceneSpec spec, scene::Scene scene,
                  std::shared_ptr<scene::SceneBuilder> builder = nullptr);
    ~ViewerSession();
    ViewerSession(const ViewerSession&) = delete;
    ViewerSession& operator=(const ViewerSession&) = delete;

    const scene::SceneSpec& spec() const { return spec_; }
    const scene::Scene& scene() const { return *scene_; }
    const render::OrbitCamera& camera() const { return camera_; }
    /// The spec with the current camera, as a preset would hold it.
    scene::SceneSpec currentSpec() const;

    // Camera (trackball as in VTK and 3D Slicer).
    void orbit(glm::dvec2 deltaPixels);
    void pan(glm::dvec2 deltaPixels, int viewHeightPixels);
    void zoomBy(double factor);
    void showStandardView(StandardView view);
    void resetCamera();

    // Transfer function of the untagged volume.
    void setTfPreset(render::TfPreset preset);
    void setTfPreset(const std::string& name); ///< throws Error for an unknown name
    void setWindow(double width, double level);
    /// Explicit control points (scanner units) from the opacity curve editor.
    void setTfPoints(std::vector<render::TfPoint> points);
    const render::Window& window() const { return scene_->window; }

    // Clipping.
    void setClipEnabled(bool enabled);
    bool clipEnabled() const { return clipEnabled_; }
    void setTechnique(render::ClipTechnique technique);
    void setTechnique(const std::string& name); ///< throws Error for an unknown name
    void setMode(render::ClipMode mode);
    void setMode(const std::string& name); ///< throws Error for an unknown name
    void setClipTranslate(const glm::dvec3& mm);
    void setClipRotate(const glm::dvec3& degrees);
    void setClipScale(double scale);
    glm::dvec3 clipTranslate() const { return spec_.clip.translateMm; }
    glm::dvec3 clipRotate() const { return spec_.clip.rotateDeg; }
    /// Move the clip objects in the view plane by a mouse drag (pixels, y down) in a 3D view of
    /// that height: the object follows the cursor at the depth of the camera's target.
    void dragClip(glm::dvec2 deltaPixels, int viewHeightPixels);
    /// A new shape for clip object `index` (a handle's drag), rebuilt on the worker. The clip
    /// transform turns and scales about the objects' centre, which the new shape may move: the
    /// translation makes up for it, so that nothing else moves. Throws Error for an object that
    /// is not a shape, or a shape of no extent.
    void setClipShape(std::size_t index, const segmentation::Shape& shape);
    /// Move clip plane `index` (a handle's drag): applies at once, without a build.
    void setClipPlane(std::size_t index, const render::ClipPlane& plane);
    const std::vector<render::ClipPlane>& clipPlanes() const { return spec_.clip.planes; }
    /// The clip transform as it applies to the objects' shapes (object to world mm).
    glm::dmat4 clipWorldFromObject() const;
    /// The clip objects in CSG order (rebuilt on the worker).
    const std::vector<scene::ClipObjectSpec>& clipObjects() const { return spec_.clip.objects; }
    void setClipObjects(std::vector<scene::ClipObjectSpec> objects);
    /// Add a box clip object around the labels `ids` (their voxels' world box, each side moved
    /// out by `marginMm`). Throws Error without a label map or when none of them is present.
    void addBoxAroundLabels(const std::vector<std::uint16_t>& ids, double marginMm);
    /// Add the label to the clip object of labels (making one) or take it out.
    void setLabelClips(std::uint16_t id, bool clips);
    bool labelClips(std::uint16_t id) const;
    void setClipSurface(bool shading, bool overlay);

    // Labels and tags.
    const std::vector<LabelState>& labels() const { return labels_; }
    /// The volume in mL of the labels `ids` together (a clip object's), from the label map.
    double labelsMillilitres(const std::vector<std::uint16_t>& ids) const;
    /// Per-label state from the panel; re-tags on the worker when tags change.
    void setLabel(const LabelState& state);
    void setTagsOn(bool on);
    bool tagsOn() const { return spec_.tags.enabled; }

    // Overlays (statistical maps, second modalities on grids of their own), in the spec, later
    // ones drawn over earlier ones. Their look (built-in colour maps, thresholds, opacity, style,
    // clipped) applies at once; their data (a file, its frame, a colour table file) is built on
    // the worker, whose builder reads a file once.
    const std::vector<scene::OverlaySpec>& overlays() const { return spec_.overlays; }
    /// Add an overlay of `file` with the default look, last. Throws Error past
    /// render::kMaxOverlays or for a file that does not exist.
    void addOverlay(const std::filesystem::path& file);
    /// Overlay `index` as `overlay` says. Throws Error for an index with no overlay, a threshold
    /// that is not a finite number of 0 or more, low above high, an opacity outside 0..1, or a
    /// colour map that is neither a built-in name nor a file.
    void setOverlay(std::size_t index, scene::OverlaySpec overlay);
    void removeOverlay(std::size_t index);
    /// The overlays' colour bars in the 3D view and its screenshots (render.colourBar); the
    /// slices always show them.
    void setColourBar(bool on);
    bool colourBar() const { return spec_.render.colourBar; }
    /// The overlays' thresholds as they apply: the spec's, else its defaults over the overlay's
    /// values (half the largest |value|, and the largest); 0..1 before its values are read.
    std::pair<float, float> overlayThresholds(std::size_t index) const;

    // Measurements (world mm), in the spec: saved in presets and screenshot sidecars.
    const std::vector<scene::MeasurementSpec>& measurements() const { return spec_.measurements; }
    /// Throws Error (naming the point) when it has the wrong number of points or one lies
    /// outside the volume.
    void addMeasurement(scene::MeasurementSpec measurement);
    /// What the 3D view shows at `pixel` of its picture at `viewSize` (rows top to bottom): the
    /// first sample along that pixel's ray that adds to the picture, as the reference renderer
    /// classifies, clips, tags and fades it (the point a person looks at there). One ray on the
    /// CPU, so that a pick needs neither the render thread nor a read-back.
    reference::RayPick pick3D(glm::ivec2 pixel, glm::ivec2 viewSize) const;
    void removeMeasurement(std::size_t index);

    // Slices: the crosshair (world mm) the three slice views go through, their window.
    glm::dvec3 crosshairWorld{0.0};
    render::Window sliceWindow;
    /// The slices' window from a preset: "auto" (the 1st to 99th percentile of the volume's
    /// intensities), "mr-brain" (what the 3D MR presets lie over: the lowest intensity to the
    /// 99.9th percentile), "full" (the whole range). Throws Error for another name.
    void setSliceWindowPreset(const std::string& name);
    /// How the views are laid out, and which is the large one (ViewLayout.h).
    ViewLayout layout = ViewLayout::Large;
    ViewId focus = ViewId::ThreeD;
    bool overlayOutline = false;
    float overlayOpacity = 0.4f;
    /// Bumped whatever the slices show changes (labels, clip), so the views know to redraw.
    int sliceVersion() const { return sliceVersion_; }

    // Opening data (OpenData.h): files and folders dropped on the window or chosen in the Data
    // panel. Never throws: what goes wrong is openError(), and the scene on screen stays.
    /// The series of the DICOM folder scanned last, with a thumbnail of each (empty when it
    /// could not be read).
    struct DicomListing {
        std::filesystem::path folder;
        std::vector<io::DicomSeries> series;
        std::vector<io::Image> thumbnails;
        /// The files the scan could not read, and where it stopped (io::DicomScan).
        std::vector<io::UnreadableDicomFile> unreadable;
        std::string stopped;
    };
    /// Open `paths` on the worker, each as classifyData says, together (a volume and its label
    /// map). The scene on screen stays until the new one is built. A DICOM folder is scanned
    /// and listed (dicomListing()); it opens at once when it holds one series, and that series
    /// is one volume.
    void open(const std::vector<std::filesystem::path>& paths);
    /// Open one file as `kind`, whatever its content (the Data panel's "open as" buttons).
    void openAs(const std::filesystem::path& path, DataKind kind);
    /// Open series `number` (DicomSeries::number) of the listed DICOM folder.
    void openSeries(int number);
    const DicomListing* dicomListing() const { return dicomListing_ ? &*dicomListing_ : nullptr; }
    /// Bumped whenever the listing changes.
    int dicomListingVersion() const { return dicomListingVersion_; }
    /// Why the last open failed ("PATH: problem"); empty after one that succeeded.
    const std::string& openError() const { return openError_; }
    /// Bumped by every open that ends, opened or failed: the Data panel shows itself.
    int openVersion() const { return openVersion_; }
    const std::vector<std::filesystem::path>& recentFiles() const { return recentFiles_; }
    /// The label maps of the scene: `labels` first, then those added.
    std::vector<std::filesystem::path> labelMapFiles() const;
    /// While held, the worker starts no work it has taken (tests of what the viewer shows while
    /// it loads); releasing lets it go on.
    void holdWorker(bool hold);
    bool workerHeld() const { return worker_.held(); }

    // Presets and screenshots.
    /// Load a preset (file or shipped name) on the worker; the scene is replaced when it is done.
    void loadPreset(const std::string& fileOrName);
    void savePreset(const std::filesystem::path& path) const;
    /// The 3D view at `viewSize` times `multiplier`, full quality, as PNG, and beside it
    /// (same name, .json) the scene as a preset plus the image facts. Returns the PNG's path.
    /// With `annotations`, they are burnt in (at `multiplier` times their size) and listed in
    /// the sidecar's "annotations".
    void saveScreenshot(const std::filesystem::path& path, glm::ivec2 viewSize, int multiplier,
                        const ViewAnnotations* annotations = nullptr) const;

    /// What a 3D frame of `size` pixels needs now, for a renderer on another thread;
    /// `interacting` halves the sampling rate so it follows the mouse.
    ViewFrameRequest frameRequest(glm::ivec2 size, bool interacting) const;
    /// Who renders pictures read back (screenshots, render3D) and uploads what a new scene, clip
    /// set or tag set needs before the session takes it (`upload`, throwing when the GPU refuses
    /// it): the viewer's render thread. Unset, the session does both on the context current in
    /// the call (tests without a window).
    void setRenderer(std::function<io::Image(const ViewFrameRequest&)> render,
                     std::function<void(const ViewFrameRequest&)> upload);
    /// The 3D view read back, rendered as frameRequest(size, interacting) asks.
    io::Image render3D(glm::ivec2 size, bool interacting) const;
    /// Bumped whenever a new scene (a preset) replaces the old one.
    int sceneVersion() const { return sceneVersion_; }
    /// Bumped whenever the 3D view would change.
    int version() const { return version_; }
    double lastFrameMs() const { return lastFrameMs_; }
    /// What the session's builds have computed (SceneBuilder::counts), for tests of re-use;
    /// after waitIdle().
    const scene::SceneBuilder::Counts& buildCounts() const { return builder_->counts(); }
    void setLastFrameMs(double ms) { lastFrameMs_ = ms; }

    // Movies (the Movie panel; the movie is the spec's, saved in presets).
    const scene::MovieSpec& movie() const { return spec_.movie; }
    /// The movie's length and motions. Throws Error naming the field (as scene::validateMovie
    /// does) for one it refuses; the movie stays as it was then.
    void setMovie(scene::MovieSpec movie);
    /// A keyframe of the camera and the clip transform as they are now, at `timeS` (default: a
    /// second after the last keyframe, or 0 for the first); one at the same time is replaced.
    void addKeyframe(std::optional<double> timeS = std::nullopt);
    void removeKeyframe(std::size_t index);
    /// Show the movie's frame nearest `timeS`: its camera and clip transform (the scrub
    /// slider), from the view as it was before the preview began (the movie's start), which
    /// later previews and the movie keep while the views show the preview's camera and clip
    /// transform (other changes, a transfer function, a build, leave it). The swept plane and the
    /// tags' opacity show in the movie only.
    void showMovieFrame(double timeS);
    /// What a movie of the scene shown at `size` renders from: the spec with its movie (the
    /// camera as it is now) and the scene laid out as scene::movieBuildSpec says, without a
    /// build. Throws Error while the worker builds, or for a movie the spec refuses.
    std::pair<scene::SceneSpec, std::shared_ptr<const scene::Scene>>
    movieScene(glm::ivec2 size) const;
    /// The spec the movie starts from: currentSpec(), with the camera and clip transform of
    /// before the preview while the view still shows a preview's frame.
    scene::SceneSpec movieBaseSpec() const;

    // Undo and redo. A step is the scene as it stood at one commitStep(): the spec (clip
    /// objects, tags, transfer function, camera, the data files), whether clipping is on and
    /// the windows of the volume and the slices.
    /// Record the state as a step when it differs from the one recorded last. The viewer calls
    /// it whenever nothing is being dragged or typed, so that a drag is one step; a new step
    /// drops what could have been redone.
    void commitStep();
    /// Back to the step before (after committing what changed since the last one); false when
    /// there is none. What needs building (clip geometry, tags, other data) is built on the
    /// worker, the spec is that step's at once.
    bool undo();
    /// Forward to the step undo() left; false when there is none.
    bool redo();
    /// Forget every step (the scene on screen becomes the first): after a placeholder scene.
    void clearHistory();
    std::size_t undoSteps() const { return history_.undoSteps(); }
    std::size_t redoSteps() const { return history_.redoSteps(); }
    /// How many steps back undo() goes at most; older ones are forgotten.
    static constexpr std::size_t kUndoDepth = 200;

    // The worker.
    /// Apply the work the worker has finished (main thread); true when something changed.
    bool poll();
    bool busy() const { return worker_.busy(); }
    std::string busyLabel() const { return worker_.label(); }
    double busySeconds() const;
    /// How far the running build is (0..1) and its stage, as the scene builder reports them;
    /// a negative fraction when it reports none.
    double busyFraction() const;
    std::string busyStage() const;
    /// Block until the worker is idle (scripts, shutdown), applying what it finishes.
    void waitIdle();
    /// The last worker error, empty if none; the scene stays as it was.
    const std::string& lastError() const { return lastError_; }

private:
    using Apply = BuildWorker::Apply;
    using Work = BuildWorker::Work;
    /// Queue `work` for the scene shown (BuildWorker::submit).
    void submit(const std::string& kind, Work work);
    bool clipBuildActive() const;
    /// Classify `paths` (unless `given` says what they are), scan a DICOM folder, and build the
    /// scene of the result on the worker.
    void submitOpen(std::vector<std::filesystem::path> paths, std::vector<DataFile> given);
    /// Build on the worker: the builder's build of `spec`, in a form a Work's run returns
    /// from; with its warnings told (a new scene's, not a part's, which would repeat those of
    /// the scene shown). A new scene (a preset, opened data, undo across data) builds on a copy
    /// of builder_, which the session takes with the scene: a scene that is not shown (the GPU
    /// refuses it, or a newer one supersedes it) leaves the builder holding the scene shown.
    static std::shared_ptr<scene::Scene> build(scene::SceneBuilder& builder,
                                               const scene::SceneSpec& spec,
                                               const scene::SceneInputs& inputs,
                                               const scene::Progress& progress, bool tellWarnings);
    /// The inputs of a build of one part: the window shown, which tags lie over.
    scene::SceneInputs partInputs() const;
    /// Clip geometry, or tags: the spec as it is with the other part as last built, so that a
    /// request of one part that fails does not fail the other's build.
    void rebuildClips();
    void rebuildTags();
    /// The overlays' data, as spec_.overlays asks, with the clip geometry and tags as built.
    void rebuildOverlays();
    /// spec_.overlays' look laid over the scene's overlays, when they are built from the same
    /// data (overlaySourcesMatch): no build.
    void applyOverlayLook();
    /// `keepView`: the same volume with more data: the camera and crosshair stay. `upload`: the
    /// GPU takes the scene first (throws, leaving the old one, when it does not).
    void applyScene(scene::SceneSpec spec, scene::Scene scene, bool keepView = false,
                    bool upload = true);
    void uploadNow(const ViewFrameRequest& request) const;
    void updateTransferFunction();
    void applyClipTransform();
    /// The centre the clip transform turns about for these objects: the middle of their shapes'
    /// boxes and of the built meshes of the others; nullopt when there is none, or when an
    /// object that is not a shape is not built as it is given.
    std::optional<glm::dvec3> clipPivot(const std::vector<scene::ClipObjectSpec>& objects) const;
    /// The clip translation that keeps `clip`'s transform where it is when its objects become
    /// `objects` (and so their centre moves).
    glm::dvec3 translationKeeping(const scene::ClipSpec& clip,
                                  const std::vector<scene::ClipObjectSpec>& objects) const;
    /// The world boxes of the built clip objects' meshes, for clipPivot (per clip version).
    mutable std::vector<std::pair<glm::dvec3, glm::dvec3>> meshBounds_;
    mutable std::pair<std::uint64_t, std::uint64_t> meshBoundsVersion_{~std::uint64_t(0), 0};
    void labelsFromSpec();
    void specFromLabels();
    void changed() { ++version_; }
    /// What undo() restores (commitStep's steps).
    struct UndoState {
        scene::SceneSpec spec;
        std::vector<scene::TagStyleSpec> givenTagStyles;
        render::OrbitCamera camera;
        render::OrbitCamera home; // where R goes
        bool clipEnabled = true;
        render::Window window;
        render::Window sliceWindow;
        bool operator==(const UndoState& other) const;
    };
    UndoState undoState() const;
    /// Make `state` the session's: the parts that differ, rebuilt where they need a build.
    using History = UndoHistory<UndoState>;
    void restore(const UndoState& state, History::Direction direction);
    /// undo() and redo(): the step of that direction becomes the session's.
    bool moveStep(History::Direction direction);
    /// A step's scene that is being built (other data) will not be shown: it failed, or a new
    /// scene (a preset, opened data) was asked for meanwhile. The step goes back onto its stack
    /// and undo goes on from the scene shown.
    void abandonRestoring();
    /// After a build failed and its rollback put the spec back: the step it was asked in is
    /// the state now, not one to undo to.
    void afterRollback();
    io::Image renderImage(const ViewFrameRequest& request) const;

    scene::SceneSpec spec_;
    /// Used on the worker only (one build at a time), and by tests after waitIdle().
    std::shared_ptr<scene::SceneBuilder> builder_;
    /// The tag styles of the preset and the flags, without the label panel's: specFromLabels
    /// lays the panel's choices over them.
    std::vector<scene::TagStyleSpec> givenTagStyles_;
    std::shared_ptr<scene::Scene> scene_;
    /// Versions of what a renderer uploads, from one counter: a part is uploaded again when its
    /// version changes (ViewFrameRequest).
    struct RenderVersions {
        std::uint64_t last = 0;
        std::uint64_t scene = 0, tf = 0, clips = 0, tags = 0, overlays = 0;
    };
    RenderVersions renderVersions_;
    /// The scene's parts of a request (scene, transfer function, clips, tags) and their versions.
    static void setSceneParts(ViewFrameRequest& request,
                              const std::shared_ptr<const scene::Scene>& scene,
                              const RenderVersions& versions);
    std::function<io::Image(const ViewFrameRequest&)> render_;
    std::function<void(const ViewFrameRequest&)> upload_;
    mutable std::unique_ptr<FrameRenderer> ownRenderer_;
    render::OrbitCamera camera_;
    /// The view before the movie preview, and the camera and clip transform its last frame set:
    /// while they are still the session's, the movie starts from the base.
    struct MoviePreview {
        scene::SceneSpec base;
        render::OrbitCamera camera;
        glm::dvec3 translateMm{0.0};
        glm::dvec3 rotateDeg{0.0};
        double scale = 1.0;
    };
    std::optional<MoviePreview> preview_;
    /// Whether the views show the preview's frame still (nothing moved the camera or the clip
    /// transform since).
    bool previewShown() const;
    render::OrbitCamera home_;
    bool clipEnabled_ = true;
    std::vector<LabelState> labels_;
    int version_ = 0;
    int sliceVersion_ = 0;
    int sceneVersion_ = 0;
    mutable double lastFrameMs_ = 0.0;

    // The spec the scene's clip objects and tags were last built from, restored when a build
    // from a newer one fails.
    scene::ClipSpec builtClip_;
    scene::TagSpec builtTags_;
    std::vector<scene::TagStyleSpec> builtGivenTagStyles_;
    std::vector<scene::OverlaySpec> builtOverlays_;
    std::string lastError_;

    History history_{kUndoDepth};
    /// The volume of each label of the scene's label map, counted once per scene.
    std::map<std::uint16_t, double> labelMillilitres_;

    std::optional<DicomListing> dicomListing_;
    int dicomListingVersion_ = 0;
    std::string openError_;
    int openVersion_ = 0;
    std::vector<std::filesystem::path> recentFiles_ = readRecentFiles();
    /// Last, so that it is gone (its running build ended) before the rest of the session.
    BuildWorker worker_;
};

} // namespace volclip::app
