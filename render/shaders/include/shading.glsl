// Blinn-Phong with a headlight (light and eye along the ray), two-sided, as the reference.

uniform vec4 lighting; // ambient, diffuse, specular, shininess

vec3 shade(vec3 colour, vec3 gradient, vec3 directionWorld)
{
    const float magnitude = length(gradient);
    const float facing = magnitude > 1e-12 ? abs(dot(gradient / magnitude, directionWorld)) : 1.0;
    return colour * (lighting.x + lighting.y * facing) + vec3(lighting.z * pow(facing, lighting.w));
}
