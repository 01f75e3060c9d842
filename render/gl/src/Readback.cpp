#include "volclip/gl/Readback.h"

#include <epoxy/gl.h>

#include <cstring>
#include <vector>

namespace volclip::gl {

io::Image readPixels(glm::ivec2 size)
{
    io::Image image(size.x, size.y);
    std::vector<std::uint8_t> bottomUp(image.rgba.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, size.x, size.y, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    const std::size_t rowBytes = std::size_t(size.x) * 4;
    for (int y = 0; y < size.y; ++y)
        std::memcpy(&image.rgba[std::size_t(y) * rowBytes],
                    &bottomUp[std::size_t(size.y - 1 - y) * rowBytes], rowBytes);
    return image;
}

} // namespace volclip::gl
