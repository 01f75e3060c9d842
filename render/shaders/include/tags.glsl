// Volume tagging (paper §7): a tag volume (R16UI: a tag's row in tagTransfer, bit 15 set
// where the cell from this voxel to the next in x, y and z holds more than one tag) selects the
// transfer table of each sample. TAG_SMOOTH picks the tag by trilinear weights (render/core
// Tags.h tagAt, which the reference runs too), else the nearest voxel's.

layout(binding = 13) uniform usampler3D tagTexture;
layout(binding = 14) uniform sampler1DArray tagTransfer;
uniform float tagTransferScale; // as transferScale/transferOffset, for the tag tables' domain
uniform float tagTransferOffset;
uniform int tagCorners;         // 8, as a uniform: a loop the compiler keeps (llvmpipe pays
                                // for the size of the shader)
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
    uint corner[8];
    float weight[8];
    for (int c = 0; c < tagCorners; ++c) {
        const ivec3 o = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        corner[c] = texelFetch(tagTexture, clamp(base + o, ivec3(0), last), 0).r & 0x7FFFu;
        weight[c] = (o.x == 1 ? f.x : 1.0 - f.x) * (o.y == 1 ? f.y : 1.0 - f.y) *
                    (o.z == 1 ? f.z : 1.0 - f.z);
    }
    uint best = corner[0];
    float bestWeight = -1.0;
    for (int c = 0; c < tagCorners; ++c) {
        float sum = 0.0;
        for (int d = 0; d < tagCorners; ++d)
            if (corner[d] == corner[c]) sum += weight[d];
        if (sum > bestWeight) {
            bestWeight = sum;
            best = corner[c];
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
