// What both compositors (raycast.frag, slices.frag) share: the volume, its classification,
// lighting and empty-space skipping, then each ray-caster stage's own GLSL under the #define
// the stage adds (render/src/stages; a new stage adds its line here). The slicing compositor's
// own is slices.vert.
#include "volume.glsl"
#include "transfer_function.glsl"
#include "shading.glsl"
#include "compositing.glsl"
#include "occupancy.glsl"
#ifdef CLIP
#include "clip.glsl"
#endif
#ifdef TAGS
#include "tags.glsl"
#endif
#ifdef FADE
#include "fade.glsl"
#endif
#ifdef OVERLAYS
#include "overlay.glsl"
#endif
// Clipped-away stretches are marched for what clip objects leave alone: some tags, some overlays.
#if defined(TAG_CLIP_EXEMPT) || defined(OVERLAY_CLIP_EXEMPT)
#define CLIP_EXEMPT
#endif
