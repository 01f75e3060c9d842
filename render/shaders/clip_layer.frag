#version 450 core

// The nearest depth of a clip mesh (depth-single: all faces; depth-pair: front faces, then back
// faces, by culling), its world normal for clip-surface shading and the overlay, and in alpha
// its wireframe coverage.
#include "wireframe.glsl"

in vec3 positionWorld;
layout(location = VOLCLIP_OUTPUT_LAYER_DEPTH) out float layerDepth;
layout(location = VOLCLIP_OUTPUT_LAYER_NORMAL) out vec4 layerNormal;

void main()
{
    layerDepth = gl_FragCoord.z;
    // The triangle's plane; its sign does not matter, lighting is two-sided.
    layerNormal = vec4(normalize(cross(dFdx(positionWorld), dFdy(positionWorld))), wireCoverage());
}
