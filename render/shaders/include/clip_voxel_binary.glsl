// voxel-binary (paper §6, render/src clip/VoxelBinary): the binary clip volume, nearest. A ray
// skips the blocks of one state without looking the volume up.
#ifdef CLIP_HAS_VOXEL_BINARY

// Per block of VOLCLIP_CLIP_BLOCK_VOXELS^3 clip voxels 0 where it holds both states (a voxel
// around it included), else its Chebyshev distance in blocks to the nearest such block
// (VoxelBinary.cpp, binaryClipBlocks).
layout(binding = VOLCLIP_UNIT_CLIP_BLOCKS) uniform usampler3D clipBlocks[VOLCLIP_MAX_CLIP_OBJECTS];

// Binary object i at lookup coordinate c on a ray along `directionVoxel`: how far (ray
// parameter) the ray stays in blocks of the state of the block that holds c (the cube of blocks
// closer to it than its distance to a block of both states), 0 when that block holds both.
float uniformBlockT(int i, vec3 c, vec3 directionVoxel)
{
    // A binary object's texture is its whole clip grid: lookup coordinates are its own.
    const vec3 texels = vec3(textureSize(clipVolumes[i], 0));
    const vec3 texel = c * texels;
    const ivec3 block = clamp(ivec3(floor(texel / float(VOLCLIP_CLIP_BLOCK_VOXELS))), ivec3(0),
                              textureSize(clipBlocks[i], 0) - 1);
    const int distance = int(texelFetch(clipBlocks[i], block, 0).r);
    if (distance == 0) return 0.0;
    const vec3 low = vec3(block - (distance - 1)) * float(VOLCLIP_CLIP_BLOCK_VOXELS);
    const vec3 high = vec3(block + distance) * float(VOLCLIP_CLIP_BLOCK_VOXELS);
    const vec3 direction = texels * (mat3(clipTextureFromVoxel[i]) * directionVoxel);
    const vec3 bound = mix(low, high, greaterThan(direction, vec3(0.0)));
    // Axes the ray runs parallel to never end the cube (and would give 0 * inf).
    const vec3 tCube = mix(vec3(NO_CROSSING), (bound - texel) / direction, notEqual(direction, vec3(0.0)));
    return max(min(min(tCube.x, tCube.y), tCube.z), 0.0);
}

float clipVoxelSafeT_VOXEL_BINARY(int i, vec3 coordinate, float value, vec3 directionVoxel)
{
    return uniformBlockT(i, coordinate, directionVoxel);
}

#endif
