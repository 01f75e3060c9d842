#version 450 core

// View-aligned slicing (the paper's compositor): instance k is slice k, a triangle that covers
// the viewport; the fragment shader puts each fragment on the slice's plane.
flat out int slice;

void main()
{
    const vec2 corner = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
    slice = gl_InstanceID;
}
