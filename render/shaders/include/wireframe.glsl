// Wireframe coverage of a clip-mesh fragment for the clip-surface overlay: 1 on an edge of its
// triangle, fading to 0 about one pixel away. The distance to the edges is measured in window
// space, as in single-pass wireframe rendering (Baerentzen et al., 2006), here from the mesh
// buffers and gl_PrimitiveID instead of a geometry shader.
layout(std430, binding = VOLCLIP_BUFFER_MESH_POSITIONS) readonly buffer MeshPositions { float meshPositions[]; };
layout(std430, binding = VOLCLIP_BUFFER_MESH_TRIANGLES) readonly buffer MeshTriangles { uint meshTriangles[]; };
uniform mat4 clipFromObject;
uniform int wireframe;      // 0: no wireframe (coverage 0)
uniform vec2 layerViewport; // width, height in pixels

// Window position of a mesh vertex; w <= 0 (at or behind the eye) gives no position.
bool windowPosition(uint vertex, out vec2 window)
{
    const vec3 p = vec3(meshPositions[3u * vertex], meshPositions[3u * vertex + 1u],
                        meshPositions[3u * vertex + 2u]);
    const vec4 clip = clipFromObject * vec4(p, 1.0);
    window = (clip.xy / clip.w * 0.5 + 0.5) * layerViewport;
    return clip.w > 1e-6;
}

float edgeDistance(vec2 a, vec2 b, vec2 p)
{
    const vec2 edge = b - a;
    const float length2 = dot(edge, edge);
    if (length2 < 1e-12) return length(p - a);
    const vec2 offset = p - a;
    return abs(edge.x * offset.y - edge.y * offset.x) / sqrt(length2);
}

float wireCoverage()
{
    if (wireframe == 0) return 0.0;
    const uint first = 3u * uint(gl_PrimitiveID);
    vec2 a, b, c;
    if (!windowPosition(meshTriangles[first], a) || !windowPosition(meshTriangles[first + 1u], b) ||
        !windowPosition(meshTriangles[first + 2u], c))
        return 0.0;
    const vec2 p = gl_FragCoord.xy;
    const float d = min(min(edgeDistance(a, b, p), edgeDistance(b, c, p)), edgeDistance(c, a, p));
    return 1.0 - smoothstep(0.5, 1.5, d);
}
