#version 450 core

// The slices' front-to-back sum over the background.
layout(binding = VOLCLIP_UNIT_SLICES) uniform sampler2D slicesTexture;
uniform vec3 background;
uniform ivec2 viewportOrigin;
out vec4 fragColour;

void main()
{
    const vec4 accumulated = texelFetch(slicesTexture, ivec2(gl_FragCoord.xy) - viewportOrigin, 0);
    fragColour = vec4(accumulated.rgb + (1.0 - accumulated.a) * background, 1.0);
}
