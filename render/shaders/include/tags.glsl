// Volume tagging (paper §7): a tag volume (R16UI: a tag's row in tagTransfer, bit 15 set
// where the cell from this voxel to the next in x, y and z holds more than one tag) selects the
// transfer table of each sample. TAG_SMOOTH picks the tag by trilinear weights (render/core
// Tags.h tagAt, which the reference runs too), else the nearest voxel's.

// Slices of the tag volume as the layers of a 2D array, so one textureGather reads the four
// voxels of a cell's face.
layout(binding = 13) uniform usampler2DArray tagTexture;
layout(binding = 14) uniform sampler1DArray tagTransfer;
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
    const uint lower = texelFetch(tagTexture, clamp(base, ivec3(0), last), 0).r;
    // One tag in the whole cell (most samples): no vote needed.
    if ((lower & 0x8000u) == 0u && all(greaterThanEqual(base, ivec3(0)))) return lower;
    const vec3 f = voxel - floorVoxel;
    // The cell's 8 voxels, by two gathers (clamp to edge clamps like the indices would):
    // gather's x, y, z, w are the texels (0, 1), (1, 1), (1, 0), (0, 0) of the 2 x 2 footprint.
    const vec2 centre = (vec2(base.xy) + 1.0) / vec2(dims.xy);
    const uvec4 near = textureGather(tagTexture, vec3(centre, float(clamp(base.z, 0, last.z)))) & 0x7FFFu;
    const uvec4 far = textureGather(tagTexture, vec3(centre, float(clamp(base.z + 1, 0, last.z)))) & 0x7FFFu;
    // Trilinear weights in gather order, then each corner's tag's total weight by two dot
    // products; candidates in x, then y, then z order, so ties go as in Tags.cpp.
    const vec4 wxy = vec4(1.0 - f.x, f.x, f.x, 1.0 - f.x) * vec4(f.y, f.y, 1.0 - f.y, 1.0 - f.y);
    const vec4 nearWeight = wxy * (1.0 - f.z);
    const vec4 farWeight = wxy * f.z;
    const uint candidates[8] = uint[8](near.w, near.z, near.x, near.y, far.w, far.z, far.x, far.y);
    uint best = candidates[0];
    float bestWeight = -1.0;
    for (int c = 0; c < 8; ++c) {
        const uvec4 tag = uvec4(candidates[c]);
        const float sum = dot(vec4(equal(near, tag)), nearWeight) + dot(vec4(equal(far, tag)), farWeight);
        if (sum > bestWeight) {
            bestWeight = sum;
            best = candidates[c];
        }
    }
    return best;
#else
    return texelFetch(tagTexture, clamp(ivec3(floor(voxel + 0.5)), ivec3(0), last), 0).r & 0x7FFFu;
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
