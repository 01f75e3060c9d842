#version 450 core

// Depth-peel in one pass (beyond the paper): every fragment of the clip mesh appends its depth
// to its pixel's list of layers (an A-buffer, Carpenter 1984), so a mesh of any depth
// complexity costs one rasterization; clip_sort.comp then orders each pixel's layers.
layout(binding = VOLCLIP_IMAGE_FRAGMENT_COUNTS, r32ui) uniform coherent uimage2D fragmentCounts;
layout(binding = VOLCLIP_IMAGE_LAYER_DEPTHS, r32f) uniform writeonly image2DArray layerImage;
layout(binding = VOLCLIP_IMAGE_LAYER_NORMALS, rgba16f) uniform writeonly image2DArray normalImage;
layout(std430, binding = VOLCLIP_BUFFER_DEPTH_COMPLEXITY) buffer DepthComplexity {
    uint maxFragments;
};
#include "wireframe.glsl"

uniform int layerFirst;
uniform int layerCap;
in vec3 positionWorld;

void main()
{
    const ivec2 pixel = ivec2(gl_FragCoord.xy);
    const uint slot = imageAtomicAdd(fragmentCounts, pixel, 1u);
    atomicMax(maxFragments, slot + 1u);
    // Computed before the branch: derivatives need the whole quad.
    const vec4 normal = vec4(normalize(cross(dFdx(positionWorld), dFdy(positionWorld))),
                             wireCoverage());
    if (slot < uint(layerCap)) {
        imageStore(layerImage, ivec3(pixel, layerFirst + int(slot)), vec4(gl_FragCoord.z));
        imageStore(normalImage, ivec3(pixel, layerFirst + int(slot)), normal);
    }
}
