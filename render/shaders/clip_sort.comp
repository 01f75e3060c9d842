#version 450 core

// Orders each pixel's depth layers front to back and pads the rest with 1.0 (no crossing), so
// the ray caster reads layer k as the k-th crossing. MAX_LAYERS is prepended as a #define.
layout(local_size_x = VOLCLIP_LAYER_SORT_GROUP_SIZE, local_size_y = VOLCLIP_LAYER_SORT_GROUP_SIZE) in;
layout(binding = VOLCLIP_IMAGE_FRAGMENT_COUNTS, r32ui) uniform readonly uimage2D fragmentCounts;
layout(binding = VOLCLIP_IMAGE_LAYER_DEPTHS, r32f) uniform image2DArray layerImage;
layout(binding = VOLCLIP_IMAGE_LAYER_NORMALS, rgba16f) uniform image2DArray normalImage;
uniform ivec4 rect; // x0, y0, x1, y1
uniform int layerFirst;
uniform int layerCount;

void main()
{
    const ivec2 pixel = rect.xy + ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(pixel, rect.zw))) return;
    const int count = min(int(imageLoad(fragmentCounts, pixel).r), layerCount);
    float depth[MAX_LAYERS];
    vec4 normal[MAX_LAYERS]; // world normal, wireframe coverage
    for (int i = 0; i < count; ++i) {
        // Insertion sort: a pixel holds a handful of layers.
        const float d = imageLoad(layerImage, ivec3(pixel, layerFirst + i)).r;
        const vec4 n = imageLoad(normalImage, ivec3(pixel, layerFirst + i));
        int j = i;
        while (j > 0 && depth[j - 1] > d) {
            depth[j] = depth[j - 1];
            normal[j] = normal[j - 1];
            --j;
        }
        depth[j] = d;
        normal[j] = n;
    }
    for (int i = 0; i < layerCount; ++i) {
        imageStore(layerImage, ivec3(pixel, layerFirst + i), vec4(i < count ? depth[i] : 1.0));
        imageStore(normalImage, ivec3(pixel, layerFirst + i),
                   i < count ? normal[i] : vec4(0.0));
    }
}
