#include "volclip/reference/ReferenceRenderer.h"

#include "volclip/core/Error.h"
#include "volclip/core/ParallelFor.h"
#include "volclip/render/ClipTransforms.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RayMeshIntersector.h"
#include "volclip/render/Trilinear.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

namespace volclip::reference {

namespace {

constexpr int kTransferTableSize = 1024; // as the GPU ray caster's table

/// Trilinear sample of the normalized stored intensity at a voxel position, GL_LINEAR style.
class Sampler {
public:
    explicit Sampler(const io::Volume& volume) : volume_(volume), dims_(volume.grid.dims) {}

    float operator()(const glm::vec3& voxel) const
    {
        const auto texel = [&](const glm::ivec3& index) { // GL_CLAMP_TO_EDGE
            const glm::ivec3 i = glm::clamp(index, glm::ivec3(0), dims_ - 1);
            return float(volume_.stored[volume_.grid.index(i.x, i.y, i.z)]);
        };
        return render::trilinearAt(voxel, texel) / 65535.0f;
    }

private:
    const io::Volume& volume_;
    glm::ivec3 dims_;
};

/// Per-ray clip visibility with the GPU's rules: crossings at or before t flip a depth object's
/// inside state; voxel objects sample their clip volume like GL_NEAREST / GL_LINEAR with a zero
/// border, only inside the box of their inside voxels; the region is the CSG combination; probe
/// keeps it, cut removes it. It also tracks the latest crossing for clip-surface shading.
class ClipEvaluator {
public:
    ClipEvaluator(const render::ClipSet& clips, const io::Grid& volumeGrid,
                  const render::OrbitCamera& camera, const render::RayGeometry& geometry,
                  ReferenceClipping clipping)
        : clips_(&clips), size_(geometry.size)
    {
        const glm::dvec3 eyeWorld = camera.eyeWorld();
        for (const render::ClipObject& object : clips.objects) {
            Object o;
            const render::ClipObjectTransforms transforms =
                render::clipObjectTransforms(object, volumeGrid);
            o.objectFromVoxel = transforms.objectFromVoxel;
            o.worldNormalFromObject =
                glm::transpose(glm::inverse(glm::dmat3(object.worldFromObject)));
            o.clipFromObject = geometry.clipFromWorld * object.worldFromObject;
            o.exact = object.mesh && (render::isDepthTechnique(object.technique) ||
                                      clipping == ReferenceClipping::ExactMeshes);
            if (o.exact) {
                o.intersector = std::make_shared<render::RayMeshIntersector>(*object.mesh);
                o.eyeObject = glm::dvec3(transforms.objectFromWorld * glm::dvec4(eyeWorld, 1.0));
                o.eyeInside = o.intersector->contains(o.eyeObject);
            } else {
                VOLCLIP_CHECK(object.volume != nullptr);
                const render::ClipVolume& volume = *object.volume;
                o.clipTextureFromVoxel = transforms.clipTextureFromVoxel;
                o.worldGradientFromTexture = transforms.worldGradientFromTexture;
                o.nearest = render::clipTechniqueTraits(object.technique).nearestLookup;
                render::clipVolumeInsideBox(volume, o.insideLow, o.insideHigh);
                o.shadeSurface = clips.surfaceShadingVoxels > 0.0f;
            }
            objects_.push_back(std::move(o));
        }
    }

    /// Start the ray of pixel (x, y), rows from the top: find every crossing of the exact
    /// objects, and the voxel objects' boxes.
    void begin(const render::VoxelRay& ray, int x, int y)
    {
        pixel_ = {double(x) + 0.5, double(size_.y - y) - 0.5};
        state_.resize(objects_.size());
        lastT_ = -1e30;
        lastNormal_ = glm::vec3(0.0f);
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            const Object& o = objects_[i];
            State& s = state_[i];
            s.next = 0;
            s.hits.clear();
            s.boxIn = 1e30f;
            s.boxOut = -1e30f;
            if (!o.exact) {
                const glm::vec3 origin =
                    glm::vec3(o.clipTextureFromVoxel * glm::vec4(ray.originVoxel, 1.0f));
                const glm::vec3 direction = glm::mat3(o.clipTextureFromVoxel) * ray.directionVoxel;
                const glm::vec3 t0 = (o.insideLow - origin) / direction;
                const glm::vec3 t1 = (o.insideHigh - origin) / direction;
                const glm::vec3 tMin = glm::min(t0, t1);
                const glm::vec3 tMax = glm::max(t0, t1);
                const float tIn = std::max({tMin.x, tMin.y, tMin.z});
                const float tOut = std::min({tMax.x, tMax.y, tMax.z});
                if (tIn < tOut && glm::all(glm::lessThan(o.insideLow, o.insideHigh))) {
                    s.boxIn = tIn;
                    s.boxOut = tOut;
                }
                continue;
            }
            const glm::dvec3 origin =
                glm::dvec3(o.objectFromVoxel * glm::dvec4(glm::dvec3(ray.originVoxel), 1.0));
            const glm::dvec3 direction =
                glm::dmat3(o.objectFromVoxel) * glm::dvec3(ray.directionVoxel);
            // From the eye on: surfaces between the eye and the near plane flip the parity
            // before the first sample, as the GPU's unclipped depth layers do.
            const double tEye =
                glm::dot(o.eyeObject - origin, direction) / glm::dot(direction, direction);
            o.intersector->intersectWithNormals(origin, direction, std::min(tEye, 0.0), 1e30,
                                                s.hits);
            s.inside = o.eyeInside;
        }
    }

    /// Pass every crossing at or before t; `overlay(normal, wire)` is called for each crossing
    /// inside [tEnter, tExit), with the wireframe coverage of the triangle crossed when the
    /// overlay is a wireframe.
    template <class Overlay>
    void advance(float t, const render::VoxelRay& ray, const Overlay& overlay)
    {
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            if (!objects_[i].exact) continue;
            State& s = state_[i];
            while (s.next < s.hits.size() && float(s.hits[s.next].t) <= t) {
                const float crossing = float(s.hits[s.next].t);
                const glm::vec3 normal = glm::vec3(
                    glm::normalize(objects_[i].worldNormalFromObject * s.hits[s.next].normal));
                if (crossing > lastT_) {
                    lastT_ = crossing;
                    lastNormal_ = normal;
                }
                if (crossing >= ray.tEnter && crossing < ray.tExit) {
                    double wire = 0.0;
                    if (clips_->overlayWireframe && clips_->overlayOpacity > 0.0f) {
                        glm::dvec3 corners[3];
                        objects_[i].intersector->corners(s.hits[s.next].triangle, corners);
                        wire = render::wireCoverage(objects_[i].clipFromObject, size_, corners,
                                                    pixel_);
                    }
                    overlay(normal, float(wire));
                }
                s.inside = !s.inside;
                ++s.next;
            }
        }
    }

    bool visible(float t, const glm::vec3& voxel) const
    {
        bool region = false;
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            const bool inside = insideObject(i, t, voxel);
            if (i == 0) {
                region = inside;
                continue;
            }
            switch (clips_->objects[i].operation) {
            case render::ClipOperation::Union: region = region || inside; break;
            case render::ClipOperation::Intersection: region = region && inside; break;
            case render::ClipOperation::Difference: region = region && !inside; break;
            }
        }
        return (clips_->mode == render::ClipMode::Probe) == region;
    }

    /// As the GPU's enteredSurfaceNormal: the latest crossing after tBefore, else the gradient
    /// of the voxel object whose box holds t; zero when there is none.
    glm::vec3 enteredSurfaceNormal(float tBefore, float t, const glm::vec3& voxel) const
    {
        if (lastT_ > tBefore) return lastNormal_;
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            const State& s = state_[i];
            if (objects_[i].exact) continue;
            if (t >= s.boxIn && t < s.boxOut) return volumeNormal(i, voxel);
        }
        return glm::vec3(0.0f);
    }
    float lastCrossing() const { return lastT_; }

private:
    struct Object {
        glm::dmat4 objectFromVoxel{1.0};
        glm::dmat3 worldNormalFromObject{1.0};
        glm::dmat4 clipFromObject{1.0};
        bool exact = false;
        std::shared_ptr<render::RayMeshIntersector> intersector;
        glm::dvec3 eyeObject{0.0};
        bool eyeInside = false;
        glm::mat4 clipTextureFromVoxel{1.0f};
        glm::mat3 worldGradientFromTexture{1.0f};
        glm::vec3 insideLow{1.0f};
        glm::vec3 insideHigh{0.0f};
        bool nearest = false;
        bool shadeSurface = false; // clip-surface shading: the clip volume's gradient
    };
    struct State {
        std::vector<render::RayMeshIntersector::Hit> hits;
        std::size_t next = 0;
        bool inside = false;
        float boxIn = 1e30f;
        float boxOut = -1e30f;
    };

    float lookup(std::size_t i, const glm::vec3& coordinate) const
    {
        return lookup(i, coordinate, objects_[i].nearest);
    }
    float lookup(std::size_t i, const glm::vec3& coordinate, bool nearest) const
    {
        return render::clipVolumeAt(*clips_->objects[i].volume, coordinate, nearest);
    }

    glm::vec3 volumeNormal(std::size_t i, const glm::vec3& voxel) const
    {
        const Object& o = objects_[i];
        if (!o.shadeSurface) return glm::vec3(0.0f);
        const glm::vec3 coordinate = glm::vec3(o.clipTextureFromVoxel * glm::vec4(voxel, 1.0f));
        // As clip.glsl: central differences of the trilinear clip volume.
        return o.worldGradientFromTexture *
               render::clipVolumeGradient(*clips_->objects[i].volume, coordinate);
    }

    bool insideObject(std::size_t i, float t, const glm::vec3& voxel) const
    {
        const Object& o = objects_[i];
        if (o.exact) return state_[i].inside;
        const State& s = state_[i];
        if (!(t >= s.boxIn && t < s.boxOut)) return false;
        return lookup(i, glm::vec3(o.clipTextureFromVoxel * glm::vec4(voxel, 1.0f))) > 0.5f;
    }

    const render::ClipSet* clips_;
    glm::ivec2 size_;
    glm::dvec2 pixel_{0.0}; // window position of the ray's pixel centre
    std::vector<Object> objects_;
    std::vector<State> state_;
    float lastT_ = -1e30f;
    glm::vec3 lastNormal_{0.0f};
};

glm::vec3 shade(const glm::vec3& colour, const glm::vec3& gradient, const glm::vec3& direction,
                const render::Lighting& light)
{
    const float magnitude = glm::length(gradient);
    const float facing =
        magnitude > 1e-12f ? std::abs(glm::dot(gradient / magnitude, direction)) : 1.0f;
    return colour * (light.ambient + light.diffuse * facing) +
           glm::vec3(light.specular * std::pow(facing, light.shininess));
}

std::uint8_t toByte(float value)
{
    return std::uint8_t(std::lround(std::clamp(value, 0.0f, 1.0f) * 255.0f));
}

/// The reference's stages, as the GPU ray caster's list (render/src RayCaster.cpp): tags,
/// fading and clip objects (ClipEvaluator above), each made once per picture from its input
/// and off when that is empty. A new stage of the ray caster has its class here and its call in
/// Picture::classified (a sample's colour) or Picture::march (the ray).

/// Tags (TagStage): each sample's tag picks its transfer table, corrected for the step.
class TagClasses {
public:
    TagClasses(const RenderInputs& in, bool mip) : tags_(in.tags), on_(!in.tags.empty() && !mip)
    {
        if (!on_) return;
        VOLCLIP_CHECK(tags_.tags->grid.dims == in.volume.grid.dims);
        for (const render::TransferTable& row :
             render::bakeTagTables(in.tf, tags_, kTransferTableSize).rows)
            tables_.push_back(render::correctedForStep(row, in.settings.stepVoxels));
        mapping_ = tables_[0].coordinateMapping(in.volume.scale, in.volume.offset);
    }
    bool on() const { return on_; }

    /// The colour of the sample at `voxel` by its tag's table; none where the sample is
    /// clipped away (`visible` false) and its tag is clipped too.
    std::optional<glm::vec4> classify(const Sampler& sample, const glm::vec3& voxel,
                                      bool visible) const
    {
        const std::uint16_t tag = render::tagAt(*tags_.tags, voxel, tags_.smoothBoundaries);
        if (!visible && tags_.style(tag).clipped) return std::nullopt;
        return tables_[tag].lookupAt(double(sample(voxel) * float(mapping_.x) + float(mapping_.y)));
    }

private:
    const render::TagSet& tags_;
    bool on_;
    std::vector<render::TransferTable> tables_;
    glm::dvec2 mapping_{0.0};
};

/// Fading (FadeStage): each sample's opacity scaled by the fade field's weight.
class FadeWeights {
public:
    FadeWeights(const RenderInputs& in, bool mip)
        : fade_(in.fade), on_(!in.fade.empty() && !mip),
          // In float, as the GPU's uniform.
          fadeFromVoxel_(on_ ? glm::mat4(render::fadeTextureFromVoxel(in.fade, in.volume.grid))
                             : glm::mat4(1.0f))
    {
    }
    bool on() const { return on_; }
    float weight(const glm::vec3& voxel) const
    {
        return render::fadeWeightAt(fade_, glm::vec3(fadeFromVoxel_ * glm::vec4(voxel, 1.0f)));
    }

private:
    const render::FadeField& fade_;
    bool on_;
    glm::mat4 fadeFromVoxel_;
};

/// Overlays (OverlayStage): each overlay's colour at a sample, those of one mode together, later
/// ones over earlier ones.
class OverlayColours {
public:
    OverlayColours(const RenderInputs& in, bool mip)
        : overlays_(in.overlays), on_(!in.overlays.empty() && !mip)
    {
        // In float, as the GPU's uniforms.
        for (const render::Overlay& overlay : overlays_.overlays)
            overlayFromVoxel_.push_back(glm::mat4(
                render::overlayVoxelFromVolumeVoxel(overlay.volume->grid, in.volume.grid)));
    }
    /// Some overlay of `mode` is shown.
    bool any(render::OverlayMode mode) const
    {
        return on_ && std::any_of(overlays_.overlays.begin(), overlays_.overlays.end(),
                                  [&](const render::Overlay& o) { return o.mode == mode; });
    }
    /// Some overlay of `mode` is left whole by the clip objects.
    bool anyUnclipped(render::OverlayMode mode) const
    {
        return on_ &&
               std::any_of(overlays_.overlays.begin(), overlays_.overlays.end(),
                           [&](const render::Overlay& o) { return o.mode == mode && !o.clipped; });
    }
    /// The overlays of `mode` at a sample `step` voxels long, premultiplied; `onlyUnclipped`:
    /// the sample is clipped away.
    glm::vec4 at(const glm::vec3& voxel, float step, bool onlyUnclipped,
                 render::OverlayMode mode) const
    {
        glm::vec4 sum(0.0f);
        if (!on_) return sum;
        for (std::size_t i = 0; i < overlays_.overlays.size(); ++i) {
            const render::Overlay& overlay = overlays_.overlays[i];
            if (overlay.mode != mode || (onlyUnclipped && overlay.clipped)) continue;
            const render::OverlaySample sample = render::overlaySampleAt(
                *overlay.volume, glm::vec3(overlayFromVoxel_[i] * glm::vec4(voxel, 1.0f)));
            if (!sample.valid) continue;
            const glm::vec4 colour = render::overlayColour(overlay, sample.value);
            if (!(colour.a > 0.0f)) continue;
            const float alpha = render::overlayStepAlpha(colour.a, step);
            sum = glm::vec4(glm::vec3(colour) * alpha, alpha) + (1.0f - alpha) * sum;
        }
        return sum;
    }

private:
    const render::OverlaySet& overlays_;
    bool on_;
    std::vector<glm::mat4> overlayFromVoxel_;
};

/// Where `ray` enters the box of voxel faces of a `dims` grid (its ray parameter).
float boxEntry(const render::VoxelRay& ray, glm::ivec3 dims)
{
    float entry = -1e30f;
    for (int axis = 0; axis < 3; ++axis) {
        if (std::abs(ray.directionVoxel[axis]) < 1e-12f) continue;
        const float t0 = (-0.5f - ray.originVoxel[axis]) / ray.directionVoxel[axis];
        const float t1 =
            (float(dims[axis]) - 0.5f - ray.originVoxel[axis]) / ray.directionVoxel[axis];
        entry = std::max(entry, std::min(t0, t1));
    }
    return std::max(entry, 0.0f); // an eye inside the box: from the eye
}

/// One picture of the reference: the GPU ray caster's core march with its stages, per pixel.
class Picture {
public:
    explicit Picture(const RenderInputs& in)
        : in_(in), mip_(in.tf.mode == render::RenderMode::MaximumIntensity),
          step_(in.settings.stepVoxels),
          table_(render::correctedForStep(render::bakeTransferFunction(in.tf, kTransferTableSize),
                                          mip_ ? 1.0f : step_)),
          geometry_(geometryOf(in)), sample_(in.volume), tags_(in, mip_), fade_(in, mip_),
          overlays_(in, mip_),
          clipPrototype_(in.clips, in.volume.grid, in.camera, geometry_, in.clipping)
    {
        const glm::dvec2 mapping = table_.coordinateMapping(in.volume.scale, in.volume.offset);
        transferScale_ = float(mapping.x);
        transferOffset_ = float(mapping.y);
    }

    /// Built once (meshes' hierarchies); each row works on its own copy of the per-ray state.
    const ClipEvaluator& clipPrototype() const { return clipPrototype_; }

    /// The colour and opacity of pixel (x, y)'s ray, rows from the top; with `pick`, only its
    /// first sample that adds to the picture is noted there.
    glm::vec4 pixel(int x, int y, ClipEvaluator& clip, RayPick* pick) const
    {
        const render::VoxelRay ray = geometry_.ray(x, y);
        if (!ray.hitsVolume()) return glm::vec4(in_.settings.background, 0.0f);
        if (!in_.clips.empty()) clip.begin(ray, x, y);
        if (mip_) return marchMaximum(ray, clip, pick);
        const glm::vec4 anatomy = march(ray, clip, pick, false);
        if (pick || !overlays_.any(render::OverlayMode::OnTop)) return anatomy;
        // The overlays shown on top: their own march, over the anatomy's picture.
        if (!in_.clips.empty()) clip.begin(ray, x, y);
        const glm::vec4 onTop = march(ray, clip, nullptr, true);
        return glm::vec4(glm::vec3(onTop) + (1.0f - onTop.a) * glm::vec3(anatomy),
                         onTop.a + (1.0f - onTop.a) * anatomy.a);
    }

private:
    static render::RayGeometry geometryOf(const RenderInputs& in)
    {
        render::RayGeometry geometry =
            render::RayGeometry::make(in.volume.grid, in.camera, in.settings.size);
        geometry.planesVoxel = render::voxelPlanes(in.clips.planes, in.volume.grid);
        return geometry;
    }

    glm::vec4 classify(float normalized) const
    {
        return table_.lookupAt(double(normalized * transferScale_ + transferOffset_));
    }

    /// A sample's colour and opacity from the stages that classify it; none where it does not
    /// show (clipped away).
    std::optional<glm::vec4> classified(const glm::vec3& voxel, bool visible) const
    {
        std::optional<glm::vec4> c;
        if (!visible && !tags_.on()) return c;
        if (tags_.on()) {
            c = tags_.classify(sample_, voxel, visible);
            if (!c) return c;
        } else {
            c = classify(sample_(voxel));
        }
        if (fade_.on()) c->a *= fade_.weight(voxel);
        return c;
    }

    void notePick(RayPick& pick, const render::VoxelRay& ray, const glm::vec3& voxel) const
    {
        const io::Grid& grid = in_.volume.grid;
        pick.hit = true;
        pick.voxel = glm::dvec3(voxel);
        pick.worldMm = glm::dvec3(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
        // The volume box's own entry: tEnter is past any clip plane already.
        const glm::dvec3 entry(ray.originVoxel + boxEntry(ray, grid.dims) * ray.directionVoxel);
        pick.depthMm =
            glm::length(pick.worldMm - glm::dvec3(grid.worldFromVoxel * glm::dvec4(entry, 1.0)));
    }

    /// Maximum intensity projection: the maximum of the visible samples, classified once.
    glm::vec4 marchMaximum(const render::VoxelRay& ray, ClipEvaluator& clip, RayPick* pick) const
    {
        const bool hasClip = !in_.clips.empty();
        float maximum = 0.0f;
        for (int k = 0;; ++k) {
            const float t = ray.tEnter + (float(k) + 0.5f) * step_;
            if (!(t < ray.tExit)) break;
            const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
            if (hasClip) {
                clip.advance(t, ray, [](const glm::vec3&, float) {});
                if (!clip.visible(t, voxel)) continue;
            }
            const float value = sample_(voxel);
            if (pick && (!pick->hit || value > maximum)) notePick(*pick, ray, voxel);
            maximum = std::max(maximum, value);
        }
        const glm::vec4 c = classify(maximum);
        // A maximum the transfer function leaves out shows only background.
        if (pick && !(c.a > 0.0f)) pick->hit = false;
        return glm::vec4(glm::vec3(c) * c.a + (1.0f - c.a) * in_.settings.background, c.a);
    }

    /// A sample's colour lit by the volume gradient, or by `surfaceNormal` as long as it lies
    /// within clip-surface shading's depth behind the surface at `surfaceT`.
    glm::vec3 shaded(const glm::vec3& colour, float t, const glm::vec3& voxel,
                     const render::VoxelRay& ray, float surfaceT,
                     const glm::vec3& surfaceNormal) const
    {
        if (!in_.settings.shading) return colour;
        glm::vec3 normal = surfaceNormal;
        if (!(t - surfaceT < in_.clips.surfaceShadingVoxels)) {
            const glm::vec3 gradientVoxel =
                0.5f *
                glm::vec3(sample_(voxel + glm::vec3(1, 0, 0)) - sample_(voxel - glm::vec3(1, 0, 0)),
                          sample_(voxel + glm::vec3(0, 1, 0)) - sample_(voxel - glm::vec3(0, 1, 0)),
                          sample_(voxel + glm::vec3(0, 0, 1)) -
                              sample_(voxel - glm::vec3(0, 0, 1)));
            normal = geometry_.worldGradientFromVoxelGradient * gradientVoxel;
        }
        return shade(colour, normal, ray.directionWorld, in_.settings.lighting);
    }

    /// Front-to-back compositing of the visible samples, with the clip-surface overlay at
    /// crossings and clip-surface shading behind them. `overlayPass`: the overlays shown on top
    /// alone, premultiplied, without the background.
    glm::vec4 march(const render::VoxelRay& ray, ClipEvaluator& clip, RayPick* pick,
                    bool overlayPass) const
    {
        const render::OverlayMode overlayMode =
            overlayPass ? render::OverlayMode::OnTop : render::OverlayMode::Blend;
        const bool exempt = (!overlayPass && tags_.on()) || overlays_.anyUnclipped(overlayMode);
        const render::ClipSet& clips = in_.clips;
        const render::RenderSettings& settings = in_.settings;
        const bool hasClip = !clips.empty();
        glm::vec4 accumulated(0.0f);
        const auto composite = [&](const glm::vec3& c, float alpha) {
            const float weight = (1.0f - accumulated.a) * alpha;
            accumulated += glm::vec4(weight * c, weight);
        };
        const auto overlay = [&](const glm::vec3& normal, float wire) {
            if (overlayPass) return; // drawn once, by the anatomy's march
            const float opacity = clips.overlayOpacity * (clips.overlayWireframe ? wire : 1.0f);
            if (opacity > 0.0f)
                composite(shade(clips.overlayColour, normal, ray.directionWorld, settings.lighting),
                          opacity);
        };
        bool wasVisible = true;
        float tInvisible = ray.tEnter;
        float surfaceT = -1e30f;
        glm::vec3 surfaceNormal(0.0f);
        for (int k = 0;; ++k) {
            const float t = ray.tEnter + (float(k) + 0.5f) * step_;
            if (!(t < ray.tExit)) break;
            const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
            bool visible = true;
            if (hasClip) {
                clip.advance(t, ray, overlay);
                if (accumulated.a >= settings.earlyTerminationAlpha) break;
                visible = clip.visible(t, voxel);
                if (!visible) {
                    wasVisible = false;
                    tInvisible = t;
                    if (!exempt) continue;
                } else {
                    if (!wasVisible && clips.surfaceShadingVoxels > 0.0f) {
                        surfaceNormal = clip.enteredSurfaceNormal(tInvisible, t, voxel);
                        surfaceT = std::max(clip.lastCrossing(), tInvisible);
                        if (surfaceNormal == glm::vec3(0.0f)) surfaceT = -1e30f;
                    }
                    wasVisible = true;
                }
            }
            std::optional<glm::vec4> c = overlayPass ? std::nullopt : classified(voxel, visible);
            glm::vec4 sample = c ? *c : glm::vec4(0.0f);
            if (sample.a > 0.0f)
                sample = glm::vec4(
                    shaded(glm::vec3(sample), t, voxel, ray, surfaceT, surfaceNormal), sample.a);
            const glm::vec4 overlays = overlays_.at(voxel, step_, !visible, overlayMode);
            if (overlays.a > 0.0f)
                sample = render::sampleOver(glm::vec4(glm::vec3(overlays) / overlays.a, overlays.a),
                                            sample);
            if (!(sample.a > 0.0f)) continue;
            if (pick) {
                notePick(*pick, ray, voxel);
                break;
            }
            composite(glm::vec3(sample), sample.a);
            if (accumulated.a >= settings.earlyTerminationAlpha) break;
        }
        if (overlayPass) return accumulated;
        return glm::vec4(glm::vec3(accumulated) + (1.0f - accumulated.a) * settings.background,
                         accumulated.a);
    }

    const RenderInputs& in_;
    bool mip_;
    float step_;
    render::TransferTable table_;
    render::RayGeometry geometry_;
    Sampler sample_;
    float transferScale_ = 1.0f;
    float transferOffset_ = 0.0f;
    TagClasses tags_;
    FadeWeights fade_;
    OverlayColours overlays_;
    ClipEvaluator clipPrototype_;
};

/// Every pixel into an image, or with `pick`, only `pick->pixel`, noting its first sample that
/// adds to the picture.
io::Image renderOrPick(const RenderInputs& in, RayPick* pick)
{
    const Picture picture(in);
    const glm::ivec2 size = in.settings.size;
    io::Image image = pick ? io::Image() : io::Image(size.x, size.y);
    const auto renderRow = [&](int y) {
        ClipEvaluator clip = picture.clipPrototype();
        const int xBegin = pick ? pick->pixel.x : 0;
        const int xEnd = pick ? pick->pixel.x + 1 : size.x;
        for (int x = xBegin; x < xEnd; ++x) {
            const glm::vec4 colour = picture.pixel(x, y, clip, pick);
            if (pick) continue;
            std::uint8_t* pixel = image.pixel(x, y);
            pixel[0] = toByte(colour.r);
            pixel[1] = toByte(colour.g);
            pixel[2] = toByte(colour.b);
            pixel[3] = in.settings.opacityInAlpha ? toByte(colour.a) : 255;
        }
    };
    if (pick) {
        renderRow(pick->pixel.y);
        return image;
    }
    // Rows are independent; split them over the cores (the reference must stay quick in tests).
    parallelForChunks(size.y, 1, [&](int begin, int end) {
        for (int y = begin; y < end; ++y) renderRow(y);
    });
    return image;
}

} // namespace

io::Image renderReference(const RenderInputs& inputs)
{
    return renderOrPick(inputs, nullptr);
}

RayPick pickReference(const RenderInputs& inputs, glm::ivec2 pixel)
{
    RayPick pick;
    pick.pixel = pixel;
    const glm::ivec2 size = inputs.settings.size;
    if (pixel.x < 0 || pixel.y < 0 || pixel.x >= size.x || pixel.y >= size.y) return pick;
    renderOrPick(inputs, &pick);
    return pick;
}

} // namespace volclip::reference
