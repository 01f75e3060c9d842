#include "clip/ScreenRect.h"

namespace volclip::render {

glm::ivec4 screenRect(const glm::dmat4& clipFromBox, const glm::dvec3& low, const glm::dvec3& high,
                      glm::ivec2 size)
{
    glm::dvec2 lo(1e300);
    glm::dvec2 hi(-1e300);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 p{(corner & 1) ? high.x : low.x, (corner & 2) ? high.y : low.y,
                           (corner & 4) ? high.z : low.z};
        const glm::dvec4 clip = clipFromBox * glm::dvec4(p, 1.0);
        if (clip.w <= 1e-9) return {0, 0, size.x, size.y};
        const glm::dvec2 window = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * glm::dvec2(size);
        lo = glm::min(lo, window);
        hi = glm::max(hi, window);
    }
    // One pixel of margin for rasterization at the rectangle's edge.
    const glm::ivec2 first = glm::clamp(glm::ivec2(glm::floor(lo)) - 1, glm::ivec2(0), size);
    const glm::ivec2 last = glm::clamp(glm::ivec2(glm::ceil(hi)) + 1, glm::ivec2(0), size);
    return {first.x, first.y, last.x, last.y};
}

} // namespace volclip::render
