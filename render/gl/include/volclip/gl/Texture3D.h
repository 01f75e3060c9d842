#pragma once

#include "volclip/gl/GlObject.h"

#include <glm/glm.hpp>

namespace volclip::gl {

/// How a 3D texture is sampled: `filter` for minification and magnification, `wrap` on every
/// axis, `border` (RGBA) its colour when `wrap` is GL_CLAMP_TO_BORDER.
struct Sampling3D {
    GLint filter = GL_LINEAR;
    GLint wrap = GL_CLAMP_TO_EDGE;
    glm::vec4 border{0.0f};
};

/// A one-level 3D texture of `internalFormat` holding `data` (tightly packed texels of
/// `pixelFormat` and `pixelType`). Throws volclip::InternalError when the GL cannot allocate it
/// (GL_OUT_OF_MEMORY) or reports any other error. Requires a current context.
Texture createTexture3D(glm::ivec3 dims, GLenum internalFormat, GLenum pixelFormat,
                        GLenum pixelType, const void* data, const Sampling3D& sampling);

} // namespace volclip::gl
