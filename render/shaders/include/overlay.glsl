// Overlays (render::Overlay, OverlayStage): volumes on grids of their own in colour. Each one's
// texture holds (value, 1) where a voxel has a value and (0, 0) where not, with a (0, 0) border:
// filtered, g is the weight of the neighbours with a value and r / g their weighted mean, shown
// where g >= 0.5 (render::overlaySampleAt computes the same on the CPU).

layout(binding = VOLCLIP_UNIT_OVERLAY_VALUES) uniform sampler3D overlayValues[VOLCLIP_MAX_OVERLAYS];
// Row 2i: overlay i's map for values at and above 0; row 2i + 1: for values below 0.
layout(binding = VOLCLIP_UNIT_OVERLAY_COLOURS) uniform sampler1DArray overlayColours;
uniform int overlayCount;
uniform uint overlayDrawn;     // bit i: this program draws overlay i (its mode's program)
uniform uint overlayUnclipped; // bit i: clip objects leave overlay i whole
uniform mat4 overlayTextureFromVoxel[VOLCLIP_MAX_OVERLAYS];
uniform vec2 overlayThreshold[VOLCLIP_MAX_OVERLAYS]; // low, 1 / (high - low) (0: high == low)
uniform float overlayOpacity[VOLCLIP_MAX_OVERLAYS];  // per voxel's length

// The overlays drawn here at a sample `stepHere` voxels long, later ones over earlier ones,
// premultiplied; `onlyUnclipped`: the sample is clipped away, and only overlays left whole show.
// `occupancy`: the bits of the sample's block; where no overlay of this program can show, none
// is looked up. The test is in the loop's condition, not an `if` around it: llvmpipe runs both
// sides of a branch for all its SIMD lanes but a loop only while a lane is in it; a GPU skips
// it either way.
vec4 overlaysAt(vec3 voxel, float stepHere, bool onlyUnclipped, uint occupancy)
{
    vec4 sum = vec4(0.0);
    const bool here = (occupancy & OVERLAY_OCCUPIED) != 0u;
    for (int i = 0; here && i < overlayCount; ++i) {
        const uint bit = 1u << uint(i);
        if ((overlayDrawn & bit) == 0u) continue;
        if (onlyUnclipped && (overlayUnclipped & bit) == 0u) continue;
        const vec2 filtered =
            texture(overlayValues[i], (overlayTextureFromVoxel[i] * vec4(voxel, 1.0)).xyz).rg;
        if (!(filtered.g >= 0.5)) continue;
        const float value = filtered.r / filtered.g;
        const float magnitude = abs(value);
        const vec2 threshold = overlayThreshold[i];
        if (!(magnitude >= threshold.x)) continue;
        const float t = threshold.y > 0.0 ? clamp((magnitude - threshold.x) * threshold.y, 0.0, 1.0)
                                          : 1.0;
        const float texel = (t * float(VOLCLIP_COLOUR_MAP_SIZE - 1) + 0.5) /
                            float(VOLCLIP_COLOUR_MAP_SIZE);
        const vec3 colour =
            texture(overlayColours, vec2(texel, float(2 * i + (value < 0.0 ? 1 : 0)))).rgb;
        const float alpha = 1.0 - pow(1.0 - overlayOpacity[i], stepHere);
        sum = vec4(colour * alpha, alpha) + (1.0 - alpha) * sum;
    }
    return sum;
}

// The overlays (premultiplied) over a sample's colour and opacity within the sample, as colour
// and opacity (render::sampleOver).
vec4 overlaysOver(vec4 overlays, vec4 sampleColour)
{
    const float alpha = overlays.a + (1.0 - overlays.a) * sampleColour.a;
    if (!(alpha > 0.0)) return vec4(0.0);
    return vec4((overlays.rgb + (1.0 - overlays.a) * sampleColour.a * sampleColour.rgb) / alpha,
                alpha);
}
