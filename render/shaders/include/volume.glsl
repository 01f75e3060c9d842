// Rays and samples in voxel index space; the same arithmetic as render/core RayGeometry.

uniform mat4 worldFromClip;
uniform mat4 voxelFromWorld;
uniform mat3 worldGradientFromVoxelGradient;
uniform ivec3 dims;
#ifdef VOLUME_REDUCED
// Of a downsampled volume texture (RayCaster::Impl::uploadVolume): what (voxel + 0.5) / dims
// becomes, its blocks reaching past the grid's last voxels.
uniform vec3 volumeTexcoordScale;
#endif
uniform vec4 viewport; // x, y, width, height in window pixels

layout(binding = VOLCLIP_UNIT_VOLUME) uniform sampler3D volumeTexture;

// Clip planes in voxel space, (n, d) keeping n . voxel + d >= 0 (render::voxelPlanes).
uniform int clipPlaneCount;
uniform vec4 clipPlanesVoxel[VOLCLIP_MAX_CLIP_PLANES];

struct VoxelRay {
    vec3 originVoxel;
    vec3 directionVoxel;
    vec3 directionWorld;
    float tEnter;
    float tExit;
};

vec2 pixelNdc(vec2 fragCoord)
{
    return (fragCoord - viewport.xy) / viewport.zw * 2.0 - 1.0;
}

VoxelRay pixelRay(vec2 ndc)
{
    const vec4 nearH = worldFromClip * vec4(ndc, -1.0, 1.0);
    const vec4 farH = worldFromClip * vec4(ndc, 1.0, 1.0);
    const vec3 nearWorld = nearH.xyz / nearH.w;
    const vec3 farWorld = farH.xyz / farH.w;

    VoxelRay ray;
    ray.directionWorld = normalize(farWorld - nearWorld);
    ray.originVoxel = (voxelFromWorld * vec4(nearWorld, 1.0)).xyz;
    const vec3 farVoxel = (voxelFromWorld * vec4(farWorld, 1.0)).xyz;
    ray.directionVoxel = normalize(farVoxel - ray.originVoxel);

    const vec3 inverseDirection = 1.0 / ray.directionVoxel;
    const vec3 t0 = (vec3(-0.5) - ray.originVoxel) * inverseDirection;
    const vec3 t1 = (vec3(dims) - 0.5 - ray.originVoxel) * inverseDirection;
    const vec3 tMin = min(t0, t1);
    const vec3 tMax = max(t0, t1);
    ray.tEnter = max(max(tMin.x, tMin.y), max(tMin.z, 0.0));
    ray.tExit = min(min(tMax.x, tMax.y), min(tMax.z, length(farVoxel - ray.originVoxel)));
    for (int i = 0; i < clipPlaneCount; ++i) {
        const float along = dot(clipPlanesVoxel[i].xyz, ray.directionVoxel);
        const float at = dot(clipPlanesVoxel[i].xyz, ray.originVoxel) + clipPlanesVoxel[i].w;
        if (along > 0.0) ray.tEnter = max(ray.tEnter, -at / along);
        else if (along < 0.0) ray.tExit = min(ray.tExit, -at / along);
        else if (at < 0.0) ray.tExit = ray.tEnter;
    }
    return ray;
}

// Normalized stored intensity (stored / 65535), trilinear, at a position in voxel units.
float sampleVolume(vec3 voxel)
{
#ifdef VOLUME_REDUCED
    return texture(volumeTexture, (voxel + 0.5) / vec3(dims) * volumeTexcoordScale).r;
#else
    return texture(volumeTexture, (voxel + 0.5) / vec3(dims)).r;
#endif
}

// Central differences one voxel apart, in world units per normalized intensity.
vec3 worldGradient(vec3 voxel)
{
    const vec3 gradientVoxel = 0.5 * vec3(
        sampleVolume(voxel + vec3(1.0, 0.0, 0.0)) - sampleVolume(voxel - vec3(1.0, 0.0, 0.0)),
        sampleVolume(voxel + vec3(0.0, 1.0, 0.0)) - sampleVolume(voxel - vec3(0.0, 1.0, 0.0)),
        sampleVolume(voxel + vec3(0.0, 0.0, 1.0)) - sampleVolume(voxel - vec3(0.0, 0.0, 1.0)));
    return worldGradientFromVoxelGradient * gradientVoxel;
}
