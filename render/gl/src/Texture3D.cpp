#include "volclip/gl/Texture3D.h"

namespace volclip::gl {

Texture createTexture3D(glm::ivec3 dims, GLenum internalFormat, GLenum pixelFormat, GLenum pixelType,
                        const void* data, const Sampling3D& sampling)
{
    Texture texture = createTexture(GL_TEXTURE_3D);
    glTextureStorage3D(texture.id(), 1, internalFormat, dims.x, dims.y, dims.z);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(texture.id(), 0, 0, 0, 0, dims.x, dims.y, dims.z, pixelFormat, pixelType, data);
    glTextureParameteri(texture.id(), GL_TEXTURE_MIN_FILTER, sampling.filter);
    glTextureParameteri(texture.id(), GL_TEXTURE_MAG_FILTER, sampling.filter);
    for (GLenum axis : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTextureParameteri(texture.id(), axis, sampling.wrap);
    if (sampling.wrap == GL_CLAMP_TO_BORDER)
        glTextureParameterfv(texture.id(), GL_TEXTURE_BORDER_COLOR, &sampling.border[0]);
    return texture;
}

} // namespace volclip::gl
