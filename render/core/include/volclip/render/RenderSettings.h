#pragma once

#include <glm/glm.hpp>

namespace volclip::render {

/// Blinn-Phong with a headlight; the same constants on the GPU and in the reference renderer.
struct Lighting {
    float ambient = 0.25f;
    float diffuse = 0.75f;
    float specular = 0.3f;
    float shininess = 24.0f;
};

/// How samples become a picture: rays marched per pixel, or view-aligned slices of the volume
/// blended front to back (the paper's 3D-texture slicing; no empty-space skipping, no early
/// termination, composite only: MIP is always ray cast).
enum class Compositor { RayCast, Slices };

/// How a frame is sampled and composited; shared by the GPU ray caster and the reference.
struct RenderSettings {
    glm::ivec2 size{512, 512};
    /// Distance between samples along a ray, in voxel index units.
    float stepVoxels = 0.5f;
    bool shading = true;
    Lighting lighting;
    glm::vec3 background{0.0f, 0.0f, 0.0f};
    /// Rays stop once accumulated opacity reaches this.
    float earlyTerminationAlpha = 0.99f;
    Compositor compositor = Compositor::RayCast;
    /// Alpha of the picture: the accumulated opacity (0 where rays meet nothing; what the Python
    /// module returns as A) instead of 1 everywhere (the PNGs). The ray-cast compositor and the
    /// reference; the slicing compositor always writes 1.
    bool opacityInAlpha = false;
};

} // namespace volclip::render
