#include "volclip/reference/ReferenceRenderer.h"

#include "volclip/render/RayGeometry.h"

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
    const auto renderRow = [&](int y) {
        for (int x = 0; x < settings.size.x; ++x) {
            const render::VoxelRay ray = geometry.ray(x, y);
            glm::vec3 colour = background;
            if (ray.hitsVolume()) {
                if (mip) {
                    float maximum = 0.0f;
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
                        if (!(t < ray.tExit)) break;
                        maximum = std::max(maximum, sample(ray.originVoxel + t * ray.directionVoxel));
                    }
                    const glm::vec4 c = classify(maximum);
                    colour = glm::vec3(c) * c.a + (1.0f - c.a) * background;
                } else {
                    glm::vec4 accumulated(0.0f);
                    for (int k = 0;; ++k) {
                        const float t = ray.tEnter + (float(k) + 0.5f) * step;
                        if (!(t < ray.tExit)) break;
                        const glm::vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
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
