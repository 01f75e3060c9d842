// Blinn-Phong with a headlight (light and eye along the ray), two-sided, as the reference.

uniform vec4 lighting; // ambient, diffuse, specular, shininess

// |cos| of the angle between a normal (any length; none counts as facing) and the ray.
float facingOf(vec3 gradient, vec3 directionWorld)
{
    const float magnitude = length(gradient);
    return magnitude > 1e-12 ? abs(dot(gradient / magnitude, directionWorld)) : 1.0;
}

vec3 shadeFacing(vec3 colour, float facing)
{
    return colour * (lighting.x + lighting.y * facing) + vec3(lighting.z * pow(facing, lighting.w));
}

vec3 shade(vec3 colour, vec3 gradient, vec3 directionWorld)
{
    return shadeFacing(colour, facingOf(gradient, directionWorld));
}
