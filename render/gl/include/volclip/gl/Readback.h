#pragma once

#include "volclip/io/Image.h"

#include <glm/glm.hpp>

namespace volclip::gl {

/// The bound read framebuffer's read buffer from (0, 0), `size` pixels, as an RGBA8 picture
/// with rows top to bottom (GL's run bottom to top). Requires a current context.
io::Image readPixels(glm::ivec2 size);

} // namespace volclip::gl
