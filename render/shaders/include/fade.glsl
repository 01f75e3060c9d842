// Smooth fading (paper §7), the fade stage's GLSL: a weight per voxel of the fade field scales
// each sample's opacity.
layout(binding = VOLCLIP_UNIT_FADE) uniform sampler3D fadeTexture;
uniform mat4 fadeTextureFromVoxel;

// The fade field's weight at a voxel position of the volume, trilinear on the field's own grid.
float fadeWeight(vec3 voxel)
{
    return texture(fadeTexture, (fadeTextureFromVoxel * vec4(voxel, 1.0)).xyz).r;
}
