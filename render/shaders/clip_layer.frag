#version 450 core

// The nearest depth of a clip mesh (depth-single: all faces; depth-pair: front faces, then back
// faces, by culling).
layout(location = 0) out float layerDepth;

void main()
{
    layerDepth = gl_FragCoord.z;
}
