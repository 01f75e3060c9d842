#version 450 core

// A clip mesh in object space, drawn for its depth layers.
layout(location = VOLCLIP_ATTRIBUTE_POSITION) in vec3 positionObject;
uniform mat4 clipFromObject;
uniform mat4 worldFromObject;
out vec3 positionWorld;

void main()
{
    positionWorld = (worldFromObject * vec4(positionObject, 1.0)).xyz;
    gl_Position = clipFromObject * vec4(positionObject, 1.0);
}
