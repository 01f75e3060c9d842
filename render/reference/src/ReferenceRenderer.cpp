#include "volclip/reference/ReferenceRenderer.h"

#include "volclip/io/Error.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RayMeshIntersector.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <thread>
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
        const glm::vec3 floorVoxel = glm::floor(voxel);
        const glm::vec3 w = voxel - floorVoxel;
        const glm::ivec3 base{floorVoxel};
        float result = 0.0f;
        for (int corner = 0; corner < 8; ++corner) {
            const glm::ivec3 offset{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
            const glm::ivec3 index = glm::clamp(base + offset, glm::ivec3(0), dims_ - 1);
            const float weight = (offset.x ? w.x : 1.0f - w.x) * (offset.y ? w.y : 1.0f - w.y) *
                                 (offset.z ? w.z : 1.0f - w.z);
            result += weight * float(volume_.stored[volume_.grid.index(index.x, index.y, index.z)]);
        }
        return result / 65535.0f;
    }

private:
    const io::Volume& volume_;
    glm::ivec3 dims_;
};

/// Per-ray clip visibility with the GPU's rules: crossings at or before t flip a depth object's
/// inside state; voxel objects sample their clip volume like GL_NEAREST / GL_LINEAR with a zero
/// border; the region is the CSG combination; probe keeps it, cut removes it.
class ClipEvaluator {
public:
    ClipEvaluator(const render::ClipSet& clips, const io::Grid& volumeGrid,
                  const render::OrbitCamera& camera, ReferenceClipping clipping)
        : clips_(clips)
    {
        const glm::dvec3 eyeWorld = camera.eyeWorld();
        for (const render::ClipObject& object : clips.objects) {
            Object o;
            o.objectFromVoxel = glm::inverse(object.worldFromObject) * volumeGrid.worldFromVoxel;
            o.exact = object.mesh && (render::isDepthTechnique(object.technique) ||
                                      clipping == ReferenceClipping::ExactMeshes);
            if (o.exact) {
                o.intersector = std::make_shared<render::RayMeshIntersector>(*object.mesh);
                o.eyeObject = glm::dvec3(glm::inverse(object.worldFromObject) * glm::dvec4(eyeWorld, 1.0));
                o.eyeInside = o.intersector->contains(o.eyeObject);
            } else {
                VOLCLIP_CHECK(object.volume != nullptr);
                const io::Grid& clipGrid = object.volume->grid;
                const glm::dmat4 textureFromClipVoxel =
                    glm::scale(glm::dmat4(1.0), 1.0 / glm::dvec3(clipGrid.dims)) *
                    glm::translate(glm::dmat4(1.0), glm::dvec3(0.5));
                o.clipTextureFromVoxel = glm::mat4(textureFromClipVoxel * clipGrid.voxelFromWorld() *
                                                   glm::inverse(object.worldFromObject) *
                                                   volumeGrid.worldFromVoxel);
                o.nearest = object.technique == render::ClipTechnique::VoxelBinary;
            }
            objects_.push_back(std::move(o));
        }
    }

    /// Start a ray: find every crossing of the exact objects.
    void begin(const render::VoxelRay& ray)
    {
        state_.resize(objects_.size());
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            const Object& o = objects_[i];
            State& s = state_[i];
            s.next = 0;
            s.crossings.clear();
            if (!o.exact) continue;
            const glm::dvec3 origin =
                glm::dvec3(o.objectFromVoxel * glm::dvec4(glm::dvec3(ray.originVoxel), 1.0));
            const glm::dvec3 direction =
                glm::dmat3(o.objectFromVoxel) * glm::dvec3(ray.directionVoxel);
            // From the eye on: surfaces between the eye and the near plane flip the parity
            // before the first sample, as the GPU's clamped depth layers do.
            const double tEye = glm::dot(o.eyeObject - origin, direction) / glm::dot(direction, direction);
            o.intersector->intersect(origin, direction, std::min(tEye, 0.0), 1e30, s.crossings);
            s.inside = o.eyeInside;
        }
    }

    bool visible(float t, const glm::vec3& voxel)
    {
        bool region = false;
        for (std::size_t i = 0; i < objects_.size(); ++i) {
            const bool inside = insideObject(i, t, voxel);
            if (i == 0) {
                region = inside;
                continue;
            }
            switch (clips_.objects[i].operation) {
            case render::ClipOperation::Union: region = region || inside; break;
            case render::ClipOperation::Intersection: region = region && inside; break;
            case render::ClipOperation::Difference: region = region && !inside; break;
            }
        }
        return (clips_.mode == render::ClipMode::Probe) == region;
    }

private:
    struct Object {
        glm::dmat4 objectFromVoxel{1.0};
        bool exact = false;
        std::shared_ptr<render::RayMeshIntersector> intersector;
        glm::dvec3 eyeObject{0.0};
        bool eyeInside = false;
        glm::mat4 clipTextureFromVoxel{1.0f};
        bool nearest = false;
    };
    struct State {
        std::vector<double> crossings;
        std::size_t next = 0;
        bool inside = false;
    };

    bool insideObject(std::size_t i, float t, const glm::vec3& voxel)
    {
        const Object& o = objects_[i];
        if (o.exact) {
            State& s = state_[i];
            while (s.next < s.crossings.size() && float(s.crossings[s.next]) <= t) {
                s.inside = !s.inside;
                ++s.next;
            }
            return s.inside;
        }
        const render::ClipVolume& volume = *clips_.objects[i].volume;
        const glm::vec3 coordinate = glm::vec3(o.clipTextureFromVoxel * glm::vec4(voxel, 1.0f));
        const glm::ivec3 dims = volume.grid.dims;
        const auto texel = [&](const glm::ivec3& index) -> float {
            if (glm::any(glm::lessThan(index, glm::ivec3(0))) ||
                glm::any(glm::greaterThanEqual(index, dims)))
                return 0.0f; // GL_CLAMP_TO_BORDER with a zero border
            return volume.values[volume.grid.index(index.x, index.y, index.z)] / 255.0f;
        };
        const glm::vec3 u = coordinate * glm::vec3(dims);
        if (o.nearest) return texel(glm::ivec3(glm::floor(u))) > 0.5f;
        const glm::vec3 shifted = u - 0.5f;
        const glm::vec3 base = glm::floor(shifted);
        const glm::vec3 w = shifted - base;
        float value = 0.0f;
        for (int corner = 0; corner < 8; ++corner) {
            const glm::ivec3 offset{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
            const float weight = (offset.x ? w.x : 1.0f - w.x) * (offset.y ? w.y : 1.0f - w.y) *
                                 (offset.z ? w.z : 1.0f - w.z);
            value += weight * texel(glm::ivec3(base) + offset);
        }
        return value > 0.5f;
    }

    const render::ClipSet& clips_;
    std::vector<Object> objects_;
    std::vector<State> state_;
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
    const bool mip = tf.mode == render::RenderMode::MaximumIntensity;
    const float step = settings.stepVoxels;
    const render::TransferTable table = render::correctedForStep(
        render::bakeTransferFunction(tf, kTransferTableSize), mip ? 1.0f : step);
    const render::RayGeometry geometry =
        render::RayGeometry::make(volume.grid, camera, settings.size);
    const Sampler sample(volume);
    const glm::dvec2 mapping = table.coordinateMapping(volume.scale, volume.offset);
    const float transferScale = float(mapping.x);
    const float transferOffset = float(mapping.y);
    const auto classify = [&](float normalized) {
        return table.lookupAt(double(normalized * transferScale + transferOffset));
    };
    const glm::vec3 background = settings.background;

    io::Image image(settings.size.x, settings.size.y);
    const bool hasClip = !clips.empty();
    // Built once (meshes' hierarchies); each row works on its own copy of the per-ray state.
    const ClipEvaluator clipPrototype(clips, volume.grid, camera, clipping);
    const auto renderRow = [&](int y) {
        ClipEvaluator clip = clipPrototype;
        for (int x = 0; x < settings.size.x; ++x) {
            const render::VoxelRay ray = geometry.ray(x, y);
            glm::vec3 colour = background;
            if (ray.hitsVolume()) {
                if (hasClip) clip.begin(ray);
                if (mip) {
                    float maximum = 0.0f;
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
                        if (!(t < ray.tExit)) break;
                        const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
                        if (hasClip && !clip.visible(t, voxel)) continue;
                        maximum = std::max(maximum, sample(voxel));
                    }
                    const glm::vec4 c = classify(maximum);
                    colour = glm::vec3(c) * c.a + (1.0f - c.a) * background;
                } else {
                    glm::vec4 accumulated(0.0f);
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
                        if (!(t < ray.tExit)) break;
                        const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
                        if (hasClip && !clip.visible(t, voxel)) continue;
                        const glm::vec4 c = classify(sample(voxel));
                        if (!(c.a > 0.0f)) continue;
                        glm::vec3 sampleColour(c);
                        if (settings.shading) {
                            const glm::vec3 gradientVoxel =
                                0.5f * glm::vec3(sample(voxel + glm::vec3(1, 0, 0)) -
                                                     sample(voxel - glm::vec3(1, 0, 0)),
                                                 sample(voxel + glm::vec3(0, 1, 0)) -
                                                     sample(voxel - glm::vec3(0, 1, 0)),
                                                 sample(voxel + glm::vec3(0, 0, 1)) -
                                                     sample(voxel - glm::vec3(0, 0, 1)));
                            sampleColour = shade(sampleColour,
                                                 geometry.worldGradientFromVoxelGradient *
                                                     gradientVoxel,
                                                 ray.directionWorld, settings.lighting);
                        }
                        const float weight = (1.0f - accumulated.a) * c.a;
                        accumulated += glm::vec4(weight * sampleColour, weight);
                        if (accumulated.a >= settings.earlyTerminationAlpha) break;
                    }
                    colour = glm::vec3(accumulated) + (1.0f - accumulated.a) * background;
                }
            }
            std::uint8_t* pixel = image.pixel(x, y);
            pixel[0] = toByte(colour.r);
            pixel[1] = toByte(colour.g);
            pixel[2] = toByte(colour.b);
            pixel[3] = 255;
        }
    };

    // Rows are independent; split them over the cores (the reference must stay quick in tests).
    const int threadCount = int(std::max(1u, std::thread::hardware_concurrency()));
    std::vector<std::thread> threads;
    for (int t = 0; t < threadCount; ++t)
        threads.emplace_back([&, t] {
            for (int y = t; y < settings.size.y; y += threadCount) renderRow(y);
        });
    for (auto& thread : threads) thread.join();
    return image;
}

} // namespace volclip::reference
