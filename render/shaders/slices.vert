#version 450 core

// View-aligned slicing (the paper's compositor): instance k is slice k, a rectangle over the
// screen-space bounds of the volume's box (two triangles); the fragment shader puts each
// fragment on the slice's plane.
uniform vec4 proxyRect; // x0, y0, x1, y1 in normalized device coordinates
flat out int slice;

void main()
{
    const int corner = gl_VertexID < 3 ? gl_VertexID : gl_VertexID - 2; // 0 1 2, 1 2 3
    const vec2 at = vec2(float(corner & 1), float(corner >> 1));
    gl_Position = vec4(mix(proxyRect.xy, proxyRect.zw, at), 0.0, 1.0);
    slice = gl_InstanceID;
}
