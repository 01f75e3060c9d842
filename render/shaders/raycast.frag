#version 450 core
// Variants: MIP (maximum intensity projection), SHADING (gradient lighting), CLIP (clip objects),
// TAGS, FADE, OVERLAYS; OVERLAY_PASS: the overlays shown on top alone, premultiplied, for
// blending over the anatomy's picture.

#include "stages.glsl"

uniform float stepVoxels;
uniform vec3 background;
uniform int opacityInAlpha; // RenderSettings::opacityInAlpha: alpha the opacity, else 1
uniform float earlyTerminationAlpha;

out vec4 fragColour;

#ifndef MIP
// The next sample to composite at or after sample k, skipping blocks the transfer function
// (with tags: the tags' tables) leaves empty. False when none is left before tEnd.
bool nextOccupiedSample(VoxelRay ray, float tEnd, inout int k, out float t, out vec3 voxel,
                        out uint occupancy)
{
    const ivec3 lastBlock = lastOccupancyBlock();
    const vec3 inverseDirection = 1.0 / ray.directionVoxel;
    while (true) {
        t = ray.tEnter + (float(k) + 0.5) * stepVoxels;
        if (!(t < tEnd)) return false;
        voxel = ray.originVoxel + t * ray.directionVoxel;
        const ivec3 block = occupancyBlockOf(voxel, lastBlock);
        occupancy = blockOccupancy(block);
        if ((occupancy & OCCUPIED) != 0u) return true;
        // Jump to the first sample of the same lattice past this block: every sample in
        // between is transparent, so the picture is unchanged.
        const vec3 low = vec3(block * blockSize);
        const vec3 bound = mix(low, low + float(blockSize), greaterThan(ray.directionVoxel, vec3(0.0)));
        // Axes the ray runs parallel to never end the block (and would give 0 * inf).
        const vec3 tBlock = mix(vec3(1e30), (bound - voxel) * inverseDirection,
                                notEqual(ray.directionVoxel, vec3(0.0)));
        const float tOut = min(min(tBlock.x, tBlock.y), tBlock.z);
        // Not past tEnd, where a clip event (a surface to shade behind, an overlay to draw)
        // may wait: land on the first sample at or after it instead.
        if (t + tOut >= tEnd) {
            k = max(k + 1, int(ceil((tEnd - ray.tEnter) / stepVoxels - 0.5)));
            return false;
        }
        k += max(1, int(ceil(tOut / stepVoxels)));
    }
}

// Composites one classified sample at t; true when the ray is then opaque.
// Samples before surfaceEnd are lit as facing the ray by surfaceFacing (the clip surface they
// lie just behind) instead of by the volume gradient: one float each keeps the loop's registers
// few.
// `onlyUnclipped`: the sample is clipped away, and only what clip objects leave alone shows.
// `occupancy`: the bits of the sample's block; `withOverlays` false (a constant) leaves the
// overlays out, for the samples of blocks that no overlay colours.
bool compositeSample(VoxelRay ray, float t, vec3 voxel, vec4 sampleColour, inout vec4 accumulated,
                     float surfaceEnd, float surfaceFacing, bool onlyUnclipped, uint occupancy,
                     bool withOverlays)
{
#ifdef OVERLAY_PASS
    sampleColour = vec4(0.0);
#elif defined(OVERLAY_CLIP_EXEMPT) && !defined(TAG_CLIP_EXEMPT)
    // Clipped-away stretches are marched for overlays left whole: the anatomy does not show there.
    if (onlyUnclipped) sampleColour.a = 0.0;
#endif
#ifdef FADE
    sampleColour.a *= fadeWeight(voxel);
#endif
#ifdef OVERLAYS
    const vec4 overlays =
        withOverlays ? overlaysAt(voxel, stepVoxels, onlyUnclipped, occupancy) : vec4(0.0);
    if (sampleColour.a > 0.0 || overlays.a > 0.0) {
#else
    if (sampleColour.a > 0.0) {
#endif
#ifdef SHADING
        // Only the anatomy is lit: an overlay's colour is its map's.
        const float facing = t < surfaceEnd ? surfaceFacing
                                            : facingOf(worldGradient(voxel), ray.directionWorld);
        vec4 shaded = vec4(shadeFacing(sampleColour.rgb, facing), sampleColour.a);
#else
        vec4 shaded = sampleColour;
#endif
#ifdef OVERLAYS
        if (withOverlays) shaded = overlaysOver(overlays, shaded);
#endif
        compositeFrontToBack(accumulated, shaded.rgb, shaded.a);
        if (accumulated.a >= earlyTerminationAlpha) return true;
    }
    return false;
}

#ifdef TAGS
// A sample's colour from its tag's table; `onlyUnclipped`: the stretch is clipped away, and only
// tags that clip objects leave alone show.
vec4 classifyTagSample(vec3 voxel, uint tag, bool onlyUnclipped)
{
    vec4 sampleColour = classifyTagged(sampleVolume(voxel), tag);
#ifdef TAG_CLIP_EXEMPT
    if (onlyUnclipped && !tagUnclipped(tag)) sampleColour.a = 0.0;
#endif
    return sampleColour;
}
#endif

// The blocks whose samples need more than the plain march: tags to look up, overlays to colour.
#if defined(TAGS) && defined(OVERLAYS)
#define SPECIAL_BLOCKS (VOLCLIP_OCCUPIED_HAS_TAG | OVERLAY_OCCUPIED)
#elif defined(TAGS)
#define SPECIAL_BLOCKS VOLCLIP_OCCUPIED_HAS_TAG
#elif defined(OVERLAYS)
#define SPECIAL_BLOCKS OVERLAY_OCCUPIED
#endif

// A sample's colour in a block without tags (tag 0).
vec4 classifyPlain(vec3 voxel, bool onlyUnclipped)
{
#ifdef TAGS
    return classifyTagSample(voxel, 0u, onlyUnclipped);
#else
    return classify(sampleVolume(voxel));
#endif
}

// A sample's colour, its tag looked up where its block holds tags.
vec4 classifyHere(vec3 voxel, uint occupancy, bool onlyUnclipped)
{
#ifdef TAGS
    const uint tag = (occupancy & VOLCLIP_OCCUPIED_HAS_TAG) != 0u ? sampleTag(voxel) : 0u;
    return classifyTagSample(voxel, tag, onlyUnclipped);
#else
    return classify(sampleVolume(voxel));
#endif
}

// March the samples k, k+1, ... with t < tEnd, compositing front to back. Returns true when
// the ray is opaque (early ray termination).
// The loops here and in main() test whether to go on at the end of their body, not at its top:
// llvmpipe runs a loop's body again while one of its SIMD lanes is still in it, so a test at the
// top runs one more body, masked, after every lane is done; for the clip loop that is a whole
// segment's set-up per ray (measured: voxel cuts 0.82-0.88x -> 0.89-0.90x of no clipping).
bool marchSegment(VoxelRay ray, float tEnd, inout int k, inout vec4 accumulated, float surfaceEnd,
                  float surfaceFacing, bool onlyUnclipped)
{
    float t;
    vec3 voxel;
    uint occupancy;
    if (!nextOccupiedSample(ray, tEnd, k, t, voxel, occupancy)) return false;
#ifdef SPECIAL_BLOCKS
    // Samples up to the first block with tags or overlays (tag 0, no lookups) march in a loop of
    // their own: llvmpipe runs both sides of a per-sample branch for all its SIMD lanes, but a
    // loop only while one of its lanes is still in it, so a ray that meets neither (the skin
    // stops it) pays nothing for the lookups (measured with one overlay at 512 x 512: 0.71x ->
    // 0.92x of the frame rate without it). Once a ray meets them it stays in the second loop, which branches
    // per sample (a GPU skips the lookups there; switching back and forth would cost llvmpipe
    // more than it saves when rays cross the brain).
    while ((occupancy & SPECIAL_BLOCKS) == 0u) {
        if (compositeSample(ray, t, voxel, classifyPlain(voxel, onlyUnclipped), accumulated,
                            surfaceEnd, surfaceFacing, onlyUnclipped, occupancy, false))
            return true;
        ++k;
        if (!nextOccupiedSample(ray, tEnd, k, t, voxel, occupancy)) return false;
        if ((occupancy & SPECIAL_BLOCKS) != 0u) break;
    }
#endif
    while (true) {
        if (compositeSample(ray, t, voxel, classifyHere(voxel, occupancy, onlyUnclipped),
                            accumulated, surfaceEnd, surfaceFacing, onlyUnclipped, occupancy, true))
            return true;
        ++k;
        if (!nextOccupiedSample(ray, tEnd, k, t, voxel, occupancy)) return false;
    }
}
#endif

void main()
{
    const vec2 ndc = pixelNdc(gl_FragCoord.xy);
    const VoxelRay ray = pixelRay(ndc);
    if (!(ray.tExit > ray.tEnter)) {
#ifdef OVERLAY_PASS
        fragColour = vec4(0.0);
#else
        fragColour = vec4(background, opacityInAlpha != 0 ? 0.0 : 1.0);
#endif
        return;
    }
#ifdef CLIP
    ClipState clip = beginClip(ray, ndc);
#endif

#ifdef MIP
    float maximum = 0.0;
    for (int k = 0;; ++k) {
        const float t = ray.tEnter + (float(k) + 0.5) * stepVoxels;
        if (!(t < ray.tExit)) break;
        const vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
#ifdef CLIP
        vec4 noOverlay = vec4(0.0); // MIP draws no overlay
        advanceClip(clip, ray, ndc, t, noOverlay);
        if (!clipVisible(clip, t, voxel)) continue;
#endif
        maximum = max(maximum, sampleVolume(voxel));
    }
    const vec4 sampleColour = classify(maximum);
    fragColour = vec4(sampleColour.rgb * sampleColour.a + (1.0 - sampleColour.a) * background,
                      opacityInAlpha != 0 ? sampleColour.a : 1.0);
#else
    vec4 accumulated = vec4(0.0);
    int k = 0;
#ifdef CLIP
    // Visibility is evaluated where it can change only; between those places the ray marches
    // a segment exactly as without clipping, and invisible stretches are jumped over: the ray
    // marches only inside the visible intervals (probing gets faster than no clipping).
    // A visible first sample is not behind a clip surface: only invisible-to-visible steps are.
    float tInvisible = ray.tEnter;
    bool wasVisible = true;
    float surfaceEnd = -NO_CROSSING;
    float surfaceFacing = 1.0;
    float t = ray.tEnter + 0.5 * stepVoxels;
    while (t < ray.tExit) {
        advanceClip(clip, ray, ndc, t, accumulated);
        if (accumulated.a >= earlyTerminationAlpha) break;
        const vec3 voxel = ray.originVoxel + t * ray.directionVoxel;
        bool visible;
        const float change = nextClipChange(clip, ray, k, t, stepVoxels, visible);
        if (!visible) {
            wasVisible = false;
#ifndef CLIP_EXEMPT
            if (!(change < ray.tExit)) break;
            k = max(k + 1, int(ceil((change - ray.tEnter) / stepVoxels - 0.5)));
            tInvisible = ray.tEnter + (float(k) - 0.5) * stepVoxels; // the last invisible sample
#endif
        } else {
#ifdef CLIP_SURFACE_SHADING
            if (!wasVisible) {
                // Lit with the normal of the surface the ray came in through, this deep behind it.
                const vec3 surfaceNormal = enteredSurfaceNormal(clip, tInvisible, t, voxel);
                surfaceEnd = surfaceNormal == vec3(0.0) ? -NO_CROSSING
                                                        : max(clip.lastT, tInvisible) + clipSurfaceShading;
                surfaceFacing = facingOf(surfaceNormal, ray.directionWorld);
            }
#endif
            wasVisible = true;
        }
#ifdef CLIP_EXEMPT
        // Clipped-away stretches are marched for the tags and overlays clip objects leave alone.
        if (marchSegment(ray, min(change, ray.tExit), k, accumulated, surfaceEnd, surfaceFacing,
                         !visible))
            break;
        if (!visible) tInvisible = ray.tEnter + (float(k) - 0.5) * stepVoxels;
#else
        if (visible && marchSegment(ray, min(change, ray.tExit), k, accumulated, surfaceEnd,
                                    surfaceFacing, false))
            break;
#endif
        t = ray.tEnter + (float(k) + 0.5) * stepVoxels;
        if (!(t < ray.tExit)) break;
    }
#else
    marchSegment(ray, ray.tExit, k, accumulated, -1e30, 1.0, false);
#endif
#ifdef OVERLAY_PASS
    fragColour = accumulated; // premultiplied, blended over the anatomy's picture
#else
    fragColour = vec4(accumulated.rgb + (1.0 - accumulated.a) * background,
                      opacityInAlpha != 0 ? accumulated.a : 1.0);
#endif
#endif
}
