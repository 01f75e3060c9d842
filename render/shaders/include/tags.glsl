// Volume tagging (paper §7): a tag volume (R16UI: a tag's row in tagTransfer; with
// TAG_SLICE_PAIRS the rows of this voxel and of the next slice's, VOLCLIP_TAG_PAIR_BITS each) selects the
// transfer table of each sample. TAG_SMOOTH picks the tag by trilinear weights (render/core
// Tags.h tagAt, which the reference runs too), else the nearest voxel's.

// Slices of the tag volume as the layers of a 2D array, so one textureGather reads the four
// voxels of a cell's face.
layout(binding = VOLCLIP_UNIT_TAG_VOLUME) uniform usampler2DArray tagTexture;
layout(binding = VOLCLIP_UNIT_TAG_TRANSFER) uniform sampler1DArray tagTransfer;
uniform float tagTransferScale; // as transferScale/transferOffset, for the tag tables' domain
uniform float tagTransferOffset;
uniform uint tagFirstUnclipped; // rows from here on are tags clip objects leave alone
uniform int tagUntaggedUnclipped;

uint sampleTag(vec3 voxel)
{
    const ivec3 last = dims - 1;
#ifdef TAG_SMOOTH
    const vec3 floorVoxel = floor(voxel);
    const ivec3 base = ivec3(floorVoxel);
    const vec3 f = voxel - floorVoxel;
    // The cell's 8 voxels (clamp to edge clamps like the indices would): gather's x, y, z, w
    // are the texels (0, 1), (1, 1), (1, 0), (0, 0) of the 2 x 2 footprint.
    const vec2 centre = (vec2(base.xy) + 1.0) / vec2(dims.xy);
#ifdef TAG_SLICE_PAIRS
    // Up to 255 tags: each texel holds its voxel's tag and the next slice's, so one gather
    // reads all 8.
    const uvec4 pairs = textureGather(tagTexture, vec3(centre, float(clamp(base.z, 0, last.z))));
    const uvec4 near = pairs & VOLCLIP_TAG_PAIR_MASK;
    // Below the first slice both clamp to it (the texel's second tag is the next slice's).
    const uvec4 far = base.z < 0 ? near : pairs >> VOLCLIP_TAG_PAIR_BITS;
#else
    const uvec4 near = textureGather(tagTexture, vec3(centre, float(clamp(base.z, 0, last.z))));
    const uvec4 far = textureGather(tagTexture, vec3(centre, float(clamp(base.z + 1, 0, last.z))));
#endif
    // One tag in the whole cell (most samples): no vote needed.
    if (all(equal(near, uvec4(near.w))) && all(equal(far, uvec4(near.w)))) return near.w;
    // Trilinear weights in gather order, then each corner's tag's total weight by two dot
    // products; candidates in x, then y, then z order, so ties go as in Tags.cpp.
    const vec4 wxy = vec4(1.0 - f.x, f.x, f.x, 1.0 - f.x) * vec4(f.y, f.y, 1.0 - f.y, 1.0 - f.y);
    const vec4 nearWeight = wxy * (1.0 - f.z);
    const vec4 farWeight = wxy * f.z;
    // Each corner's tag's total weight; a later corner wins only with more (ties as Tags.cpp).
    uint best = near.w;
    float bestWeight = dot(vec4(equal(near, uvec4(best))), nearWeight) +
                       dot(vec4(equal(far, uvec4(best))), farWeight);
#define TAG_VOTE(candidate)                                                                     \
    {                                                                                           \
        const float sum = dot(vec4(equal(near, uvec4(candidate))), nearWeight) +                \
                          dot(vec4(equal(far, uvec4(candidate))), farWeight);                   \
        best = sum > bestWeight ? candidate : best;                                             \
        bestWeight = max(sum, bestWeight);                                                      \
    }
    TAG_VOTE(near.z) TAG_VOTE(near.x) TAG_VOTE(near.y)
    TAG_VOTE(far.w) TAG_VOTE(far.z) TAG_VOTE(far.x) TAG_VOTE(far.y)
#undef TAG_VOTE
    return best;
#else
    return texelFetch(tagTexture, clamp(ivec3(floor(voxel + 0.5)), ivec3(0), last), 0).r;
#endif
}

vec4 classifyTagged(float normalizedIntensity, uint tag)
{
    return texture(tagTransfer,
                   vec2(normalizedIntensity * tagTransferScale + tagTransferOffset, float(tag)));
}

bool tagUnclipped(uint tag)
{
    return tag == 0u ? tagUntaggedUnclipped != 0 : tag >= tagFirstUnclipped;
}
