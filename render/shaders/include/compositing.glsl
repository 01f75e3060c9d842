// Front-to-back "over" compositing of non-premultiplied samples.

void compositeFrontToBack(inout vec4 accumulated, vec3 colour, float alpha)
{
    const float weight = (1.0 - accumulated.a) * alpha;
    accumulated.rgb += weight * colour;
    accumulated.a += weight;
}
