#include "volclip/gl/Texture3D.h"

#include "volclip/gl/Debug.h"

#include <string>

namespace volclip::gl {

Texture createTexture3D(glm::ivec3 dims, GLenum internalFormat, GLenum pixelFormat,
                        GLenum pixelType, const void* data, const Sampling3D& sampling)
{
    Texture texture = createTexture(GL_TEXTURE_3D);
    glTextureStorage3D(texture.id(), 1, internalFormat, dims.x, dims.y, dims.z);
    // The largest allocations volclip makes: GL_OUT_OF_MEMORY shows up here.
    const std::string what = "allocating a " + std::to_string(dims.x) + "x" +
                             std::to_string(dims.y) + "x" + std::to_string(dims.z) + " 3D texture";
    throwOnGlError(what.c_str());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(texture.id(), 0, 0, 0, 0, dims.x, dims.y, dims.z, pixelFormat, pixelType,
                        data);
    glTextureParameteri(texture.id(), GL_TEXTURE_MIN_FILTER, sampling.filter);
    glTextureParameteri(texture.id(), GL_TEXTURE_MAG_FILTER, sampling.filter);
    for (GLenum axis : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTextureParameteri(texture.id(), axis, sampling.wrap);
    if (sampling.wrap == GL_CLAMP_TO_BORDER)
        glTextureParameterfv(texture.id(), GL_TEXTURE_BORDER_COLOR, &sampling.border[0]);
    return texture;
}

} // namespace volclip::gl
