// Clip objects (docs/clipping.md): each decides per sample whether it is inside; the region is their
// CSG combination, probe keeps it and cut removes it. Depth objects give sorted crossings along
// the ray from their depth layers (§3 single, §4/§5 pair, peel beyond the paper), voxel objects
// look their clip volume up (§6), through a matrix that carries the clip transform for free.

// Limits, bindings, technique and operation numbers: the prelude of VOLCLIP names that every
// shader gets (render/core Bindings.h).
#define NO_CROSSING 1e30

// The clip set's shape is compiled in, so the loops below unroll and every branch on a
// technique folds away (llvmpipe pays for shader code it never runs). Prepended as #defines
// (render/src ClipStage and the clip parts):
//   CLIP_COUNT (1..VOLCLIP_MAX_CLIP_OBJECTS), CLIP_TECHNIQUES and CLIP_OPERATIONS (one number
//   each, comma separated), CLIP_VOXEL_OBJECTS (true for an object of the voxel-volume family,
//   false for one of the depth-layer family), CLIP_PROBE (0 or 1);
//   CLIP_HAS_<NAME> for each technique present (the name of its number in the prelude), and
//   per family the list of them, CLIP_DEPTH_TECHNIQUES(X) and CLIP_VOXEL_TECHNIQUES(X), as
//   X(NAME) X(NAME)...;
//   CLIP_ANY_DEPTH, CLIP_ANY_VOXEL, CLIP_OVERLAY, CLIP_WIREFRAME, CLIP_SURFACE_SHADING and
//   CLIP_VOXEL_SKIPS (a voxel technique may skip samples) when the clip set has them.
// A technique's own code is in clip_<name>.glsl (included from clip_techniques.glsl, which
// render/core makes from the technique names), guarded by CLIP_HAS_<NAME>. It implements its
// family's hooks, which the family code below calls for the objects of that technique:
//   depth layers:  void clipDepthBegin_<NAME>(inout ClipState state, int i, VoxelRay ray, vec2 ndc)
//                  once the object's layers on this pixel are set up (next, last, inside);
//   voxel volumes: float clipVoxelSafeT_<NAME>(int i, vec3 coordinate, float value,
//                  vec3 directionVoxel): how far (ray parameter) a ray may go on from a lookup
//                  of `value` at lookup `coordinate` without its visibility changing (0: none).
const int clipTechnique[CLIP_COUNT] = int[CLIP_COUNT](CLIP_TECHNIQUES);
const int clipOperation[CLIP_COUNT] = int[CLIP_COUNT](CLIP_OPERATIONS);
const bool clipVoxelObject[CLIP_COUNT] = bool[CLIP_COUNT](CLIP_VOXEL_OBJECTS);
uniform int clipLayerFirst[VOLCLIP_MAX_CLIP_OBJECTS];
uniform int clipLayerCount[VOLCLIP_MAX_CLIP_OBJECTS];
uniform int clipEyeInside[VOLCLIP_MAX_CLIP_OBJECTS];
// Depth objects: the pixels (x0, y0, x1, y1) their layers were rendered in; none outside.
uniform ivec4 clipLayerRect[VOLCLIP_MAX_CLIP_OBJECTS];
uniform mat4 clipTextureFromVoxel[VOLCLIP_MAX_CLIP_OBJECTS];
// Voxel objects: the box (texture coordinates) outside which the clip volume is all outside.
uniform vec3 clipInsideLow[VOLCLIP_MAX_CLIP_OBJECTS];
uniform vec3 clipInsideHigh[VOLCLIP_MAX_CLIP_OBJECTS];

layout(binding = VOLCLIP_UNIT_CLIP_LAYERS) uniform sampler2DArray clipLayers;
layout(binding = VOLCLIP_UNIT_CLIP_LAYER_NORMALS) uniform sampler2DArray clipLayerNormals;
uniform float clipSurfaceShading; // voxels behind a clip surface lit with its normal
uniform vec4 clipOverlay;         // colour and opacity of the clip mesh overlay
uniform mat3 clipWorldGradientFromTexture[VOLCLIP_MAX_CLIP_OBJECTS];
// Binary objects: the clip volume (nearest). Distance objects: their inside box of it and a
// margin (render::ClipBoxField, trilinear). One byte per voxel either way.
layout(binding = VOLCLIP_UNIT_CLIP_VOLUMES) uniform sampler3D clipVolumes[VOLCLIP_MAX_CLIP_OBJECTS];
// The same textures, trilinear, for the clip surface normal (render::clipVolumeGradient): the
// central differences' offsets in lookup coordinates, and the factor per axis that makes the
// differences a gradient per clip texture coordinate.
layout(binding = VOLCLIP_UNIT_CLIP_LINEAR) uniform sampler3D clipLinear[VOLCLIP_MAX_CLIP_OBJECTS];
uniform vec3 clipGradientStep[VOLCLIP_MAX_CLIP_OBJECTS];
uniform vec3 clipGradientScale[VOLCLIP_MAX_CLIP_OBJECTS];

// Sized by CLIP_COUNT: the state lives in registers through the whole ray.
struct ClipState {
    int next[CLIP_COUNT];       // layer index of the next crossing
    int last[CLIP_COUNT];       // one past the object's last layer
    float nextT[CLIP_COUNT];    // ray parameter of that crossing
    bool inside[CLIP_COUNT];    // for depth objects: inside before nextT
    float boxIn[CLIP_COUNT];    // voxel objects: the ray's stretch through the inside box
    float boxOut[CLIP_COUNT];
    float lastT;        // the latest crossing passed (any depth object) and its normal
    vec3 lastNormal;
};

// Ray parameter (voxel units) of a window depth on this pixel's ray.
float crossingT(VoxelRay ray, vec2 ndc, float depth)
{
    if (depth >= 1.0) return NO_CROSSING;
    const vec4 worldH = worldFromClip * vec4(ndc, 2.0 * depth - 1.0, 1.0);
    const vec3 voxel = (voxelFromWorld * vec4(worldH.xyz / worldH.w, 1.0)).xyz;
    return dot(voxel - ray.originVoxel, ray.directionVoxel);
}

float layerT(VoxelRay ray, vec2 ndc, int layer)
{
    return crossingT(ray, ndc, texelFetch(clipLayers, ivec3(gl_FragCoord.xy, layer), 0).r);
}

bool isVoxelObject(int i) { return clipVoxelObject[i]; }

// Each technique's own code (its family's hooks).
#include "clip_techniques.glsl"

ClipState beginClip(VoxelRay ray, vec2 ndc)
{
    ClipState state;
    state.lastT = -NO_CROSSING;
    state.lastNormal = vec3(0.0);
    for (int i = 0; i < CLIP_COUNT; ++i) {
        state.next[i] = 0;
        state.last[i] = 0;
        state.nextT[i] = NO_CROSSING;
        state.inside[i] = false;
        state.boxIn[i] = NO_CROSSING;
        state.boxOut[i] = -NO_CROSSING;
        if (isVoxelObject(i)) {
            // Slabs of the inside box in clip texture space; the map from voxel space is affine,
            // so the ray parameter carries over.
            const vec3 origin = (clipTextureFromVoxel[i] * vec4(ray.originVoxel, 1.0)).xyz;
            const vec3 direction = mat3(clipTextureFromVoxel[i]) * ray.directionVoxel;
            const vec3 inverseDirection = 1.0 / direction;
            const vec3 t0 = (clipInsideLow[i] - origin) * inverseDirection;
            const vec3 t1 = (clipInsideHigh[i] - origin) * inverseDirection;
            const vec3 tMin = min(t0, t1);
            const vec3 tMax = max(t0, t1);
            const float tIn = max(max(tMin.x, tMin.y), tMin.z);
            const float tOut = min(min(tMax.x, tMax.y), tMax.z);
            // An empty inside (low above high) must not turn into a box by the min/max above.
            if (tIn < tOut && all(lessThan(clipInsideLow[i], clipInsideHigh[i]))) {
                state.boxIn[i] = tIn;
                state.boxOut[i] = tOut;
            }
            continue;
        }
        state.inside[i] = clipEyeInside[i] != 0;
        const ivec2 pixel = ivec2(gl_FragCoord.xy);
        const ivec4 rect = clipLayerRect[i];
        if (any(lessThan(pixel, rect.xy)) || any(greaterThanEqual(pixel, rect.zw))) continue;
        state.next[i] = clipLayerFirst[i];
        state.last[i] = clipLayerFirst[i] + clipLayerCount[i];
#define CLIP_DEPTH_BEGIN(NAME)                                                                  \
        if (clipTechnique[i] == VOLCLIP_TECHNIQUE_##NAME) clipDepthBegin_##NAME(state, i, ray, ndc);
        CLIP_DEPTH_TECHNIQUES(CLIP_DEPTH_BEGIN)
#undef CLIP_DEPTH_BEGIN
        state.nextT[i] = state.next[i] < state.last[i] ? layerT(ray, ndc, state.next[i]) : NO_CROSSING;
    }
    return state;
}

// Step the depth objects past every crossing at or before t; each crossing passed is drawn
// as the overlay surface when that is on (paper Fig. 7d), in front-to-back order because
// every sample before it has been composited already. The wireframe overlay takes its
// coverage from the layer's alpha (clip_layer.frag).
void advanceClip(inout ClipState state, VoxelRay ray, vec2 ndc, float t, inout vec4 accumulated)
{
#ifdef CLIP_ANY_DEPTH
    for (int i = 0; i < CLIP_COUNT; ++i) {
        if (isVoxelObject(i)) continue;
        while (state.nextT[i] <= t) {
#if defined(CLIP_SURFACE_SHADING) || defined(CLIP_OVERLAY)
            const vec4 normal = texelFetch(clipLayerNormals, ivec3(gl_FragCoord.xy, state.next[i]), 0);
#endif
#ifdef CLIP_SURFACE_SHADING
            if (state.nextT[i] > state.lastT) {
                state.lastT = state.nextT[i];
                state.lastNormal = normal.xyz;
            }
#endif
#ifdef CLIP_OVERLAY
#ifdef CLIP_WIREFRAME
            const float opacity = clipOverlay.a * normal.w;
#else
            const float opacity = clipOverlay.a;
#endif
            if (opacity > 0.0 && state.nextT[i] >= ray.tEnter && state.nextT[i] < ray.tExit)
                compositeFrontToBack(accumulated, shade(clipOverlay.rgb, normal.xyz, ray.directionWorld),
                                     opacity);
#endif
            state.inside[i] = !state.inside[i];
            state.next[i] += 1;
            state.nextT[i] = state.next[i] < state.last[i] ? layerT(ray, ndc, state.next[i])
                                                           : NO_CROSSING;
        }
    }
#endif
}

// World-space gradient of a voxel object's clip volume (its surface normal, up to sign and
// length) at a sample: six trilinear lookups, made only where a ray enters a visible stretch.
vec3 clipVolumeNormal(int i, vec3 voxel)
{
    const vec3 c = (clipTextureFromVoxel[i] * vec4(voxel, 1.0)).xyz;
    const vec3 h = clipGradientStep[i];
    const vec3 difference = vec3(
        texture(clipLinear[i], c + vec3(h.x, 0.0, 0.0)).r - texture(clipLinear[i], c - vec3(h.x, 0.0, 0.0)).r,
        texture(clipLinear[i], c + vec3(0.0, h.y, 0.0)).r - texture(clipLinear[i], c - vec3(0.0, h.y, 0.0)).r,
        texture(clipLinear[i], c + vec3(0.0, 0.0, h.z)).r - texture(clipLinear[i], c - vec3(0.0, 0.0, h.z)).r);
    return clipWorldGradientFromTexture[i] * (difference * clipGradientScale[i]);
}

// The normal of the clip surface a ray came through into a visible stretch starting at t,
// after invisible samples up to tBefore: a depth object's crossing in between, else the voxel
// object whose box holds t (a sample past the box is a voxel or more behind the surface).
vec3 enteredSurfaceNormal(ClipState state, float tBefore, float t, vec3 voxel)
{
    if (state.lastT > tBefore) return state.lastNormal;
#ifdef CLIP_ANY_VOXEL
    for (int i = 0; i < CLIP_COUNT; ++i)
        if (isVoxelObject(i) && t >= state.boxIn[i] && t < state.boxOut[i])
            return clipVolumeNormal(i, voxel);
#endif
    return vec3(0.0);
}


// Whether object i holds the sample at t (on a ray along directionVoxel); for voxel objects
// also how far (ray parameter) the ray goes on at least before it can leave or enter the
// object, by its technique's hook.
bool insideObject(ClipState state, int i, float t, vec3 voxel, vec3 directionVoxel, inout float safeT)
{
    if (!isVoxelObject(i)) return state.inside[i];
    if (!(t >= state.boxIn[i] && t < state.boxOut[i])) return false;
    const vec3 coordinate = (clipTextureFromVoxel[i] * vec4(voxel, 1.0)).xyz;
    const float value = texture(clipVolumes[i], coordinate).r;
#define CLIP_VOXEL_SAFE_T(NAME)                                                                 \
    if (clipTechnique[i] == VOLCLIP_TECHNIQUE_##NAME)                                           \
        safeT = min(safeT, clipVoxelSafeT_##NAME(i, coordinate, value, directionVoxel));
    CLIP_VOXEL_TECHNIQUES(CLIP_VOXEL_SAFE_T)
#undef CLIP_VOXEL_SAFE_T
    return value > 0.5;
}

bool clipVisible(ClipState state, float t, vec3 voxel, vec3 directionVoxel, inout float safeT)
{
    bool region = insideObject(state, 0, t, voxel, directionVoxel, safeT);
    for (int i = 1; i < CLIP_COUNT; ++i) {
        const bool inside = insideObject(state, i, t, voxel, directionVoxel, safeT);
        if (clipOperation[i] == VOLCLIP_OPERATION_UNION) region = region || inside;
        else if (clipOperation[i] == VOLCLIP_OPERATION_INTERSECTION) region = region && inside;
        else region = region && !inside;
    }
    return (CLIP_PROBE != 0) == region;
}

bool clipVisible(ClipState state, float t, vec3 voxel)
{
    float safeT = NO_CROSSING;
    return clipVisible(state, t, voxel, vec3(0.0), safeT);
}

// The visibility of sample k (at t), and past it where visibility can change next: the nearest
// pending crossing of a depth object, box entry or exit of a voxel object, or, while a voxel
// object's box holds t, half a step before the first later sample whose visibility differs,
// found by looking up the clip volumes alone (much cheaper than marching sample by sample),
// skipping as far as the voxel techniques' hooks allow. One call site of the lookups keeps the
// shader small.
float nextClipChange(ClipState state, VoxelRay ray, int k, float t, float step, out bool visible)
{
    float change = NO_CROSSING;
    bool inBox = false;
    for (int i = 0; i < CLIP_COUNT; ++i) {
        if (!isVoxelObject(i)) {
            change = min(change, state.nextT[i]);
        } else if (t < state.boxIn[i]) {
            change = min(change, state.boxIn[i]);
        } else if (t < state.boxOut[i]) {
            change = min(change, state.boxOut[i]);
            inBox = true;
        }
    }
    // Outside every box, sample k alone.
    const float end = inBox ? min(change, ray.tExit) : t;
    visible = true;
    for (int j = k;;) {
        const float tj = ray.tEnter + (float(j) + 0.5) * step;
        float safeT = NO_CROSSING;
        const bool v = clipVisible(state, tj, ray.originVoxel + tj * ray.directionVoxel,
                                   ray.directionVoxel, safeT);
        if (j == k) {
            visible = v;
        } else if (v != visible) {
            return tj - 0.5 * step;
        }
#ifdef CLIP_VOXEL_SKIPS
        // Every sample before t + safeT looks as sample j does.
        j += max(1, int(safeT / step));
#else
        ++j;
#endif
        if (!(ray.tEnter + (float(j) + 0.5) * step < end)) break;
    }
    return change;
}
