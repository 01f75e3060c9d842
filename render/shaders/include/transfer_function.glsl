// The baked transfer table as a linearly filtered 1D texture (TransferTable::coordinateMapping
// gives the affine map from a normalized volume sample to its texture coordinate).

layout(binding = VOLCLIP_UNIT_TRANSFER) uniform sampler1D transferTexture;
uniform float transferScale;  // table coordinate per normalized intensity
uniform float transferOffset;

vec4 classify(float normalizedIntensity)
{
    return texture(transferTexture, normalizedIntensity * transferScale + transferOffset);
}
