// Empty-space skipping, per block of blockSize^3 voxels: bit 0 set where the transfer function
// can make it visible, bit 1 the same for the tags' transfer functions, bit 2 where it holds a
// tag other than 0, bits 3 and 4 where a blended overlay or one on top shows
// (RayCaster::updateOccupancy and the stages' addOccupancy).
layout(binding = VOLCLIP_UNIT_OCCUPANCY) uniform usampler3D occupancyTexture;
uniform int blockSize;
// The blocks the program's overlays can colour.
#ifdef OVERLAY_PASS
#define OVERLAY_OCCUPIED VOLCLIP_OCCUPIED_OVERLAY_ON_TOP
#else
#define OVERLAY_OCCUPIED VOLCLIP_OCCUPIED_OVERLAY
#endif
#ifdef OVERLAY_PASS
// The program of the overlays on top sees nothing of the anatomy.
#define OCCUPIED VOLCLIP_OCCUPIED_OVERLAY_ON_TOP
#else
#ifdef TAGS
#define OCCUPIED_ANATOMY VOLCLIP_OCCUPIED_TAGGED
#else
#define OCCUPIED_ANATOMY VOLCLIP_OCCUPIED_UNTAGGED
#endif
#ifdef OVERLAYS
#define OCCUPIED (OCCUPIED_ANATOMY | VOLCLIP_OCCUPIED_OVERLAY)
#else
#define OCCUPIED OCCUPIED_ANATOMY
#endif
#endif

// The last block of the grid (its index on each axis).
ivec3 lastOccupancyBlock()
{
    return textureSize(occupancyTexture, 0) - 1;
}

// The block that holds a voxel position, clamped to the grid of blocks up to `lastBlock`.
ivec3 occupancyBlockOf(vec3 voxel, ivec3 lastBlock)
{
    return clamp(ivec3(floor(voxel / float(blockSize))), ivec3(0), lastBlock);
}

// The occupancy bits of a block.
uint blockOccupancy(ivec3 block)
{
    return texelFetch(occupancyTexture, block, 0).r;
}
