#include "volclip/render/RayGeometry.h"

#include <algorithm>
#include <cmath>

namespace volclip::render {

RayGeometry RayGeometry::make(const io::Grid& grid, const OrbitCamera& camera, glm::ivec2 size)
{
    RayGeometry geometry;
    const double aspect = double(size.x) / double(size.y);
    const glm::dmat4 clipFromWorld =
        camera.clipFromView(aspect, boundingRadiusMm(grid) +
                                        glm::length(camera.target - grid.centreWorld())) *
        camera.viewFromWorld();
    geometry.clipFromWorld = clipFromWorld;
    geometry.worldFromClip = glm::mat4(glm::inverse(clipFromWorld));
    const glm::dmat4 voxelFromWorld = grid.voxelFromWorld();
    geometry.voxelFromWorld = glm::mat4(voxelFromWorld);
    geometry.worldGradientFromVoxelGradient = glm::mat3(glm::transpose(glm::dmat3(voxelFromWorld)));
    geometry.dims = grid.dims;
    geometry.size = size;
    return geometry;
}

VoxelRay RayGeometry::ray(int x, int y) const
{
    // Pixel centres in normalized device coordinates; row 0 is the top of the picture, as
    // gl_FragCoord.y = size.y - y - 0.5 is after the read-back flip.
    const glm::vec2 ndc{(float(x) + 0.5f) / float(size.x) * 2.0f - 1.0f,
                        (float(size.y - y) - 0.5f) / float(size.y) * 2.0f - 1.0f};
    const glm::vec4 nearH = worldFromClip * glm::vec4(ndc, -1.0f, 1.0f);
    const glm::vec4 farH = worldFromClip * glm::vec4(ndc, 1.0f, 1.0f);
    const glm::vec3 nearWorld = glm::vec3(nearH) / nearH.w;
    const glm::vec3 farWorld = glm::vec3(farH) / farH.w;

    VoxelRay ray;
    ray.directionWorld = glm::normalize(farWorld - nearWorld);
    ray.originVoxel = glm::vec3(voxelFromWorld * glm::vec4(nearWorld, 1.0f));
    const glm::vec3 farVoxel = glm::vec3(voxelFromWorld * glm::vec4(farWorld, 1.0f));
    ray.directionVoxel = glm::normalize(farVoxel - ray.originVoxel);

    // Slabs of the box from voxel -0.5 to dims - 0.5 (the outer faces of the border voxels).
    const glm::vec3 inverse = 1.0f / ray.directionVoxel;
    const glm::vec3 t0 = (glm::vec3(-0.5f) - ray.originVoxel) * inverse;
    const glm::vec3 t1 = (glm::vec3(dims) - 0.5f - ray.originVoxel) * inverse;
    const glm::vec3 tMin = glm::min(t0, t1);
    const glm::vec3 tMax = glm::max(t0, t1);
    ray.tEnter = std::max({tMin.x, tMin.y, tMin.z, 0.0f});
    ray.tExit = std::min({tMax.x, tMax.y, tMax.z, glm::length(farVoxel - ray.originVoxel)});
    clipRayToPlanes(ray, planesVoxel);
    return ray;
}

std::vector<glm::vec4> voxelPlanes(const std::vector<ClipPlane>& planes, const io::Grid& grid)
{
    // n . (A v + b) + d = (A^T n) . v + (n . b + d), with d = -n . point.
    const glm::dmat3 linear(grid.worldFromVoxel);
    const glm::dvec3 offset(grid.worldFromVoxel[3]);
    std::vector<glm::vec4> result;
    for (const ClipPlane& plane : planes) {
        const glm::dvec3 n = glm::normalize(plane.normalWorld);
        const glm::dvec3 nVoxel = glm::transpose(linear) * n;
        result.emplace_back(glm::vec3(nVoxel),
                            float(glm::dot(n, offset) - glm::dot(n, plane.pointWorld)));
    }
    return result;
}

void clipRayToPlanes(VoxelRay& ray, const std::vector<glm::vec4>& planesVoxel)
{
    for (const glm::vec4& plane : planesVoxel) {
        const float along = glm::dot(glm::vec3(plane), ray.directionVoxel);
        const float at = glm::dot(glm::vec3(plane), ray.originVoxel) + plane.w;
        if (along > 0.0f)
            ray.tEnter = std::max(ray.tEnter, -at / along);
        else if (along < 0.0f)
            ray.tExit = std::min(ray.tExit, -at / along);
        else if (at < 0.0f)
            ray.tExit = ray.tEnter; // parallel, on the cut side
    }
}

double wireCoverage(const glm::dmat4& clipFromObject, glm::ivec2 size,
                    const glm::dvec3 (&corners)[3], glm::dvec2 pixel)
{
    glm::dvec2 window[3];
    for (int i = 0; i < 3; ++i) {
        const glm::dvec4 clip = clipFromObject * glm::dvec4(corners[i], 1.0);
        if (clip.w <= 1e-6) return 0.0;
        window[i] = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * glm::dvec2(size);
    }
    double distance = 1e300;
    for (int i = 0; i < 3; ++i) {
        const glm::dvec2 a = window[i];
        const glm::dvec2 edge = window[(i + 1) % 3] - a;
        const glm::dvec2 offset = pixel - a;
        const double length2 = glm::dot(edge, edge);
        distance =
            std::min(distance, length2 < 1e-12 ? glm::length(offset)
                                               : std::abs(edge.x * offset.y - edge.y * offset.x) /
                                                     std::sqrt(length2));
    }
    // smoothstep(0.5, 1.5, distance), as GLSL's.
    const double x = std::clamp(distance - 0.5, 0.0, 1.0);
    return 1.0 - x * x * (3.0 - 2.0 * x);
}

} // namespace volclip::render
