#version 450 core
// View-aligned 3D-texture slicing, the compositor of Weiskopf et al. 2002: planes orthogonal to
// the view direction, front to back, each fragment classified, clipped per fragment (§3-§6)
// and blended under what is in front of it. Variants: SHADING, CLIP, TAGS, FADE, OVERLAYS,
// OVERLAY_PASS (the overlays on top alone, drawn before the anatomy's slices).

#include "stages.glsl"

uniform float stepVoxels;    // the sample distance the transfer table is corrected for
uniform vec3 eyeWorld;
uniform vec3 forwardWorld;   // the view direction
uniform float firstSliceMm;  // distance of slice 0 from the eye along forwardWorld
uniform float sliceSpacingMm;

flat in int slice;
out vec4 fragColour; // premultiplied, blended front to back under the slices before

void main()
{
    const vec2 ndc = pixelNdc(gl_FragCoord.xy);
    const VoxelRay ray = pixelRay(ndc);
    const float cosine = dot(ray.directionWorld, forwardWorld);
    const vec3 world = eyeWorld + ray.directionWorld * ((firstSliceMm + float(slice) * sliceSpacingMm) / cosine);
    const vec3 voxel = (voxelFromWorld * vec4(world, 1.0)).xyz;
    const float t = dot(voxel - ray.originVoxel, ray.directionVoxel);
    if (!(t >= ray.tEnter && t < ray.tExit)) discard;
    // Empty-space skipping per fragment: a block the transfer functions leave transparent is
    // not classified.
    const uint occupancy = blockOccupancy(occupancyBlockOf(voxel, lastOccupancyBlock()));
    if ((occupancy & OCCUPIED) == 0u) discard;
#ifdef CLIP
    // Per fragment: the depth objects' layers up to this depth, the voxel objects' volumes here.
    ClipState clip = beginClip(ray, ndc);
    vec4 noOverlay = vec4(0.0); // slices draw no overlay
    advanceClip(clip, ray, ndc, t, noOverlay);
    const bool visible = clipVisible(clip, t, voxel);
#ifndef CLIP_EXEMPT
    if (!visible) discard;
#endif
#endif
#ifdef TAGS
    const uint tag = sampleTag(voxel);
    vec4 sampleColour = classifyTagged(sampleVolume(voxel), tag);
#else
    vec4 sampleColour = classify(sampleVolume(voxel));
#endif
    bool onlyUnclipped = false;
#if defined(CLIP) && defined(CLIP_EXEMPT)
    // Clipped away: only the tags and overlays clip objects leave alone show.
    onlyUnclipped = !visible;
#ifdef TAG_CLIP_EXEMPT
    if (!visible && !tagUnclipped(tag)) sampleColour.a = 0.0;
#else
    if (!visible) sampleColour.a = 0.0;
#endif
#endif
#ifdef OVERLAY_PASS
    sampleColour = vec4(0.0); // the overlays on top alone
#endif
#ifdef FADE
    sampleColour.a *= fadeWeight(voxel);
#endif
    // The slices are sliceSpacingMm apart along the view direction, further along an oblique
    // ray: opacity corrected for this fragment's own sample distance.
    const float stepHere = sliceSpacingMm / cosine * length(mat3(voxelFromWorld) * ray.directionWorld);
    float alpha = sampleColour.a > 0.0
                      ? 1.0 - pow(1.0 - min(sampleColour.a, 0.999999), stepHere / stepVoxels)
                      : 0.0;
#ifdef SHADING
    vec3 colour = alpha > 0.0 ? shade(sampleColour.rgb, worldGradient(voxel), ray.directionWorld)
                              : sampleColour.rgb;
#else
    vec3 colour = sampleColour.rgb;
#endif
#ifdef OVERLAYS
    const vec4 overlays = overlaysAt(voxel, stepHere, onlyUnclipped, occupancy);
    const vec4 withOverlays = overlaysOver(overlays, vec4(colour, alpha));
    colour = withOverlays.rgb;
    alpha = withOverlays.a;
#endif
    if (!(alpha > 0.0)) discard;
    fragColour = vec4(colour * alpha, alpha);
}
