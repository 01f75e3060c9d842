#version 450 core

// A clip mesh in object space, drawn for one depth layer.
layout(location = 0) in vec3 positionObject;
uniform mat4 clipFromObject;

void main()
{
    gl_Position = clipFromObject * vec4(positionObject, 1.0);
}
