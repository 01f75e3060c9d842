#include "ViewerSession.h"
#include "OutputFiles.h"
#include "Preset.h"
#include "SliceView.h"

#include "volclip/gl/Context.h"
#include "volclip/io/Error.h"
#include "volclip/render/RayCaster.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Shape.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>

namespace volclip::app {

namespace {

/// "1,2,3,5" for {1, 2, 3, 5} as "1-3,5": the label lists the flags and presets take.
std::string idList(std::vector<std::uint16_t> ids)
{
    std::sort(ids.begin(), ids.end());
    std::string text;
    for (std::size_t i = 0; i < ids.size();) {
        std::size_t j = i;
        while (j + 1 < ids.size() && ids[j + 1] == ids[j] + 1) ++j;
        if (!text.empty()) text += ",";
        text += std::to_string(ids[i]);
        if (j > i) text += "-" + std::to_string(ids[j]);
        i = j + 1;
    }
    return text;
}

/// The scene's clip objects as an explicit list, so the panel can edit each one.
void listClipObjects(ClipOptions& clip)
{
    clip.objects = clip.any() ? clip.objectList() : std::vector<ClipObjectOptions>{};
    clip.clipLabels.clear();
    clip.clipMeshes.clear();
    clip.clipShapes.clear();
    clip.operations.clear();
}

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

const std::vector<std::string>& standardViewNames()
{
    static const std::vector<std::string> names{"anterior", "posterior", "left",
                                                "right",    "superior",  "inferior"};
    return names;
}

StandardView parseStandardView(const std::string& name)
{
    const auto& names = standardViewNames();
    const auto found = std::find(names.begin(), names.end(), name);
    if (found == names.end())
        throw Error("view " + name + ": expected anterior, posterior, left, right, superior or "
                    "inferior");
    return StandardView(found - names.begin());
}

ViewerSession::ViewerSession(SceneOptions options, Scene scene)
{
    applyScene(std::move(options), std::move(scene));
}

ViewerSession::~ViewerSession()
{
    // A running build holds no GL objects; it only has to end before the scene it reads.
    if (running_.valid()) running_.wait();
}

void ViewerSession::applyScene(SceneOptions options, Scene scene)
{
    listClipObjects(options.clip);
    // Everything that can fail first: a scene the GPU refuses leaves the old one as it was.
    auto next = std::make_shared<Scene>(std::move(scene));
    auto rayCaster = std::make_unique<render::RayCaster>(next->volume);
    uploadScene(*rayCaster, *next);
    rayCaster->setClipEnabled(clipEnabled_);
    rayCaster_ = std::move(rayCaster);
    options_ = std::move(options);
    scene_ = std::move(next);
    builtClip_ = options_.clip;
    builtTags_ = options_.tags;
    camera_ = scene_->camera;
    home_ = scene_->camera;
    crosshairWorld = scene_->volume.grid.centreWorld();
    sliceWindow = scene_->window;
    labelsFromOptions();
    // Requests about the old scene are moot.
    pending_.clear();
    ++sceneVersion_;
    ++sliceVersion_;
    changed();
}

SceneOptions ViewerSession::currentOptions() const
{
    SceneOptions options = options_;
    // Dragging turns the azimuth without bound: saved in (-180, 180].
    options.azimuthDeg = 180.0 - std::fmod(180.0 - camera_.azimuthDeg, 360.0);
    if (options.azimuthDeg <= -180.0) options.azimuthDeg += 360.0;
    if (options.azimuthDeg > 180.0) options.azimuthDeg -= 360.0;
    options.elevationDeg = camera_.elevationDeg;
    options.zoom = camera_.zoom;
    // A panned camera orbits another point.
    if (glm::length(camera_.target - scene_->volume.grid.centreWorld()) > 1e-6)
        options.target = formatNumbers({camera_.target.x, camera_.target.y, camera_.target.z});
    else
        options.target.clear();
    // Clipping switched off: the scene shown has no clip objects.
    if (!clipEnabled_) {
        options.clip.objects.clear();
        options.clip.planes.clear();
    }
    return options;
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
    // Azimuth 0 looks from anterior; +90 from the patient's left (OrbitCamera). From above and
    // below, anterior is up in the picture, as in 3D Slicer.
    static constexpr double kAzimuth[] = {0.0, 180.0, 90.0, -90.0, 180.0, 0.0};
    static constexpr double kElevation[] = {0.0, 0.0, 0.0, 0.0, 90.0, -90.0};
    camera_.target = home_.target;
    camera_.azimuthDeg = kAzimuth[int(view)];
    camera_.elevationDeg = kElevation[int(view)];
    changed();
}

void ViewerSession::resetCamera()
{
    camera_ = home_;
    changed();
}

// Transfer function ----------------------------------------------------------------------------

void ViewerSession::updateTransferFunction()
{
    scene_->tf = options_.tf.resolve(scene_->window, "--tf");
    scene_->settings.shading = options_.shading.empty() ? scene_->tf.shading : options_.shading == "on";
    rayCaster_->setTransferFunction(scene_->tf);
    changed();
}

void ViewerSession::setTfPreset(const std::string& name)
{
    options_.tf.preset = name;
    options_.tf.custom.reset();
    updateTransferFunction();
}

void ViewerSession::setWindow(double width, double level)
{
    width = std::max(width, 1e-6);
    options_.tf.window = width;
    options_.tf.level = level;
    options_.tf.custom.reset();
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
    options_.tf.custom = tf;
    options_.tf.window.reset();
    options_.tf.level.reset();
    updateTransferFunction();
}

// Clipping ---------------------------------------------------------------------------------------

void ViewerSession::setClipEnabled(bool enabled)
{
    clipEnabled_ = enabled;
    rayCaster_->setClipEnabled(enabled);
    changed();
}

void ViewerSession::setTechnique(const std::string& name)
{
    const render::ClipTechnique technique = render::parseClipTechnique(name);
    options_.clip.technique = name;
    for (ClipObjectOptions& object : options_.clip.objects) object.technique.clear();
    // Between depth techniques the meshes stay: no rebuild.
    // (Not while a build runs: it would bring the technique it was asked for.)
    bool meshes = render::isDepthTechnique(technique) && !clipBuildActive();
    for (const render::ClipObject& object : scene_->clips.objects) meshes = meshes && object.mesh;
    if (meshes) {
        builtClip_.technique = name;
        builtClip_.objects = options_.clip.objects;
        for (render::ClipObject& object : scene_->clips.objects) object.technique = technique;
        rayCaster_->setClipSet(scene_->clips);
        changed();
    } else {
        rebuildClips();
    }
}

void ViewerSession::setMode(const std::string& mode)
{
    if (mode != "probe" && mode != "cut") throw Error("mode " + mode + ": expected probe or cut");
    options_.clip.mode = mode;
    scene_->clips.mode = mode == "probe" ? render::ClipMode::Probe : render::ClipMode::Cut;
    rayCaster_->setClipAppearance(scene_->clips.mode, scene_->clips.overlayOpacity,
                                  scene_->clips.overlayWireframe);
    changed();
}

void ViewerSession::setClipSurface(bool shading, bool overlay)
{
    const bool shadingChanged = (options_.clip.surfaceShading == "on") != shading;
    options_.clip.surfaceShading = shading ? "on" : "off";
    if (overlay != (options_.clip.overlay != "off")) options_.clip.overlay = overlay ? "on" : "off";
    render::ClipSet& clips = scene_->clips;
    clips.surfaceShadingVoxels = shading ? 3.0f : 0.0f;
    clips.overlayOpacity = overlay ? options_.clip.overlayOpacity : 0.0f;
    clips.overlayWireframe = options_.clip.overlay == "wireframe";
    // Shading needs the normal fields of binary clip volumes: a re-upload.
    if (shadingChanged)
        rayCaster_->setClipSet(clips);
    else
        rayCaster_->setClipAppearance(clips.mode, clips.overlayOpacity, clips.overlayWireframe);
    changed();
}

glm::dvec3 ViewerSession::clipTranslate() const
{
    return parseVector(options_.clip.translate, "--clip-translate");
}

glm::dvec3 ViewerSession::clipRotate() const
{
    return parseVector(options_.clip.rotate, "--clip-rotate");
}

void ViewerSession::applyClipTransform()
{
    const glm::dmat4 worldFromObject = clipTransform(options_.clip, scene_->clips);
    for (std::size_t i = 0; i < scene_->clips.objects.size(); ++i) {
        scene_->clips.objects[i].worldFromObject = worldFromObject;
        rayCaster_->setClipTransform(i, worldFromObject);
    }
    ++sliceVersion_;
    changed();
}

void ViewerSession::setClipTranslate(const glm::dvec3& mm)
{
    options_.clip.translate = formatNumbers({mm.x, mm.y, mm.z});
    applyClipTransform();
}

void ViewerSession::setClipRotate(const glm::dvec3& degrees)
{
    options_.clip.rotate = formatNumbers({degrees.x, degrees.y, degrees.z});
    applyClipTransform();
}

void ViewerSession::setClipScale(double scale)
{
    if (!(scale > 0.0)) throw Error("clip scale " + std::to_string(scale) + ": must be positive");
    options_.clip.scale = scale;
    applyClipTransform();
}

void ViewerSession::dragClip(glm::dvec2 deltaPixels, int viewHeightPixels)
{
    glm::dvec3 right, up;
    viewAxes(camera_, right, up);
    const double mm = mmPerPixel(camera_, viewHeightPixels);
    setClipTranslate(clipTranslate() + mm * (deltaPixels.x * right - deltaPixels.y * up));
}

void ViewerSession::setClipObjects(std::vector<ClipObjectOptions> objects)
{
    if (int(objects.size()) > render::kMaxClipObjects)
        throw Error("at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    // Checked here, so that a bad entry is refused before it reaches the options.
    for (const ClipObjectOptions& object : objects) {
        if (!object.labels.empty()) {
            if (options_.clip.labelsPath.empty()) throw Error("no label map: give --labels");
            segmentation::parseLabelIds(object.labels, "clip labels");
        } else if (!object.mesh.empty()) {
            if (!std::filesystem::is_regular_file(object.mesh))
                throw Error(object.mesh + ": no such mesh file");
        } else {
            segmentation::Shape::parse(object.shape);
        }
        render::parseClipOperation(object.operation);
    }
    options_.clip.objects = std::move(objects);
    rebuildClips();
}

bool ViewerSession::labelClips(std::uint16_t id) const
{
    for (const ClipObjectOptions& object : options_.clip.objects) {
        if (object.labels.empty()) continue;
        const auto ids = segmentation::parseLabelIds(object.labels, "clip labels");
        if (std::binary_search(ids.begin(), ids.end(), id)) return true;
    }
    return false;
}

void ViewerSession::setLabelClips(std::uint16_t id, bool clips)
{
    if (options_.clip.labelsPath.empty()) throw Error("no label map: give --labels");
    if (clips == labelClips(id)) return;
    std::vector<ClipObjectOptions> objects = options_.clip.objects;
    if (clips) {
        auto labelObject = std::find_if(objects.begin(), objects.end(),
                                        [](const ClipObjectOptions& o) { return !o.labels.empty(); });
        if (labelObject == objects.end())
            objects.push_back({std::to_string(id), "", "", "union", ""});
        else
            labelObject->labels += "," + std::to_string(id);
    } else {
        // Out of every label object that holds it; an object left without labels goes.
        for (auto object = objects.begin(); object != objects.end();) {
            if (object->labels.empty()) {
                ++object;
                continue;
            }
            auto ids = segmentation::parseLabelIds(object->labels, "clip labels");
            std::erase(ids, id);
            if (ids.empty()) {
                object = objects.erase(object);
            } else {
                object->labels = idList(ids);
                ++object;
            }
        }
    }
    for (ClipObjectOptions& object : objects)
        if (!object.labels.empty())
            object.labels = idList(segmentation::parseLabelIds(object.labels, "clip labels"));
    setClipObjects(std::move(objects));
}

namespace {

/// Whether two clip option sets give the same clip geometry (what the worker builds): the
/// transform, mode and look are applied without a build.
bool sameClipGeometry(const ClipOptions& a, const ClipOptions& b)
{
    const auto key = [](const ClipOptions& c) {
        std::string text = c.labelsPath + "|" + c.technique + "|" + std::to_string(c.resolution) + "|" +
                           std::to_string(c.peelLayers) + "|" + std::to_string(c.smooth) + "|" +
                           std::to_string(c.decimate);
        for (const std::string& plane : c.planes) text += "|plane " + plane;
        for (const ClipObjectOptions& o : c.objects)
            text += "|" + o.labels + ";" + o.mesh + ";" + o.shape + ";" + o.operation + ";" + o.technique;
        return text;
    };
    return key(a) == key(b);
}

} // namespace

bool ViewerSession::clipBuildActive() const
{
    return runningKind_ == "clip" || pending_.count("clip") > 0;
}

void ViewerSession::rebuildClips()
{
    const ClipOptions clip = options_.clip;
    const std::shared_ptr<const Scene> scene = scene_;
    Work work;
    work.label = "building the clip objects";
    work.run = [clip, scene]() -> Apply {
        auto clips = std::make_shared<render::ClipSet>(
            buildClipSet(clip, scene->volume, scene->labelMap.get()));
        return [clip, clips](ViewerSession& session) {
            // Asked for other geometry meanwhile (a fast technique switch): build that.
            if (!sameClipGeometry(clip, session.options_.clip)) {
                session.rebuildClips();
                return;
            }
            // The mode and the look as they are now, not as they were asked for.
            const ClipOptions& now = session.options_.clip;
            clips->mode = now.mode == "probe" ? render::ClipMode::Probe : render::ClipMode::Cut;
            clips->overlayOpacity = now.overlay == "off" ? 0.0f : now.overlayOpacity;
            clips->overlayWireframe = now.overlay == "wireframe";
            clips->surfaceShadingVoxels = now.surfaceShading == "on" ? 3.0f : 0.0f;
            session.rayCaster_->setClipSet(*clips); // may throw: the scene keeps its clip
            session.scene_->clips = std::move(*clips);
            session.builtClip_ = clip;
            // The transform may have moved on while the objects were built.
            session.applyClipTransform();
        };
    };
    work.rollback = [](ViewerSession& session) {
        // The geometry back as it was built; what applies without a build stays.
        ClipOptions restored = session.builtClip_;
        const ClipOptions& now = session.options_.clip;
        restored.translate = now.translate;
        restored.rotate = now.rotate;
        restored.scale = now.scale;
        restored.mode = now.mode;
        restored.overlay = now.overlay;
        session.options_.clip = restored;
    };
    submit("clip", std::move(work));
}

// Labels and tags --------------------------------------------------------------------------------

void ViewerSession::labelsFromOptions()
{
    labels_.clear();
    if (!scene_->labelMap) return;
    const std::vector<std::uint16_t> ids = scene_->labelMap->distinctLabels();
    const io::LabelTable* table = scene_->labelTable ? &*scene_->labelTable : nullptr;
    const std::vector<glm::u8vec4> colours = labelColours(table, ids);
    std::set<std::uint16_t> tagged;
    if (tagsOn()) {
        if (options_.tags.tagLabels.empty())
            tagged.insert(ids.begin(), ids.end());
        else
            for (std::uint16_t id : segmentation::parseLabelIds(options_.tags.tagLabels, "--tag-labels"))
                tagged.insert(id);
    }
    std::set<std::uint16_t> unclipped;
    if (!options_.tags.unclipped.empty())
        for (std::uint16_t id : segmentation::parseLabelIds(options_.tags.unclipped, "--tag-unclipped"))
            unclipped.insert(id);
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
        indexOf[id] = labels_.size();
        labels_.push_back(state);
    }
    for (const TagStyleOptions& style : options_.tags.allStyles()) {
        for (std::uint16_t id : segmentation::parseLabelIds(style.labels, style.origin)) {
            const auto at = indexOf.find(id);
            if (at == indexOf.end()) continue;
            LabelState& state = labels_[at->second];
            if (style.visible) state.shown = *style.visible;
            if (style.opacity) state.opacity = *style.opacity;
            if (style.clipped) state.keptInCut = !*style.clipped;
        }
    }
}

void ViewerSession::optionsFromLabels()
{
    std::vector<std::uint16_t> tagged, unclipped;
    for (const LabelState& label : labels_) {
        if (label.tagged) tagged.push_back(label.id);
        if (label.tagged && label.keptInCut) unclipped.push_back(label.id);
    }
    TagOptions& tags = options_.tags;
    tags.tags = tagged.empty() ? "off" : "on";
    tags.tagLabels = tagged.size() == labels_.size() ? "" : idList(tagged);
    tags.unclipped = idList(unclipped);
    // The panel's choices replace the preset's visibility and opacity of each label (later
    // styles override earlier ones); its transfer functions and colours stay.
    std::erase_if(tags.styles, [](const TagStyleOptions& s) { return s.origin == "viewer"; });
    // A preset's styles keep only the labels still tagged (a style of an untagged label is an
    // error to the tag builder).
    const std::set<std::uint16_t> taggedSet(tagged.begin(), tagged.end());
    for (TagStyleOptions& style : tags.styles) {
        std::vector<std::uint16_t> ids = segmentation::parseLabelIds(style.labels, style.origin);
        std::erase_if(ids, [&](std::uint16_t id) { return !taggedSet.count(id); });
        style.labels = idList(ids);
    }
    std::erase_if(tags.styles, [](const TagStyleOptions& s) { return s.labels.empty(); });
    for (const LabelState& label : labels_) {
        if (!label.tagged) continue;
        TagStyleOptions style;
        style.labels = std::to_string(label.id);
        style.visible = label.shown;
        style.opacity = label.opacity;
        style.clipped = !label.keptInCut;
        style.origin = "viewer";
        tags.styles.push_back(style);
    }
}

void ViewerSession::setLabel(const LabelState& changedLabel)
{
    auto at = std::find_if(labels_.begin(), labels_.end(),
                           [&](const LabelState& l) { return l.id == changedLabel.id; });
    if (at == labels_.end()) throw Error("label " + std::to_string(changedLabel.id) + ": not in the label map");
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
        optionsFromLabels();
        rebuildTags();
    }
}

void ViewerSession::setTagsOn(bool on)
{
    for (LabelState& label : labels_) {
        label.tagged = on;
        if (!on) label = LabelState{label.id, label.name, label.colour};
    }
    if (on && labels_.empty()) throw Error("no label map: give --labels");
    optionsFromLabels();
    rebuildTags();
}

void ViewerSession::rebuildTags()
{
    const TagOptions tags = options_.tags;
    const std::string labelsPath = options_.clip.labelsPath;
    const std::shared_ptr<const Scene> scene = scene_;
    const render::Window window = scene_->window;
    Work work;
    work.label = "tagging the labels";
    work.run = [tags, labelsPath, scene, window]() -> Apply {
        auto set = std::make_shared<render::TagSet>(
            buildTagSet(tags, labelsPath, scene->volume, window, scene->labelMap.get()));
        return [tags, set](ViewerSession& session) {
            session.rayCaster_->setTagSet(*set); // may throw: the scene keeps its tags
            session.scene_->tags = std::move(*set);
            session.builtTags_ = tags;
            session.changed();
        };
    };
    work.rollback = [](ViewerSession& session) {
        session.options_.tags = session.builtTags_;
        session.labelsFromOptions();
        ++session.sliceVersion_;
    };
    submit("tags", std::move(work));
}

// Presets and screenshots --------------------------------------------------------------------

void ViewerSession::loadPreset(const std::string& fileOrName)
{
    const std::filesystem::path file = findPreset(fileOrName);
    Work work;
    work.label = "loading " + file.filename().string();
    work.run = [file]() -> Apply {
        auto options = std::make_shared<SceneOptions>();
        applyPreset(file, *options);
        options->presetPath = file.string();
        auto scene = std::make_shared<Scene>(loadScene(*options));
        return [options, scene](ViewerSession& session) {
            session.applyScene(std::move(*options), std::move(*scene));
        };
    };
    work.rollback = [](ViewerSession&) {}; // the options change only with the new scene
    submit("preset", std::move(work));
}

void ViewerSession::savePreset(const std::filesystem::path& path) const
{
    writeJsonFile(path, presetFromOptions(currentOptions(), path));
}

void ViewerSession::saveScreenshot(const std::filesystem::path& path, glm::ivec2 viewSize,
                                   int multiplier) const
{
    if (multiplier < 1 || multiplier > 8)
        throw Error("screenshot multiplier " + std::to_string(multiplier) + ": expected 1 to 8");
    checkOutputPath(path, {".png"}, "screenshot");
    const glm::ivec2 size = viewSize * multiplier;
    render::RenderSettings settings = scene_->settings;
    settings.size = size;
    const io::Image image = rayCaster_->render(camera_, settings);
    std::filesystem::path sidecar = path;
    sidecar.replace_extension(".json");
    nlohmann::json facts;
    facts["image"] = path.filename().string();
    facts["size"] = {size.x, size.y};
    facts["multiplier"] = multiplier;
    facts["clipping"] = clipEnabled_;
    facts["crosshair_mm"] = {crosshairWorld.x, crosshairWorld.y, crosshairWorld.z};
    facts["scene"] = presetFromOptions(currentOptions(), sidecar);
    io::writePng(image, path);
    writeJsonFile(sidecar, facts);
}

io::Image ViewerSession::render3D(glm::ivec2 size, bool interacting) const
{
    render::RenderSettings settings = scene_->settings;
    settings.size = glm::max(size, glm::ivec2(1));
    if (interacting) settings.stepVoxels *= 2.0f;
    const auto start = Clock::now();
    io::Image image = rayCaster_->render(camera_, settings);
    lastFrameMs_ = 1000.0 * secondsSince(start);
    return image;
}

// The worker -------------------------------------------------------------------------------------

void ViewerSession::submit(const std::string& kind, Work work)
{
    // A new scene makes every other request about the old one moot.
    if (kind == "preset") pending_.clear();
    work.sceneVersion = sceneVersion_;
    pending_[kind] = std::move(work);
    if (!running_.valid()) startNext();
}

void ViewerSession::startNext()
{
    if (pending_.empty()) return;
    auto next = pending_.find("preset");
    if (next == pending_.end()) next = pending_.begin();
    runningKind_ = next->first;
    Work work = std::move(next->second);
    pending_.erase(next);
    runningLabel_ = work.label;
    runningRollback_ = std::move(work.rollback);
    runningSceneVersion_ = work.sceneVersion;
    runningSince_ = Clock::now();
    running_ = std::async(std::launch::async, [run = std::move(work.run)]() -> Result {
        try {
            return {run(), ""};
        } catch (const std::exception& e) {
            return {nullptr, e.what()};
        }
    });
}

double ViewerSession::busySeconds() const
{
    return running_.valid() ? secondsSince(runningSince_) : 0.0;
}

bool ViewerSession::poll()
{
    if (!running_.valid()) {
        startNext();
        return false;
    }
    if (running_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return false;
    Result result = running_.get();
    const bool current = runningSceneVersion_ == sceneVersion_;
    // Cleared before applying: applying may start the next build.
    const Apply rollback = std::move(runningRollback_);
    runningKind_.clear();
    runningLabel_.clear();
    runningRollback_ = nullptr;
    lastError_.clear();
    try {
        if (!result.error.empty()) {
            lastError_ = result.error;
            std::fprintf(stderr, "volclip: warning: %s\n", result.error.c_str());
            if (current && rollback) rollback(*this);
        } else if (current) {
            result.apply(*this); // results for a scene since replaced are dropped
        }
    } catch (const std::exception& e) { // an upload the GPU refuses: the old state stays
        lastError_ = e.what();
        std::fprintf(stderr, "volclip: warning: %s\n", e.what());
        if (current && rollback) rollback(*this);
    }
    if (!running_.valid()) startNext();
    return true;
}

void ViewerSession::waitIdle()
{
    while (busy()) {
        if (running_.valid()) running_.wait();
        poll();
    }
}

} // namespace volclip::app
