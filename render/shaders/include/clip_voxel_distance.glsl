// voxel-distance (paper §6, render/src clip/VoxelDistance): a signed distance clip volume,
// trilinear (its inside box and a margin, render::ClipBoxField). A ray sphere-traces it (Hart
// 1996): the value bounds the distance to the surface.
#ifdef CLIP_HAS_VOXEL_DISTANCE

// Ray parameter (volume voxels) along which the field's value can move by 1 at most, so
// |value - 0.5| times it is a stretch without a surface; 0: the band is unknown, no skipping.
uniform float clipSafeTPerValue[VOLCLIP_MAX_CLIP_OBJECTS];

float clipVoxelSafeT_VOXEL_DISTANCE(int i, vec3 coordinate, float value, vec3 directionVoxel)
{
    // Less one quantization level of the 8-bit field.
    return max(abs(value - 0.5) - 1.0 / 255.0, 0.0) * clipSafeTPerValue[i];
}

#endif
