#pragma once

#include "volclip/io/Grid.h"
#include "volclip/render/Camera.h"
#include "volclip/render/ClipObject.h"

#include <glm/glm.hpp>

#include <vector>

namespace volclip::render {

/// One viewing ray in voxel index space: samples at originVoxel + t * directionVoxel for
/// t = tEnter + (k + 0.5) * step, k = 0, 1, ... while t < tExit. directionVoxel has unit length
/// in voxel units, so t counts voxels.
struct VoxelRay {
    glm::vec3 originVoxel{0.0f};
    glm::vec3 directionVoxel{0.0f, 0.0f, 1.0f};
    /// The same direction in world mm, unit length (for lighting).
    glm::vec3 directionWorld{0.0f, 0.0f, 1.0f};
    float tEnter = 0.0f;
    float tExit = 0.0f;
    bool hitsVolume() const { return tExit > tEnter; }
};

/// The per-frame transforms the ray caster needs, in float as the GPU has them; the GPU ray
/// caster gets the same matrices as uniforms and runs the same arithmetic as `ray`.
struct RayGeometry {
    /// In double, for rendering clip meshes with exactly this projection.
    glm::dmat4 clipFromWorld{1.0};
    glm::mat4 worldFromClip{1.0f};
    glm::mat4 voxelFromWorld{1.0f};
    /// voxel-space gradient -> world-space gradient.
    glm::mat3 worldGradientFromVoxelGradient{1.0f};
    glm::ivec3 dims{0};
    glm::ivec2 size{0};
    /// Clip planes in voxel space, (n, d) keeping n . voxel + d >= 0 (voxelPlanes); each
    /// narrows every ray's [tEnter, tExit).
    std::vector<glm::vec4> planesVoxel;

    static RayGeometry make(const io::Grid& grid, const OrbitCamera& camera, glm::ivec2 size);

    /// The ray through the centre of pixel (x, y), rows counted from the top.
    VoxelRay ray(int x, int y) const;
};

/// World clip planes as voxel-space (n, d), n . voxel + d >= 0 on the kept side.
std::vector<glm::vec4> voxelPlanes(const std::vector<ClipPlane>& planes, const io::Grid& grid);

/// Narrow [tEnter, tExit) of a ray to the kept side of each plane (GLSL: volume.glsl does the
/// same arithmetic in float).
void clipRayToPlanes(VoxelRay& ray, const std::vector<glm::vec4>& planesVoxel);

/// Wireframe coverage of a triangle at a window position `pixel` (pixels, origin bottom left):
/// 1 on an edge of the triangle's projection, fading to 0 at 1.5 pixels, 0 when a corner is at
/// or behind the eye. The clip-surface overlay's wireframe; render/shaders/include/wireframe.glsl
/// computes the same on the GPU.
double wireCoverage(const glm::dmat4& clipFromObject, glm::ivec2 size,
                    const glm::dvec3 (&corners)[3], glm::dvec2 pixel);

} // namespace volclip::render
