#include "ViewerSession.h"
#include "SliceView.h"
#include "JsonFile.h"

#include "volclip/gl/Context.h"
#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/Overlays.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Shape.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

namespace volclip::app {

namespace {

double mmPerPixel(const render::OrbitCamera& camera, int viewHeightPixels)
{
    const double halfAngle = glm::radians(0.5 * camera.effectiveViewAngleDeg());
    return 2.0 * camera.distanceMm * std::tan(halfAngle) / std::max(viewHeightPixels, 1);
}

/// The picture plane's right and up directions, world mm.
void viewAxes(const render::OrbitCamera& camera, glm::dvec3& right, glm::dvec3& up)
{
    const glm::dvec3 forward = glm::normalize(camera.target - camera.eyeWorld());
    up = camera.upWorld();
    right = glm::normalize(glm::cross(forward, up));
}

} // namespace

ViewerSession::ViewerSession(scene::SceneSpec spec, scene::Scene scene,
                             std::shared_ptr<scene::SceneBuilder> builder)
    : builder_(builder ? std::move(builder) : std::make_shared<scene::SceneBuilder>())
{
    // Nothing to keep on screen yet: the first frame shows whether the GPU takes it.
    applyScene(std::move(spec), std::move(scene), false, false);
}

ViewerSession::~ViewerSession() = default;

void ViewerSession::applyScene(scene::SceneSpec spec, scene::Scene scene, bool keepView,
                               bool upload)
{
    auto next = std::make_shared<scene::Scene>(std::move(scene));
    RenderVersions versions = renderVersions_;
    versions.scene = ++renderVersions_.last;
    versions.tf = ++renderVersions_.last;
    versions.clips = ++renderVersions_.last;
    versions.tags = ++renderVersions_.last;
    versions.overlays = ++renderVersions_.last;
    if (upload) {
        // Everything that can fail first: a scene the GPU refuses leaves the old one as it was.
        ViewFrameRequest request = frameRequest({1, 1}, false);
        setSceneParts(request, next, versions);
        uploadNow(request);
    }
    versions.last = renderVersions_.last;
    renderVersions_ = versions;
    spec_ = std::move(spec);
    givenTagStyles_ = spec_.tags.styles;
    scene_ = std::move(next);
    builtClip_ = spec_.clip;
    builtTags_ = spec_.tags;
    builtGivenTagStyles_ = givenTagStyles_;
    builtOverlays_ = spec_.overlays;
    if (!keepView) {
        camera_ = scene_->camera;
        home_ = scene_->camera;
        crosshairWorld = spec_.viewer.crosshairMm.value_or(scene_->volume->grid.centreWorld());
        sliceWindow = spec_.viewer.sliceWindow && spec_.viewer.sliceLevel
                          ? render::Window::fromWidthLevel(*spec_.viewer.sliceWindow,
                                                           *spec_.viewer.sliceLevel)
                          : scene_->window;
    }
    if (!spec_.viewer.layout.empty()) layout = parseViewLayout(spec_.viewer.layout);
    if (!spec_.viewer.focus.empty()) focus = parseViewName(spec_.viewer.focus);
    // What the session keeps of them is in its members (currentSpec).
    spec_.viewer = {};
    labelMillilitres_.clear();
    if (scene_->labelMap)
        for (const io::LabelVolume& volume : io::labelVolumes(*scene_->labelMap))
            labelMillilitres_[volume.id] = volume.millilitres;
    labelsFromSpec();
    // Requests about the old scene are moot.
    worker_.dropWaiting();
    ++sceneVersion_;
    ++sliceVersion_;
    changed();
}

scene::SceneSpec ViewerSession::currentSpec() const
{
    scene::SceneSpec spec = spec_;
    scene::CameraSpec& camera = spec.camera;
    // Dragging turns the azimuth without bound: saved in (-180, 180].
    camera.azimuthDeg = 180.0 - std::fmod(180.0 - camera_.azimuthDeg, 360.0);
    if (camera.azimuthDeg <= -180.0) camera.azimuthDeg += 360.0;
    if (camera.azimuthDeg > 180.0) camera.azimuthDeg -= 360.0;
    camera.elevationDeg = camera_.elevationDeg;
    // A frame set the zoom and target (the spec holds them): zoomed or panned since, the camera
    // is the one shown, no longer the frame's.
    if (camera.frame && (camera_.zoom != spec_.camera.zoom ||
                         camera_.target != spec_.camera.targetMm.value_or(camera_.target)))
        camera.frame.reset();
    camera.zoom = camera_.zoom;
    // A panned camera orbits another point.
    if (glm::length(camera_.target - scene_->volume->grid.centreWorld()) > 1e-6)
        camera.targetMm = camera_.target;
    else
        camera.targetMm.reset();
    // The slices as they are shown.
    spec.viewer.sliceWindow = sliceWindow.high - sliceWindow.low;
    spec.viewer.sliceLevel = 0.5 * (sliceWindow.high + sliceWindow.low);
    spec.viewer.crosshairMm = crosshairWorld;
    spec.viewer.layout = viewLayoutNames()[std::size_t(layout)];
    spec.viewer.focus = viewNames()[std::size_t(focus)];
    // Clipping switched off: the scene shown has no clip objects.
    if (!clipEnabled_) {
        spec.clip.objects.clear();
        spec.clip.planes.clear();
    }
    return spec;
}

// Camera -------------------------------------------------------------------------------------

void ViewerSession::orbit(glm::dvec2 deltaPixels)
{
    // Half a degree per pixel, as a trackball camera feels in VTK and Slicer.
    camera_.azimuthDeg -= 0.5 * deltaPixels.x;
    camera_.elevationDeg = glm::clamp(camera_.elevationDeg + 0.5 * deltaPixels.y, -90.0, 90.0);
    changed();
}

void ViewerSession::pan(glm::dvec2 deltaPixels, int viewHeightPixels)
{
    glm::dvec3 right, up;
    viewAxes(camera_, right, up);
    const double mm = mmPerPixel(camera_, viewHeightPixels);
    // The picture follows the cursor, so the camera moves the other way.
    camera_.target -= mm * (deltaPixels.x * right - deltaPixels.y * up);
    changed();
}

void ViewerSession::zoomBy(double factor)
{
    camera_.zoom = glm::clamp(camera_.zoom * factor, 0.1, 20.0);
    changed();
}

void ViewerSession::showStandardView(StandardView view)
{
    scene::CameraSpec side;
    scene::applyStandardView(side, view);
    camera_.target = home_.target;
    camera_.azimuthDeg = side.azimuthDeg;
    camera_.elevationDeg = side.elevationDeg;
    changed();
}

void ViewerSession::resetCamera()
{
    camera_ = home_;
    changed();
}

// Movies -------------------------------------------------------------------------------------

void ViewerSession::setMovie(scene::MovieSpec movie)
{
    try {
        scene::validateMovie(movie, spec_.tags.enabled);
    } catch (const scene::SpecError& e) {
        throw Error(e.field() + ": " + e.problem());
    }
    spec_.movie = std::move(movie);
}

void ViewerSession::addKeyframe(std::optional<double> timeS)
{
    scene::MovieSpec movie = spec_.movie;
    std::vector<scene::KeyframeSpec>& keys = movie.keyframes;
    const scene::SceneSpec now = currentSpec();
    scene::KeyframeSpec key;
    key.timeS = timeS.value_or(keys.empty() ? 0.0 : keys.back().timeS + 1.0);
    key.azimuthDeg = now.camera.azimuthDeg;
    key.elevationDeg = now.camera.elevationDeg;
    key.zoom = now.camera.zoom;
    if (now.camera.targetMm) key.targetMm = now.camera.targetMm;
    if (!spec_.clip.objects.empty()) {
        key.translateMm = spec_.clip.translateMm;
        key.rotateDeg = spec_.clip.rotateDeg;
        key.scale = spec_.clip.scale;
    }
    const auto at = std::find_if(keys.begin(), keys.end(), [&](const scene::KeyframeSpec& k) {
        return k.timeS >= key.timeS;
    });
    if (at != keys.end() && at->timeS == key.timeS)
        *at = key;
    else
        keys.insert(at, key);
    setMovie(std::move(movie));
}

void ViewerSession::removeKeyframe(std::size_t index)
{
    if (index >= spec_.movie.keyframes.size())
        throw Error("keyframe " + std::to_string(index + 1) + ": there are " +
                    std::to_string(spec_.movie.keyframes.size()));
    spec_.movie.keyframes.erase(spec_.movie.keyframes.begin() + std::ptrdiff_t(index));
}

bool ViewerSession::previewShown() const
{
    if (!preview_) return false;
    const render::OrbitCamera& shown = preview_->camera;
    return camera_.azimuthDeg == shown.azimuthDeg && camera_.elevationDeg == shown.elevationDeg &&
           camera_.zoom == shown.zoom && camera_.target == shown.target &&
           spec_.clip.translateMm == preview_->translateMm &&
           spec_.clip.rotateDeg == preview_->rotateDeg && spec_.clip.scale == preview_->scale;
}

scene::SceneSpec ViewerSession::movieBaseSpec() const
{
    scene::SceneSpec spec = currentSpec();
    if (previewShown()) {
        const scene::SceneSpec& base = preview_->base;
        spec.camera = base.camera;
        spec.clip.translateMm = base.clip.translateMm;
        spec.clip.rotateDeg = base.clip.rotateDeg;
        spec.clip.scale = base.clip.scale;
    }
    return spec;
}

void ViewerSession::showMovieFrame(double timeS)
{
    const scene::SceneSpec spec = movieBaseSpec();
    const int frames = scene::movieFrameCount(spec.movie);
    const int k = std::clamp(int(std::lround(timeS * spec.movie.fps)), 0, frames - 1);
    const scene::MovieFrame frame = scene::movieFrame(spec, k);
    const render::OrbitCamera camera = scene::cameraFor(frame.camera, scene_->volume->grid);
    camera_.azimuthDeg = camera.azimuthDeg;
    camera_.elevationDeg = camera.elevationDeg;
    camera_.zoom = camera.zoom;
    camera_.target = camera.target;
    changed();
    if (!spec_.clip.objects.empty()) {
        spec_.clip.translateMm = frame.clip.translateMm;
        spec_.clip.rotateDeg = frame.clip.rotateDeg;
        spec_.clip.scale = frame.clip.scale;
        applyClipTransform();
    }
    preview_ =
        MoviePreview{spec, camera_, spec_.clip.translateMm, spec_.clip.rotateDeg, spec_.clip.scale};
}

std::pair<scene::SceneSpec, std::shared_ptr<const scene::Scene>>
ViewerSession::movieScene(glm::ivec2 size) const
{
    if (busy()) throw Error("the scene is being built: export the movie when it is done");
    scene::SceneSpec spec = movieBaseSpec();
    spec.render.size = size;
    try {
        scene::validateMovie(spec.movie, spec.tags.enabled);
    } catch (const scene::SpecError& e) {
        throw Error(e.field() + ": " + e.problem());
    }
    const scene::SceneSpec buildSpec = scene::movieBuildSpec(spec);
    auto built = std::make_shared<scene::Scene>(*scene_);
    // Clipping switched off: the movie has no clip objects either (currentSpec's).
    if (!clipEnabled_) built->clips.objects.clear();
    built->camera = scene::cameraFor(buildSpec.camera, built->volume->grid);
    scene::applyClipAppearance(buildSpec.clip.look(), built->clips);
    built->settings.size = size;
    built->settings.opacityInAlpha = false;
    built->spec = buildSpec;
    return {spec, built};
}

// Transfer function ----------------------------------------------------------------------------

void ViewerSession::updateTransferFunction()
{
    scene_->tf = spec_.tf.resolve(scene_->window);
    scene_->settings.shading = spec_.render.shading.value_or(scene_->tf.shading);
    renderVersions_.tf = ++renderVersions_.last;
    changed();
}

void ViewerSession::setTfPreset(render::TfPreset preset)
{
    spec_.tf.preset = preset;
    spec_.tf.points.reset();
    updateTransferFunction();
}

void ViewerSession::setTfPreset(const std::string& name)
{
    setTfPreset(scene::parseNamed<render::TfPreset>(name, "tf"));
}

namespace {

/// Throw Error unless every component of `value` is a finite number (a typed "nan" or "inf").
void requireFinite(std::initializer_list<double> values, const std::string& what)
{
    for (double value : values)
        if (!std::isfinite(value)) throw Error(what + ": expected finite numbers");
}

} // namespace

void ViewerSession::setWindow(double width, double level)
{
    requireFinite({width, level}, "window");
    width = std::max(width, 1e-6);
    spec_.tf.window = width;
    spec_.tf.level = level;
    spec_.tf.points.reset();
    scene_->window = render::Window::fromWidthLevel(width, level);
    updateTransferFunction();
    // Tags whose transfer function is a preset lie over the scene's window too.
    if (tagsOn()) rebuildTags();
}

void ViewerSession::setTfPoints(std::vector<render::TfPoint> points)
{
    std::sort(points.begin(), points.end(),
              [](const render::TfPoint& a, const render::TfPoint& b) { return a.value < b.value; });
    render::TransferFunction tf = scene_->tf;
    tf.points = std::move(points);
    tf.mode = render::RenderMode::Composite;
    spec_.tf.points = tf;
    spec_.tf.window.reset();
    spec_.tf.level.reset();
    updateTransferFunction();
}

// Clipping ---------------------------------------------------------------------------------------

void ViewerSession::setClipEnabled(bool enabled)
{
    clipEnabled_ = enabled;
    changed();
}

void ViewerSession::setTechnique(const std::string& name)
{
    setTechnique(scene::parseNamed<render::ClipTechnique>(name, "technique"));
}

void ViewerSession::setTechnique(render::ClipTechnique technique)
{
    spec_.clip.technique = technique;
    for (scene::ClipObjectSpec& object : spec_.clip.objects) object.technique.reset();
    // Between depth techniques the meshes stay: no rebuild.
    // (Not while a build runs: it would bring the technique it was asked for.)
    bool meshes = render::isDepthTechnique(technique) && !clipBuildActive();
    for (const render::ClipObject& object : scene_->clips.objects) meshes = meshes && object.mesh;
    if (meshes) {
        builtClip_.technique = technique;
        builtClip_.objects = spec_.clip.objects;
        for (render::ClipObject& object : scene_->clips.objects) object.technique = technique;
        renderVersions_.clips = ++renderVersions_.last;
        changed();
    } else {
        rebuildClips();
    }
}

void ViewerSession::setMode(const std::string& name)
{
    setMode(scene::parseNamed<render::ClipMode>(name, "mode"));
}

void ViewerSession::setMode(render::ClipMode mode)
{
    spec_.clip.mode = mode;
    scene_->clips.mode = mode;
    changed();
}

void ViewerSession::setClipSurface(bool shading, bool overlay)
{
    scene::ClipSpec& clip = spec_.clip;
    const bool shadingChanged = clip.surfaceShading != shading;
    clip.surfaceShading = shading;
    if (overlay != (clip.overlay != scene::OverlayStyle::Off))
        clip.overlay = overlay ? scene::OverlayStyle::Translucent : scene::OverlayStyle::Off;
    render::ClipSet& clips = scene_->clips;
    clips.surfaceShadingVoxels = shading ? 3.0f : 0.0f;
    clips.overlayOpacity = overlay ? clip.overlayOpacity : 0.0f;
    clips.overlayWireframe = clip.overlay == scene::OverlayStyle::Wireframe;
    // Shading needs the normal fields of binary clip volumes: a re-upload; the overlay applies
    // at every frame.
    if (shadingChanged) renderVersions_.clips = ++renderVersions_.last;
    changed();
}

void ViewerSession::applyClipTransform()
{
    const glm::dmat4 worldFromObject = scene::clipTransform(spec_.clip, scene_->clips);
    for (render::ClipObject& object : scene_->clips.objects)
        object.worldFromObject = worldFromObject;
    // The slices' pictures stay: the clip objects' cross-sections are drawn over them anew at
    // every frame.
    changed();
}

void ViewerSession::setClipTranslate(const glm::dvec3& mm)
{
    requireFinite({mm.x, mm.y, mm.z}, "clip translation");
    spec_.clip.translateMm = mm;
    applyClipTransform();
}

void ViewerSession::setClipRotate(const glm::dvec3& degrees)
{
    requireFinite({degrees.x, degrees.y, degrees.z}, "clip rotation");
    spec_.clip.rotateDeg = degrees;
    applyClipTransform();
}

void ViewerSession::setClipScale(double scale)
{
    // A scale beyond a thousand either way cannot be meant (1e30 made the head vanish); NaN fails
    // both comparisons.
    if (!(scale >= 1e-3 && scale <= 1e3)) {
        char text[32];
        std::snprintf(text, sizeof text, "%g", scale);
        throw Error(std::string("clip scale ") + text + ": expected 0.001 to 1000");
    }
    spec_.clip.scale = scale;
    applyClipTransform();
}

void ViewerSession::dragClip(glm::dvec2 deltaPixels, int viewHeightPixels)
{
    glm::dvec3 right, up;
    viewAxes(camera_, right, up);
    const double mm = mmPerPixel(camera_, viewHeightPixels);
    setClipTranslate(clipTranslate() + mm * (deltaPixels.x * right - deltaPixels.y * up));
}

namespace {

bool allFinite(const glm::dvec3& v)
{
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}

/// The world box of a shape as its mesh spans it (a cylinder capped at its half length).
void growByShape(const segmentation::Shape& shape, glm::dvec3& lo, glm::dvec3& hi)
{
    using Kind = segmentation::Shape::Kind;
    glm::dvec3 low = shape.boxMin, high = shape.boxMax;
    if (shape.kind != Kind::Box) {
        glm::dvec3 extent(shape.radiusMm);
        if (shape.kind == Kind::Cylinder) extent[shape.axis] = shape.halfLengthMm;
        low = shape.centre - extent;
        high = shape.centre + extent;
    }
    lo = glm::min(lo, low);
    hi = glm::max(hi, high);
}

} // namespace

std::optional<glm::dvec3>
ViewerSession::clipPivot(const std::vector<scene::ClipObjectSpec>& objects) const
{
    const std::pair<std::uint64_t, std::uint64_t> version{renderVersions_.scene,
                                                          renderVersions_.clips};
    if (meshBoundsVersion_ != version) {
        meshBounds_.clear();
        for (const render::ClipObject& object : scene_->clips.objects) {
            glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-lo);
            if (object.mesh)
                for (const glm::vec3& p : object.mesh->positions) {
                    lo = glm::min(lo, glm::dvec3(p));
                    hi = glm::max(hi, glm::dvec3(p));
                }
            meshBounds_.emplace_back(lo, hi);
        }
        meshBoundsVersion_ = version;
    }
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi(-std::numeric_limits<double>::infinity());
    const std::vector<scene::ClipObjectSpec>& built = builtClip_.objects;
    for (std::size_t i = 0; i < objects.size(); ++i) {
        if (objects[i].source == scene::ClipSource::Shape) {
            growByShape(objects[i].shape, lo, hi);
            continue;
        }
        // Labels and meshes: their built surface, when it is built from this very object.
        if (i >= built.size() || !(built[i] == objects[i]) || i >= meshBounds_.size())
            return std::nullopt;
        lo = glm::min(lo, meshBounds_[i].first);
        hi = glm::max(hi, meshBounds_[i].second);
    }
    if (!(lo.x <= hi.x)) return std::nullopt;
    return 0.5 * (lo + hi);
}

glm::dvec3
ViewerSession::translationKeeping(const scene::ClipSpec& clip,
                                  const std::vector<scene::ClipObjectSpec>& objects) const
{
    const std::optional<glm::dvec3> before = clipPivot(clip.objects);
    const std::optional<glm::dvec3> after = clipPivot(objects);
    if (!before || !after) return clip.translateMm;
    // The same linear part about either centre: only the image of the origin differs.
    const glm::dmat4 was =
        render::transformAboutCentre(*before, clip.translateMm, clip.rotateDeg, clip.scale);
    const glm::dmat4 now =
        render::transformAboutCentre(*after, clip.translateMm, clip.rotateDeg, clip.scale);
    return clip.translateMm + glm::dvec3(was[3]) - glm::dvec3(now[3]);
}

glm::dmat4 ViewerSession::clipWorldFromObject() const
{
    const std::optional<glm::dvec3> pivot = clipPivot(spec_.clip.objects);
    const scene::ClipSpec& clip = spec_.clip;
    // While objects are being built, the transform as the built ones have it.
    return pivot
               ? render::transformAboutCentre(*pivot, clip.translateMm, clip.rotateDeg, clip.scale)
               : scene::clipTransform(spec_.clip, scene_->clips);
}

void ViewerSession::setClipShape(std::size_t index, const segmentation::Shape& shape)
{
    if (index >= spec_.clip.objects.size() ||
        spec_.clip.objects[index].source != scene::ClipSource::Shape)
        throw Error("clip object " + std::to_string(index + 1) + ": not a shape");
    using Kind = segmentation::Shape::Kind;
    const bool finite = allFinite(shape.boxMin) && allFinite(shape.boxMax) &&
                        allFinite(shape.centre) && std::isfinite(shape.radiusMm);
    const bool extent = shape.kind == Kind::Box
                            ? glm::all(glm::lessThan(shape.boxMin, shape.boxMax))
                            : shape.radiusMm > 0.0;
    if (!finite || !extent)
        throw Error("clip object " + std::to_string(index + 1) + ": shape " + shape.text() +
                    " has no extent");
    std::vector<scene::ClipObjectSpec> objects = spec_.clip.objects;
    objects[index].shape = shape;
    spec_.clip.translateMm = translationKeeping(spec_.clip, objects);
    spec_.clip.objects = std::move(objects);
    rebuildClips();
}

void ViewerSession::setClipPlane(std::size_t index, const render::ClipPlane& plane)
{
    if (index >= spec_.clip.planes.size())
        throw Error("clip plane " + std::to_string(index + 1) + ": no such plane");
    if (!allFinite(plane.pointWorld) || !allFinite(plane.normalWorld) ||
        glm::length(plane.normalWorld) == 0.0)
        throw Error("clip plane " + std::to_string(index + 1) + ": not a plane");
    spec_.clip.planes[index] = plane;
    if (scene_->clips.planes.size() == spec_.clip.planes.size()) {
        scene_->clips.planes = spec_.clip.planes; // a uniform of the ray caster: no upload
    } else {
        scene::applyClipAppearance(spec_.clip, scene_->clips);
        renderVersions_.clips = ++renderVersions_.last;
    }
    changed();
}

void ViewerSession::setClipObjects(std::vector<scene::ClipObjectSpec> objects)
{
    if (int(objects.size()) > render::kMaxClipObjects)
        throw Error("at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    // Checked here, so that a bad entry is refused before it reaches the spec.
    for (const scene::ClipObjectSpec& object : objects) {
        switch (object.source) {
        case scene::ClipSource::Labels:
            if (spec_.labels.empty()) throw Error("no label map: give --labels");
            if (object.labels.empty()) throw Error("clip labels: none given");
            break;
        case scene::ClipSource::Mesh:
            if (!std::filesystem::is_regular_file(object.mesh))
                throw Error(object.mesh.string() + ": no such mesh file");
            break;
        case scene::ClipSource::Shape: break;
        }
    }
    spec_.clip.objects = std::move(objects);
    rebuildClips();
}

void ViewerSession::addBoxAroundLabels(const std::vector<std::uint16_t>& ids, double marginMm)
{
    if (!scene_->labelMap) throw Error("no label map: give --labels");
    if (ids.empty()) throw Error("box around labels: no label chosen");
    if (!(marginMm >= 0.0 && marginMm <= 1000.0))
        throw Error("box around labels: a margin of 0 to 1000 mm");
    const io::LabelMap& labels = *scene_->labelMap;
    std::vector<bool> wanted(65536, false);
    for (std::uint16_t id : ids) wanted[id] = true;
    glm::ivec3 low(std::numeric_limits<int>::max()), high(std::numeric_limits<int>::min());
    const glm::ivec3 dims = labels.grid.dims;
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i)
                if (wanted[labels.labels[labels.grid.index(i, j, k)]]) {
                    low = glm::min(low, glm::ivec3(i, j, k));
                    high = glm::max(high, glm::ivec3(i, j, k));
                }
    if (low.x > high.x) throw Error("box around labels: none of them is in the label map");
    // The world box of the voxels' cubes (an oblique grid's too), grown by the margin.
    io::Grid box = labels.grid;
    box.dims = high - low + 1;
    box.worldFromVoxel =
        labels.grid.worldFromVoxel * glm::translate(glm::dmat4(1.0), glm::dvec3(low));
    segmentation::Shape shape;
    shape.kind = segmentation::Shape::Kind::Box;
    box.worldBox(shape.boxMin, shape.boxMax);
    shape.boxMin -= marginMm;
    shape.boxMax += marginMm;
    std::vector<scene::ClipObjectSpec> objects = spec_.clip.objects;
    objects.push_back(scene::ClipObjectSpec::ofShape(shape));
    setClipObjects(std::move(objects));
}

bool ViewerSession::labelClips(std::uint16_t id) const
{
    for (const scene::ClipObjectSpec& object : spec_.clip.objects)
        if (object.source == scene::ClipSource::Labels &&
            std::binary_search(object.labels.begin(), object.labels.end(), id))
            return true;
    return false;
}

void ViewerSession::setLabelClips(std::uint16_t id, bool clips)
{
    if (spec_.labels.empty()) throw Error("no label map: give --labels");
    if (clips == labelClips(id)) return;
    std::vector<scene::ClipObjectSpec> objects = spec_.clip.objects;
    const auto isLabels = [](const scene::ClipObjectSpec& o) {
        return o.source == scene::ClipSource::Labels;
    };
    if (clips) {
        auto labelObject = std::find_if(objects.begin(), objects.end(), isLabels);
        if (labelObject == objects.end()) {
            objects.push_back(scene::ClipObjectSpec::ofLabels({id}));
        } else {
            labelObject->labels.push_back(id);
            std::sort(labelObject->labels.begin(), labelObject->labels.end());
        }
    } else {
        // Out of every label object that holds it; an object left without labels goes.
        for (auto object = objects.begin(); object != objects.end();) {
            if (!isLabels(*object)) {
                ++object;
                continue;
            }
            std::erase(object->labels, id);
            object = object->labels.empty() ? objects.erase(object) : object + 1;
        }
    }
    setClipObjects(std::move(objects));
}

bool ViewerSession::clipBuildActive() const
{
    return worker_.active("clip");
}

std::shared_ptr<scene::Scene> ViewerSession::build(scene::SceneBuilder& builder,
                                                   const scene::SceneSpec& spec,
                                                   const scene::SceneInputs& inputs,
                                                   const scene::Progress& progress,
                                                   bool tellWarnings)
{
    auto built = std::make_shared<scene::Scene>(builder.build(spec, inputs, progress));
    if (tellWarnings)
        for (const std::string& warning : built->warnings) warn(warning);
    return built;
}

scene::SceneInputs ViewerSession::partInputs() const
{
    scene::SceneInputs inputs;
    inputs.window = scene_->window;
    return inputs;
}

void ViewerSession::rebuildClips()
{
    Work work;
    work.label = "building the clip objects";
    work.prepare = [this]() -> Work::Run {
        scene::SceneSpec spec = spec_;
        spec.tags = builtTags_;
        return [builder = builder_, spec,
                inputs = partInputs()](const scene::Progress& progress) -> Apply {
            std::shared_ptr<scene::Scene> built = build(*builder, spec, inputs, progress, false);
            return [clip = spec.clip, built](ViewerSession& session) {
                // Asked for other geometry meanwhile (a fast technique switch): build that.
                if (clip.geometry() != session.spec_.clip.geometry()) {
                    session.rebuildClips();
                    return;
                }
                render::ClipSet& clips = built->clips;
                // The mode and the look as they are now, not as they were asked for.
                scene::applyClipAppearance(session.spec_.clip, clips);
                // The GPU takes it first, or the scene keeps its clip (the rollback).
                ViewFrameRequest request = session.frameRequest({1, 1}, false);
                request.clips = clips;
                request.clipVersion = ++session.renderVersions_.last;
                session.uploadNow(request);
                session.scene_->clips = std::move(clips);
                session.renderVersions_.clips = request.clipVersion;
                session.builtClip_ = clip;
                // The transform may have moved on while the objects were built.
                session.applyClipTransform();
            };
        };
    };
    work.rollback = [](ViewerSession& session) {
        // The geometry back as it was built; what applies without a build stays.
        const scene::ClipSpec& now = session.spec_.clip;
        scene::ClipSpec restored = now;
        restored.geometry() = session.builtClip_.geometry();
        // A handle's drag made up for a moved centre; back to the objects built, back to it.
        restored.translateMm = session.translationKeeping(now, restored.objects);
        session.spec_.clip = restored;
        // The look over the geometry the scene holds (an undo sets the spec's look without
        // laying it on the scene, which waits for the build), the objects where the restored
        // translation puts them; peel layers and shading reach the GPU with a new clip version.
        scene::applyClipAppearance(restored, session.scene_->clips);
        session.renderVersions_.clips = ++session.renderVersions_.last;
        session.changed();
        session.afterRollback();
    };
    submit("clip", std::move(work));
}

// Labels and tags --------------------------------------------------------------------------------

void ViewerSession::labelsFromSpec()
{
    labels_.clear();
    if (!scene_->labelMap) return;
    const std::vector<std::uint16_t> ids = scene_->labelMap->distinctLabels();
    const io::LabelTable* table = scene_->labelTable ? &*scene_->labelTable : nullptr;
    const std::vector<glm::u8vec4> colours = labelColours(table, ids);
    const scene::TagSpec& tags = spec_.tags;
    std::set<std::uint16_t> tagged;
    if (tagsOn()) {
        if (tags.labels.empty())
            tagged.insert(ids.begin(), ids.end());
        else
            tagged.insert(tags.labels.begin(), tags.labels.end());
    }
    const std::set<std::uint16_t> unclipped(tags.unclipped.begin(), tags.unclipped.end());
    std::map<std::uint16_t, std::size_t> indexOf;
    for (std::uint16_t id : ids) {
        LabelState state;
        state.id = id;
        state.name = "label " + std::to_string(id);
        if (table) {
            const auto entry = table->entries.find(id);
            if (entry != table->entries.end()) state.name = entry->second.name;
        }
        state.colour = glm::u8vec3(colours[id]);
        state.tagged = tagged.count(id) > 0;
        state.keptInCut = unclipped.count(id) > 0;
        const auto volume = labelMillilitres_.find(id);
        state.millilitres = volume == labelMillilitres_.end() ? 0.0 : volume->second;
        indexOf[id] = labels_.size();
        labels_.push_back(state);
    }
    for (const scene::TagStyleSpec& style : tags.styles) {
        for (std::uint16_t id : style.labels) {
            const auto at = indexOf.find(id);
            if (at == indexOf.end()) continue;
            LabelState& state = labels_[at->second];
            if (style.visible) state.shown = *style.visible;
            if (style.opacity) state.opacity = *style.opacity;
            if (style.clipped) state.keptInCut = !*style.clipped;
        }
    }
}

void ViewerSession::specFromLabels()
{
    std::vector<std::uint16_t> tagged, unclipped;
    for (const LabelState& label : labels_) {
        if (label.tagged) tagged.push_back(label.id);
        if (label.tagged && label.keptInCut) unclipped.push_back(label.id);
    }
    scene::TagSpec& tags = spec_.tags;
    tags.enabled = !tagged.empty();
    tags.labels = tagged.size() == labels_.size() ? scene::LabelIds{} : tagged;
    tags.unclipped = unclipped;
    // The panel's choices replace the preset's visibility and opacity of each label (later
    // styles override earlier ones); its transfer functions and colours stay. The preset's
    // styles keep only the labels still tagged (a style of an untagged label is an error to
    // the tag builder).
    const std::set<std::uint16_t> taggedSet(tagged.begin(), tagged.end());
    for (scene::TagStyleSpec& style : givenTagStyles_)
        std::erase_if(style.labels, [&](std::uint16_t id) { return !taggedSet.count(id); });
    std::erase_if(givenTagStyles_, [](const scene::TagStyleSpec& s) { return s.labels.empty(); });
    tags.styles = givenTagStyles_;
    for (const LabelState& label : labels_) {
        if (!label.tagged) continue;
        scene::TagStyleSpec style;
        style.labels = {label.id};
        style.visible = label.shown;
        style.opacity = label.opacity;
        style.clipped = !label.keptInCut;
        tags.styles.push_back(style);
    }
}

double ViewerSession::labelsMillilitres(const std::vector<std::uint16_t>& ids) const
{
    const std::set<std::uint16_t> wanted(ids.begin(), ids.end());
    double sum = 0.0;
    for (const LabelState& label : labels_)
        if (wanted.count(label.id)) sum += label.millilitres;
    return sum;
}

void ViewerSession::setLabel(const LabelState& changedLabel)
{
    auto at = std::find_if(labels_.begin(), labels_.end(),
                           [&](const LabelState& l) { return l.id == changedLabel.id; });
    if (at == labels_.end())
        throw Error("label " + std::to_string(changedLabel.id) + ": not in the label map");
    const LabelState before = *at;
    *at = changedLabel;
    if (before.tagged && !at->tagged) {
        // Untagged, a label looks as the base transfer function says.
        at->shown = true;
        at->opacity = 1.0f;
        at->keptInCut = false;
    } else if (!at->shown || at->keptInCut || at->opacity != 1.0f) {
        // Hiding a label in 3D, its own opacity or keeping it through a cut needs a tag.
        at->tagged = true;
    }
    ++sliceVersion_;
    if (before.tagged != at->tagged || before.shown != at->shown || before.opacity != at->opacity ||
        before.keptInCut != at->keptInCut) {
        specFromLabels();
        rebuildTags();
    }
}

void ViewerSession::setTagsOn(bool on)
{
    for (LabelState& label : labels_) {
        label.tagged = on;
        if (!on) {
            LabelState reset;
            reset.id = label.id;
            reset.name = label.name;
            reset.colour = label.colour;
            reset.millilitres = label.millilitres;
            label = reset;
        }
    }
    if (on && labels_.empty()) throw Error("no label map: give --labels");
    specFromLabels();
    rebuildTags();
}

void ViewerSession::rebuildTags()
{
    Work work;
    work.label = "tagging the labels";
    work.prepare = [this]() -> Work::Run {
        scene::SceneSpec spec = spec_;
        spec.clip.geometry() = builtClip_.geometry();
        return [builder = builder_, spec, given = givenTagStyles_,
                inputs = partInputs()](const scene::Progress& progress) -> Apply {
            std::shared_ptr<scene::Scene> built = build(*builder, spec, inputs, progress, false);
            return [tags = spec.tags, given, built](ViewerSession& session) {
                // The GPU takes them first, or the scene keeps its tags (the rollback).
                ViewFrameRequest request = session.frameRequest({1, 1}, false);
                request.tags = built->tags;
                request.tagVersion = ++session.renderVersions_.last;
                session.uploadNow(request);
                session.scene_->tags = std::move(built->tags);
                session.renderVersions_.tags = request.tagVersion;
                session.builtTags_ = tags;
                session.builtGivenTagStyles_ = given;
                session.changed();
            };
        };
    };
    work.rollback = [](ViewerSession& session) {
        session.spec_.tags = session.builtTags_;
        session.givenTagStyles_ = session.builtGivenTagStyles_;
        session.labelsFromSpec();
        ++session.sliceVersion_;
        session.afterRollback();
    };
    submit("tags", std::move(work));
}

// Overlays ---------------------------------------------------------------------------------------

namespace {

std::optional<render::ColourMapName> builtinColourMapNamed(const std::string& name)
{
    return valueNamed<render::ColourMapName>(name);
}

/// Whether two overlay lists read the same data: the same files (or arrays), frames and colour
/// table files, one for one. Built-in colour maps are looks, not data.
bool overlaySourcesMatch(const std::vector<scene::OverlaySpec>& a,
                         const std::vector<scene::OverlaySpec>& b)
{
    if (a.size() != b.size()) return false;
    const auto sameMap = [](const std::string& x, const std::string& y) {
        return x == y || (builtinColourMapNamed(x) && builtinColourMapNamed(y));
    };
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i].file != b[i].file || a[i].data != b[i].data || a[i].frame != b[i].frame ||
            !sameMap(a[i].colours, b[i].colours) ||
            !sameMap(a[i].negativeColours, b[i].negativeColours))
            return false;
    return true;
}

/// The thresholds an overlay spec asks for over its volume's values (the scene builder's).
std::pair<float, float> thresholdsOf(const scene::OverlaySpec& spec,
                                     const render::OverlayVolume* volume)
{
    return scene::overlayThresholds(spec, volume ? volume->maxAbs : 1.0f);
}

std::string overlayName(std::size_t index)
{
    return "overlay " + std::to_string(index + 1);
}

} // namespace

std::pair<float, float> ViewerSession::overlayThresholds(std::size_t index) const
{
    if (index >= spec_.overlays.size())
        throw Error(overlayName(index) + ": there are " + std::to_string(spec_.overlays.size()));
    const render::OverlayVolume* volume = index < scene_->overlays.overlays.size()
                                              ? scene_->overlays.overlays[index].volume.get()
                                              : nullptr;
    return thresholdsOf(spec_.overlays[index], volume);
}

void ViewerSession::addOverlay(const std::filesystem::path& file)
{
    if (int(spec_.overlays.size()) >= render::kMaxOverlays)
        throw Error("at most " + std::to_string(render::kMaxOverlays) + " overlays");
    if (!std::filesystem::is_regular_file(file))
        throw Error(file.string() + ": no such overlay file");
    scene::OverlaySpec overlay;
    overlay.file = file;
    spec_.overlays.push_back(std::move(overlay));
    rebuildOverlays();
}

void ViewerSession::setOverlay(std::size_t index, scene::OverlaySpec overlay)
{
    const std::string name = overlayName(index);
    if (index >= spec_.overlays.size())
        throw Error(name + ": there are " + std::to_string(spec_.overlays.size()));
    for (const std::optional<float>& threshold : {overlay.low, overlay.high})
        if (threshold && !(std::isfinite(*threshold) && *threshold >= 0.0f))
            throw Error(name + " threshold: expected a finite |value| of 0 or more");
    if (overlay.low && overlay.high && *overlay.low > *overlay.high)
        throw Error(name + " threshold: low above high");
    if (!(overlay.opacity >= 0.0f && overlay.opacity <= 1.0f))
        throw Error(name + " opacity: expected 0 to 1");
    for (const std::string& colours : {overlay.colours, overlay.negativeColours})
        if (!builtinColourMapNamed(colours) && !std::filesystem::is_regular_file(colours))
            throw Error(name + " colours " + colours + ": expected " +
                        nameList<render::ColourMapName>() + " or a colour table file");
    spec_.overlays[index] = std::move(overlay);
    if (overlaySourcesMatch(spec_.overlays, builtOverlays_) && !worker_.active("overlays"))
        applyOverlayLook();
    else
        rebuildOverlays();
}

void ViewerSession::removeOverlay(std::size_t index)
{
    if (index >= spec_.overlays.size())
        throw Error(overlayName(index) + ": there are " + std::to_string(spec_.overlays.size()));
    spec_.overlays.erase(spec_.overlays.begin() + std::ptrdiff_t(index));
    // The others are built already: the scene drops it at once.
    std::vector<render::Overlay>& built = scene_->overlays.overlays;
    if (builtOverlays_.size() == built.size() && index < built.size() &&
        !worker_.active("overlays")) {
        built.erase(built.begin() + std::ptrdiff_t(index));
        builtOverlays_.erase(builtOverlays_.begin() + std::ptrdiff_t(index));
        applyOverlayLook();
    } else {
        rebuildOverlays();
    }
}

void ViewerSession::setColourBar(bool on)
{
    spec_.render.colourBar = on;
    changed();
}

void ViewerSession::applyOverlayLook()
{
    std::vector<render::Overlay>& built = scene_->overlays.overlays;
    // A scene whose overlays are not all built yet (a build failed or runs) keeps its own look.
    if (built.size() == spec_.overlays.size()) {
        for (std::size_t i = 0; i < built.size(); ++i) {
            // A colour table file is data: the build read it, and it stays.
            scene::OverlaySpec look = spec_.overlays[i];
            if (!builtinColourMapNamed(look.colours)) look.colours = "hot";
            if (!builtinColourMapNamed(look.negativeColours)) look.negativeColours = "hot";
            const render::Overlay before = built[i];
            built[i] = scene::overlayOf(look, before.volume, "overlays[" + std::to_string(i) + "]");
            if (!builtinColourMapNamed(spec_.overlays[i].colours))
                built[i].positive = before.positive;
            if (!builtinColourMapNamed(spec_.overlays[i].negativeColours))
                built[i].negative = before.negative;
        }
        builtOverlays_ = spec_.overlays;
    }
    renderVersions_.overlays = ++renderVersions_.last;
    ++sliceVersion_;
    changed();
}

void ViewerSession::rebuildOverlays()
{
    Work work;
    work.label = "reading the overlays";
    work.prepare = [this]() -> Work::Run {
        scene::SceneSpec spec = spec_;
        spec.clip.geometry() = builtClip_.geometry();
        spec.tags = builtTags_;
        return [builder = builder_, spec,
                inputs = partInputs()](const scene::Progress& progress) -> Apply {
            std::shared_ptr<scene::Scene> built = build(*builder, spec, inputs, progress, false);
            return [overlays = spec.overlays, built](ViewerSession& session) {
                // The GPU takes them first, or the scene keeps its overlays (the rollback).
                ViewFrameRequest request = session.frameRequest({1, 1}, false);
                request.overlays = built->overlays;
                request.overlayVersion = ++session.renderVersions_.last;
                session.uploadNow(request);
                session.scene_->overlays = std::move(built->overlays);
                session.renderVersions_.overlays = request.overlayVersion;
                session.builtOverlays_ = overlays;
                ++session.sliceVersion_;
                session.changed();
                // Asked for other data meanwhile: build that; a new look: lay it on.
                if (!overlaySourcesMatch(session.spec_.overlays, overlays))
                    session.rebuildOverlays();
                else
                    session.applyOverlayLook();
            };
        };
    };
    work.rollback = [](ViewerSession& session) {
        session.spec_.overlays = session.builtOverlays_;
        ++session.sliceVersion_;
        session.changed();
        session.afterRollback();
    };
    submit("overlays", std::move(work));
}

// Presets and screenshots --------------------------------------------------------------------

void ViewerSession::loadPreset(const std::string& fileOrName)
{
    const std::filesystem::path file = scene::findPreset(fileOrName);
    abandonRestoring();
    Work work;
    work.label = "loading " + file.filename().string();
    work.run = [builder = builder_, file](const scene::Progress& progress) -> Apply {
        auto next = std::make_shared<scene::SceneBuilder>(*builder);
        std::shared_ptr<scene::Scene> built =
            build(*next, scene::loadPreset(file), {}, progress, true);
        return [built, next](ViewerSession& session) {
            scene::SceneSpec resolved = built->spec; // its label names resolved
            session.applyScene(std::move(resolved), std::move(*built));
            session.builder_ = next;
        };
    };
    work.rollback = [](ViewerSession&) {}; // the spec changes only with the new scene
    submit("scene", std::move(work));
}

void ViewerSession::setSliceWindowPreset(const std::string& name)
{
    const io::Volume& volume = *scene_->volume;
    if (name == "auto")
        sliceWindow = {volume.percentile(0.01), volume.percentile(0.99)};
    else if (name == "mr-brain")
        sliceWindow = {volume.minValue, volume.percentile(0.999)};
    else if (name == "full")
        sliceWindow = {volume.minValue, volume.maxValue};
    else
        throw Error("slice window " + name + ": expected auto, mr-brain, full or WIDTH LEVEL");
    // A volume of one value has no width: the slices show it mid-grey.
    if (!(sliceWindow.high > sliceWindow.low))
        sliceWindow = render::Window::fromWidthLevel(1.0, sliceWindow.low);
}

// Measurements -------------------------------------------------------------------------------

void ViewerSession::addMeasurement(scene::MeasurementSpec measurement)
{
    std::vector<scene::MeasurementSpec> measurements = spec_.measurements;
    measurements.push_back(std::move(measurement));
    try {
        scene::checkMeasurements(measurements, scene_->volume->grid);
    } catch (const scene::SpecError& e) {
        throw Error(std::string("measurement: ") + e.what());
    }
    spec_.measurements = std::move(measurements);
    changed();
}

void ViewerSession::removeMeasurement(std::size_t index)
{
    if (index >= spec_.measurements.size())
        throw Error("measurement " + std::to_string(index + 1) + ": there are " +
                    std::to_string(spec_.measurements.size()));
    spec_.measurements.erase(spec_.measurements.begin() + std::ptrdiff_t(index));
    changed();
}

// Undo and redo ------------------------------------------------------------------------------

namespace {

bool sameCamera(const render::OrbitCamera& a, const render::OrbitCamera& b)
{
    return a.target == b.target && a.distanceMm == b.distanceMm && a.azimuthDeg == b.azimuthDeg &&
           a.elevationDeg == b.elevationDeg && a.zoom == b.zoom &&
           a.viewAngleDeg == b.viewAngleDeg && a.viewUp == b.viewUp && a.front == b.front;
}

} // namespace

bool ViewerSession::UndoState::operator==(const UndoState& other) const
{
    return sameCamera(camera, other.camera) && sameCamera(home, other.home) && spec == other.spec &&
           givenTagStyles == other.givenTagStyles && clipEnabled == other.clipEnabled &&
           window == other.window && sliceWindow == other.sliceWindow;
}

ViewerSession::UndoState ViewerSession::undoState() const
{
    return {spec_, givenTagStyles_, camera_, home_, clipEnabled_, scene_->window, sliceWindow};
}

void ViewerSession::clearHistory()
{
    history_.clear(undoState());
}

void ViewerSession::afterRollback()
{
    history_.rolledBack(undoState());
}

void ViewerSession::commitStep()
{
    history_.commit(undoState());
}

bool ViewerSession::undo()
{
    return moveStep(History::Direction::Undo);
}

bool ViewerSession::redo()
{
    return moveStep(History::Direction::Redo);
}

bool ViewerSession::moveStep(History::Direction direction)
{
    const std::optional<UndoState> step = history_.move(direction, undoState());
    if (!step) return false;
    restore(*step, direction);
    return true;
}

void ViewerSession::abandonRestoring()
{
    history_.restoreFailed(undoState());
}

void ViewerSession::restore(const UndoState& state, History::Direction direction)
{
    const scene::SceneSpec& target = state.spec;
    const bool sameData = target.volume == spec_.volume && target.frame == spec_.frame &&
                          target.series == spec_.series && target.labels == spec_.labels &&
                          target.labelTable == spec_.labelTable &&
                          target.moreLabels == spec_.moreLabels && target.fade == spec_.fade;
    if (!sameData) {
        // Other data (or fading, which has no build of its own here): the whole scene, on the
        // worker, as a preset is loaded; the view as the step left it.
        Work work;
        work.label = "building the scene of the step";
        // Tags lie over the step's window, which the spec may not hold (setTfPoints).
        scene::SceneInputs inputs;
        inputs.window = state.window;
        work.run = [builder = builder_, state, inputs](const scene::Progress& progress) -> Apply {
            auto next = std::make_shared<scene::SceneBuilder>(*builder);
            std::shared_ptr<scene::Scene> built = build(*next, state.spec, inputs, progress, true);
            return [state, built, next](ViewerSession& session) {
                // The crosshair stays where it is: moving it is no step.
                const glm::dvec3 crosshair = session.crosshairWorld;
                session.applyScene(state.spec, std::move(*built));
                session.builder_ = next;
                session.crosshairWorld = crosshair;
                session.givenTagStyles_ = state.givenTagStyles;
                session.camera_ = state.camera;
                session.home_ = state.home;
                session.clipEnabled_ = state.clipEnabled;
                session.sliceWindow = state.sliceWindow;
                session.scene_->window = state.window;
                session.updateTransferFunction();
                // Unless a newer scene was asked for meanwhile (abandonRestoring).
                if (session.history_.restoring()) session.history_.restored(session.undoState());
            };
        };
        // The step's scene could not be built: the session stays as it is, and the step goes
        // back to the stack it came from.
        work.rollback = [](ViewerSession& session) { session.abandonRestoring(); };
        history_.beginRestoring(direction);
        submit("scene", std::move(work));
        return;
    }
    // The same data: each part that differs, as the actions that change it do.
    const bool geometry = target.clip.geometry() != spec_.clip.geometry() || clipBuildActive();
    const bool tags = target.tags != spec_.tags || state.givenTagStyles != givenTagStyles_;
    // Tags whose transfer function is a preset lie over the scene's window (setWindow).
    const bool tagWindow = !(state.window == scene_->window) && target.tags.enabled;
    spec_.tf = target.tf;
    spec_.render = target.render;
    scene_->settings.stepVoxels = target.render.stepVoxels;
    scene_->settings.background = target.render.background;
    spec_.measurements = target.measurements;
    spec_.movie = target.movie;
    home_ = state.home;
    spec_.camera = target.camera;
    spec_.clip = target.clip;
    scene_->window = state.window;
    sliceWindow = state.sliceWindow;
    camera_ = state.camera;
    clipEnabled_ = state.clipEnabled;
    updateTransferFunction();
    if (geometry) {
        rebuildClips();
    } else {
        // The mode, planes, transform and look: what applies without a build. Shading needs
        // a re-upload of binary clip volumes' normals (setClipSurface).
        scene::applyClipAppearance(spec_.clip, scene_->clips);
        builtClip_ = spec_.clip;
        renderVersions_.clips = ++renderVersions_.last;
    }
    if (tags || tagWindow) {
        spec_.tags = target.tags;
        givenTagStyles_ = state.givenTagStyles;
        labelsFromSpec();
        rebuildTags();
    }
    if (target.overlays != spec_.overlays) {
        spec_.overlays = target.overlays;
        if (overlaySourcesMatch(spec_.overlays, builtOverlays_) && !worker_.active("overlays"))
            applyOverlayLook();
        else
            rebuildOverlays();
    }
    ++sliceVersion_;
    changed();
}

// Opening data -------------------------------------------------------------------------------

namespace {

/// What the worker makes of a DICOM folder: the listing, and the series to open when there is
/// exactly one and it is one volume.
struct ScannedDicom {
    ViewerSession::DicomListing listing;
    std::optional<int> onlySeries;
};

ScannedDicom scanDicom(const std::filesystem::path& folder, const scene::Progress& progress)
{
    io::DicomScanProgress scan;
    scan.report = [&](std::size_t done, std::size_t total) {
        if (progress.report)
            progress.report("reading DICOM headers (" + std::to_string(done) + " of " +
                                std::to_string(total) + " files)",
                            total ? 0.8 * double(done) / double(total) : 0.0);
    };
    scan.cancelled = [&] { return progress.cancel && progress.cancel->load(); };
    ScannedDicom scanned;
    scanned.listing.folder = folder;
    try {
        io::DicomScan found = io::scanDicomSeries(folder, scan);
        scanned.listing.series = std::move(found.series);
        scanned.listing.unreadable = std::move(found.unreadable);
        scanned.listing.stopped = std::move(found.stopped);
    } catch (const io::DicomScanCancelled&) {
        throw scene::Cancelled{};
    }
    const std::vector<io::DicomSeries>& series = scanned.listing.series;
    for (std::size_t i = 0; i < series.size(); ++i) {
        if (progress.cancel && progress.cancel->load()) throw scene::Cancelled{};
        if (progress.report)
            progress.report("thumbnails", 0.8 + 0.2 * double(i) / double(series.size()));
        io::Image thumbnail;
        try {
            thumbnail = io::dicomThumbnail(series[i], 96);
        } catch (const std::exception& e) { // listed without a picture; loading says more
            warn(e.what());
        }
        scanned.listing.thumbnails.push_back(std::move(thumbnail));
    }
    if (series.size() == 1 && series.front().notVolume.empty())
        scanned.onlySeries = series.front().number;
    return scanned;
}

std::string namesOf(const std::vector<std::filesystem::path>& paths)
{
    std::string text;
    for (const std::filesystem::path& path : paths)
        text += (text.empty() ? "" : ", ") + path.filename().string();
    return text;
}

} // namespace

void ViewerSession::open(const std::vector<std::filesystem::path>& paths)
{
    submitOpen(paths, {});
}

void ViewerSession::openAs(const std::filesystem::path& path, DataKind kind)
{
    submitOpen({}, {DataFile{path, kind}});
}

void ViewerSession::openSeries(int number)
{
    const auto refuse = [&](const std::string& problem) {
        openError_ = problem;
        ++openVersion_;
        warn(problem);
    };
    if (!dicomListing_) return refuse("open-series: no DICOM folder is listed (open one first)");
    const DicomListing& listing = *dicomListing_;
    const auto found =
        std::find_if(listing.series.begin(), listing.series.end(),
                     [&](const io::DicomSeries& series) { return series.number == number; });
    if (found == listing.series.end())
        return refuse(listing.folder.string() + ": no series " + std::to_string(number) +
                      " (there are " + std::to_string(listing.series.size()) + ")");
    if (!found->notVolume.empty())
        return refuse(listing.folder.string() + ": series " + std::to_string(number) +
                      " is not one volume: " + found->notVolume);
    submitOpen({}, {DataFile{listing.folder, DataKind::Volume, std::to_string(number)}});
}

std::vector<std::filesystem::path> ViewerSession::labelMapFiles() const
{
    std::vector<std::filesystem::path> files;
    if (!spec_.labels.empty()) files.push_back(spec_.labels);
    files.insert(files.end(), spec_.moreLabels.begin(), spec_.moreLabels.end());
    return files;
}

void ViewerSession::holdWorker(bool hold)
{
    worker_.hold(hold);
}

void ViewerSession::submitOpen(std::vector<std::filesystem::path> paths,
                               std::vector<DataFile> given)
{
    abandonRestoring();
    scene::SceneSpec shown = spec_;
    shown.camera = currentSpec().camera;
    std::vector<std::filesystem::path> named = paths;
    for (const DataFile& file : given) named.push_back(file.path);
    Work work;
    work.label = "opening " + namesOf(named);
    work.opens = true;
    work.run = [builder = builder_, paths, given, shown, named,
                window = scene_->window](const scene::Progress& progress) -> Apply {
        std::vector<DataFile> files = given;
        for (const std::filesystem::path& path : paths) {
            if (progress.report) progress.report("reading " + path.filename().string(), -1.0);
            files.push_back(classifyData(path));
        }
        std::vector<DataFile> dicom;
        std::erase_if(files, [&](const DataFile& file) {
            if (file.kind != DataKind::Dicom) return false;
            dicom.push_back(file);
            return true;
        });
        if (dicom.size() > 1)
            throw Error("several DICOM folders at once (" + dicom[0].path.string() + ", " +
                        dicom[1].path.string() + "): open one");
        auto listing = std::make_shared<std::optional<DicomListing>>();
        std::string note; // what the panel says after an open that opened less than asked
        if (!dicom.empty()) {
            ScannedDicom scanned = scanDicom(dicom.front().path, progress);
            if (scanned.onlySeries) {
                files.push_back(DataFile{dicom.front().path, DataKind::Volume,
                                         std::to_string(*scanned.onlySeries)});
            } else if (!files.empty()) {
                // Label maps and meshes belong to the series still to be chosen, not to the
                // volume shown.
                std::vector<std::filesystem::path> left;
                for (const DataFile& file : files) left.push_back(file.path);
                note = dicom.front().path.string() +
                       ": choose a series first; not opened: " + namesOf(left);
                files.clear();
            }
            *listing = std::move(scanned.listing);
        }
        const bool opensData = !files.empty();
        std::shared_ptr<scene::SceneSpec> spec;
        std::shared_ptr<scene::Scene> built;
        std::shared_ptr<scene::SceneBuilder> next;
        // More data on the same volume keeps the view and the window shown; a new volume or a
        // preset brings its own.
        bool keepView = false;
        if (opensData) {
            spec = std::make_shared<scene::SceneSpec>(specWithData(shown, files));
            keepView = spec->volume == shown.volume && spec->series == shown.series &&
                       std::none_of(files.begin(), files.end(), [](const DataFile& file) {
                           return file.kind == DataKind::Preset;
                       });
            scene::SceneInputs inputs;
            if (keepView) inputs.window = window;
            next = std::make_shared<scene::SceneBuilder>(*builder);
            built = build(*next, *spec, inputs, progress, true);
        }
        return [spec, built, next, listing, keepView, named, note](ViewerSession& session) {
            if (spec) {
                scene::SceneSpec resolved = built->spec; // its label names resolved
                session.applyScene(std::move(resolved), std::move(*built), keepView);
                session.builder_ = next;
            }
            if (listing->has_value()) {
                session.dicomListing_ = std::move(**listing);
                ++session.dicomListingVersion_;
            }
            session.openError_ = note;
            ++session.openVersion_;
            session.recentFiles_ = rememberRecentFiles(named);
        };
    };
    work.rollback = [](ViewerSession& session) { ++session.openVersion_; };
    submit("scene", std::move(work));
}

void ViewerSession::savePreset(const std::filesystem::path& path) const
{
    scene::savePreset(currentSpec(), path);
}

void ViewerSession::saveScreenshot(const std::filesystem::path& path, glm::ivec2 viewSize,
                                   int multiplier, const ViewAnnotations* annotations) const
{
    if (multiplier < 1 || multiplier > 8)
        throw Error("screenshot multiplier " + std::to_string(multiplier) + ": expected 1 to 8");
    io::checkOutputPath(path, {".png"}, "screenshot");
    const glm::ivec2 size = viewSize * multiplier;
    io::Image image = renderImage(frameRequest(size, false));
    if (annotations) annotateImage(image, *annotations, float(multiplier));
    std::filesystem::path sidecar = path;
    sidecar.replace_extension(".json");
    nlohmann::json facts;
    facts["image"] = path.filename().string();
    facts["size"] = {size.x, size.y};
    facts["multiplier"] = multiplier;
    facts["clipping"] = clipEnabled_;
    facts["crosshair_mm"] = {crosshairWorld.x, crosshairWorld.y, crosshairWorld.z};
    facts["scene"] = nlohmann::json::parse(scene::presetText(currentSpec(), sidecar));
    if (annotations) facts["annotations"] = annotationsJson(*annotations);
    io::writePng(image, path);
    writeJsonFile(sidecar, facts);
}

void ViewerSession::setSceneParts(ViewFrameRequest& request,
                                  const std::shared_ptr<const scene::Scene>& scene,
                                  const RenderVersions& versions)
{
    request.scene = scene;
    request.sceneVersion = versions.scene;
    request.tf = scene->tf;
    request.tfVersion = versions.tf;
    request.clips = scene->clips;
    request.clipVersion = versions.clips;
    request.tags = scene->tags;
    request.tagVersion = versions.tags;
    request.overlays = scene->overlays;
    request.overlayVersion = versions.overlays;
}

reference::RayPick ViewerSession::pick3D(glm::ivec2 pixel, glm::ivec2 viewSize) const
{
    const ViewFrameRequest request = frameRequest(viewSize, false);
    return reference::pickReference({*scene_->volume, request.tf, request.camera, request.settings,
                                     request.clipEnabled ? request.clips : render::ClipSet{},
                                     request.tags, scene_->fade},
                                    pixel);
}

ViewFrameRequest ViewerSession::frameRequest(glm::ivec2 size, bool interacting) const
{
    ViewFrameRequest request;
    setSceneParts(request, scene_, renderVersions_);
    request.clipEnabled = clipEnabled_;
    request.camera = camera_;
    request.settings = scene_->settings;
    request.settings.size = glm::max(size, glm::ivec2(1));
    // Half the samples while dragging (docs/viewer.md).
    if (interacting) request.settings.stepVoxels *= 2.0f;
    request.interacting = interacting;
    request.stateVersion = std::uint64_t(version_);
    return request;
}

void ViewerSession::setRenderer(std::function<io::Image(const ViewFrameRequest&)> render,
                                std::function<void(const ViewFrameRequest&)> upload)
{
    render_ = std::move(render);
    upload_ = std::move(upload);
}

void ViewerSession::uploadNow(const ViewFrameRequest& request) const
{
    if (upload_) {
        upload_(request);
        return;
    }
    if (!ownRenderer_) ownRenderer_ = std::make_unique<FrameRenderer>();
    ownRenderer_->prepare(request);
    for (const std::string& warning : ownRenderer_->takeWarnings()) warn(warning);
}

io::Image ViewerSession::renderImage(const ViewFrameRequest& request) const
{
    if (render_) return render_(request);
    // Without a render thread (tests): on the context current here.
    if (!ownRenderer_) ownRenderer_ = std::make_unique<FrameRenderer>();
    io::Image image = ownRenderer_->image(request);
    for (const std::string& warning : ownRenderer_->takeWarnings()) warn(warning);
    return image;
}

io::Image ViewerSession::render3D(glm::ivec2 size, bool interacting) const
{
    const auto start = Clock::now();
    io::Image image = renderImage(frameRequest(size, interacting));
    lastFrameMs_ = 1000.0 * secondsSince(start);
    return image;
}

// The worker -------------------------------------------------------------------------------------

void ViewerSession::submit(const std::string& kind, Work work)
{
    work.sceneVersion = sceneVersion_;
    worker_.submit(kind, std::move(work));
}

double ViewerSession::busySeconds() const
{
    return worker_.seconds();
}

double ViewerSession::busyFraction() const
{
    return worker_.fraction();
}

std::string ViewerSession::busyStage() const
{
    return worker_.stage();
}

bool ViewerSession::poll()
{
    std::optional<BuildWorker::Finished> finished = worker_.takeFinished();
    if (!finished) {
        worker_.startNext();
        return false;
    }
    const bool current = finished->sceneVersion == sceneVersion_;
    const bool opens = finished->opens;
    lastError_.clear();
    try {
        if (finished->cancelled) {
            // Superseded by a newer request, which is pending: nothing to apply or undo.
        } else if (!finished->error.empty()) {
            (opens ? openError_ : lastError_) = finished->error;
            warn(finished->error);
            if (current && finished->rollback) finished->rollback(*this);
        } else if (current) {
            finished->apply(*this); // results for a scene since replaced are dropped
        }
    } catch (const std::exception& e) { // an upload the GPU refuses: the old state stays
        (opens ? openError_ : lastError_) = e.what();
        warn(e.what());
        if (current && finished->rollback) finished->rollback(*this);
    }
    worker_.startNext();
    return true;
}

void ViewerSession::waitIdle()
{
    // A held worker finishes nothing.
    while (busy() && !worker_.held()) {
        worker_.waitRunning();
        poll();
    }
}

} // namespace volclip::app
