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
                o.nearest = object.technique == render::ClipTechnique::VoxelBinary;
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

} // namespace

io::Image renderReference(const io::Volume& volume, const render::TransferFunction& tf,
                          const render::OrbitCamera& camera, const render::RenderSettings& settings)
{
    return renderReference(volume, tf, camera, settings, render::ClipSet{});
}

io::Image renderReference(const io::Volume& volume, const render::TransferFunction& tf,
                          const render::OrbitCamera& camera, const render::RenderSettings& settings,
                          const render::ClipSet& clips, ReferenceClipping clipping)
{
    return renderReference(volume, tf, camera, settings, clips, render::TagSet{}, clipping);
}

io::Image renderReference(const io::Volume& volume, const render::TransferFunction& tf,
                          const render::OrbitCamera& camera, const render::RenderSettings& settings,
                          const render::ClipSet& clips, const render::TagSet& tags,
                          ReferenceClipping clipping)
{
    return renderReference(volume, tf, camera, settings, clips, tags, render::FadeField{},
                           clipping);
}

namespace {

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

/// The renderer itself: every pixel into an image, or with `pick`, only `pick->pixel`, noting
/// its first sample that adds to the picture.
io::Image renderOrPick(const io::Volume& volume, const render::TransferFunction& tf,
                       const render::OrbitCamera& camera, const render::RenderSettings& settings,
                       const render::ClipSet& clips, const render::TagSet& tags,
                       const render::FadeField& fade, ReferenceClipping clipping, RayPick* pick)
{
    const bool mip = tf.mode == render::RenderMode::MaximumIntensity;
    const bool tagged = !tags.empty() && !mip;
    if (tagged) VOLCLIP_CHECK(tags.tags->grid.dims == volume.grid.dims);
    std::vector<render::TransferTable> tagTables;
    if (tagged)
        for (const render::TransferTable& row :
             render::bakeTagTables(tf, tags, kTransferTableSize).rows)
            tagTables.push_back(render::correctedForStep(row, settings.stepVoxels));
    const glm::dvec2 tagMapping =
        tagged ? tagTables[0].coordinateMapping(volume.scale, volume.offset) : glm::dvec2(0.0);
    const float step = settings.stepVoxels;
    const render::TransferTable table = render::correctedForStep(
        render::bakeTransferFunction(tf, kTransferTableSize), mip ? 1.0f : step);
    render::RayGeometry geometry = render::RayGeometry::make(volume.grid, camera, settings.size);
    geometry.planesVoxel = render::voxelPlanes(clips.planes, volume.grid);
    const Sampler sample(volume);
    const glm::dvec2 mapping = table.coordinateMapping(volume.scale, volume.offset);
    const float transferScale = float(mapping.x);
    const float transferOffset = float(mapping.y);
    const auto classify = [&](float normalized) {
        return table.lookupAt(double(normalized * transferScale + transferOffset));
    };
    const glm::vec3 background = settings.background;
    const bool faded = !fade.empty() && !mip;
    // In float, as the GPU's uniform.
    const glm::mat4 fadeFromVoxel =
        faded ? glm::mat4(render::fadeTextureFromVoxel(fade, volume.grid)) : glm::mat4(1.0f);

    io::Image image = pick ? io::Image() : io::Image(settings.size.x, settings.size.y);
    const bool hasClip = !clips.empty();
    // Built once (meshes' hierarchies); each row works on its own copy of the per-ray state.
    const ClipEvaluator clipPrototype(clips, volume.grid, camera, geometry, clipping);
    const auto renderRow = [&](int y) {
        ClipEvaluator clip = clipPrototype;
        const int xBegin = pick ? pick->pixel.x : 0;
        const int xEnd = pick ? pick->pixel.x + 1 : settings.size.x;
        for (int x = xBegin; x < xEnd; ++x) {
            const render::VoxelRay ray = geometry.ray(x, y);
            const auto notePick = [&](const glm::vec3& voxel) {
                pick->hit = true;
                pick->voxel = glm::dvec3(voxel);
                pick->worldMm = glm::dvec3(volume.grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
                // The volume box's own entry: tEnter is past any clip plane already.
                const glm::dvec3 entry(ray.originVoxel +
                                       boxEntry(ray, volume.grid.dims) * ray.directionVoxel);
                pick->depthMm = glm::length(pick->worldMm - glm::dvec3(volume.grid.worldFromVoxel *
                                                                       glm::dvec4(entry, 1.0)));
            };
            glm::vec3 colour = background;
            float pixelOpacity = 0.0f; // alpha, when settings.opacityInAlpha
            if (ray.hitsVolume()) {
                if (hasClip) clip.begin(ray, x, y);
                if (mip) {
                    float maximum = 0.0f;
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
                        if (!(t < ray.tExit)) break;
                        const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
                        if (hasClip) {
                            clip.advance(t, ray, [](const glm::vec3&, float) {});
                            if (!clip.visible(t, voxel)) continue;
                        }
                        const float value = sample(voxel);
                        if (pick && (!pick->hit || value > maximum)) notePick(voxel);
                        maximum = std::max(maximum, value);
                    }
                    const glm::vec4 c = classify(maximum);
                    // A maximum the transfer function leaves out shows only background.
                    if (pick && !(c.a > 0.0f)) pick->hit = false;
                    colour = glm::vec3(c) * c.a + (1.0f - c.a) * background;
                    pixelOpacity = c.a;
                } else {
                    glm::vec4 accumulated(0.0f);
                    const auto composite = [&](const glm::vec3& c, float alpha) {
                        const float weight = (1.0f - accumulated.a) * alpha;
                        accumulated += glm::vec4(weight * c, weight);
                    };
                    const auto overlay = [&](const glm::vec3& normal, float wire) {
                        const float opacity =
                            clips.overlayOpacity * (clips.overlayWireframe ? wire : 1.0f);
                        if (opacity > 0.0f)
                            composite(shade(clips.overlayColour, normal, ray.directionWorld,
                                            settings.lighting),
                                      opacity);
                    };
                    bool wasVisible = true;
                    float tInvisible = ray.tEnter;
                    float surfaceT = -1e30f;
                    glm::vec3 surfaceNormal(0.0f);
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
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
                                if (!tagged) continue;
                            } else {
                                if (!wasVisible && clips.surfaceShadingVoxels > 0.0f) {
                                    surfaceNormal = clip.enteredSurfaceNormal(tInvisible, t, voxel);
                                    surfaceT = std::max(clip.lastCrossing(), tInvisible);
                                    if (surfaceNormal == glm::vec3(0.0f)) surfaceT = -1e30f;
                                }
                                wasVisible = true;
                            }
                        }
                        glm::vec4 c;
                        if (tagged) {
                            const std::uint16_t tag =
                                render::tagAt(*tags.tags, voxel, tags.smoothBoundaries);
                            // Clipped away: only tags that clip objects leave alone show.
                            if (!visible && tags.style(tag).clipped) continue;
                            c = tagTables[tag].lookupAt(
                                double(sample(voxel) * float(tagMapping.x) + float(tagMapping.y)));
                        } else {
                            c = classify(sample(voxel));
                        }
                        if (faded)
                            c.a *= render::fadeWeightAt(
                                fade, glm::vec3(fadeFromVoxel * glm::vec4(voxel, 1.0f)));
                        if (!(c.a > 0.0f)) continue;
                        if (pick) {
                            notePick(voxel);
                            break;
                        }
                        glm::vec3 sampleColour(c);
                        if (settings.shading) {
                            glm::vec3 normal = surfaceNormal;
                            if (!(t - surfaceT < clips.surfaceShadingVoxels)) {
                                const glm::vec3 gradientVoxel =
                                    0.5f * glm::vec3(sample(voxel + glm::vec3(1, 0, 0)) -
                                                         sample(voxel - glm::vec3(1, 0, 0)),
                                                     sample(voxel + glm::vec3(0, 1, 0)) -
                                                         sample(voxel - glm::vec3(0, 1, 0)),
                                                     sample(voxel + glm::vec3(0, 0, 1)) -
                                                         sample(voxel - glm::vec3(0, 0, 1)));
                                normal = geometry.worldGradientFromVoxelGradient * gradientVoxel;
                            }
                            sampleColour =
                                shade(sampleColour, normal, ray.directionWorld, settings.lighting);
                        }
                        composite(sampleColour, c.a);
                        if (accumulated.a >= settings.earlyTerminationAlpha) break;
                    }
                    colour = glm::vec3(accumulated) + (1.0f - accumulated.a) * background;
                    pixelOpacity = accumulated.a;
                }
            }
            if (pick) continue;
            std::uint8_t* pixel = image.pixel(x, y);
            pixel[0] = toByte(colour.r);
            pixel[1] = toByte(colour.g);
            pixel[2] = toByte(colour.b);
            pixel[3] = settings.opacityInAlpha ? toByte(pixelOpacity) : 255;
        }
    };

    if (pick) {
        renderRow(pick->pixel.y);
        return image;
    }
    // Rows are independent; split them over the cores (the reference must stay quick in tests).
    parallelForChunks(settings.size.y, 1, [&](int begin, int end) {
        for (int y = begin; y < end; ++y) renderRow(y);
    });
    return image;
}

} // namespace

io::Image renderReference(const io::Volume& volume, const render::TransferFunction& tf,
                          const render::OrbitCamera& camera, const render::RenderSettings& settings,
                          const render::ClipSet& clips, const render::TagSet& tags,
                          const render::FadeField& fade, ReferenceClipping clipping)
{
    return renderOrPick(volume, tf, camera, settings, clips, tags, fade, clipping, nullptr);
}

RayPick pickReference(const io::Volume& volume, const render::TransferFunction& tf,
                      const render::OrbitCamera& camera, const render::RenderSettings& settings,
                      const render::ClipSet& clips, const render::TagSet& tags,
                      const render::FadeField& fade, glm::ivec2 pixel, ReferenceClipping clipping)
{
    RayPick pick;
    pick.pixel = pixel;
    if (pixel.x < 0 || pixel.y < 0 || pixel.x >= settings.size.x || pixel.y >= settings.size.y)
        return pick;
    renderOrPick(volume, tf, camera, settings, clips, tags, fade, clipping, &pick);
    return pick;
}

} // namespace volclip::reference
