#pragma once

#include <glm/glm.hpp>

namespace volclip::render {

/// Pixels (x0, y0, x1, y1) of a `size` viewport the projection of a box (low, high corners, in
/// the space clipFromBox maps from) can cover, with a pixel of margin for rasterization at its
/// edges; the whole viewport when part of the box is at or behind the eye.
glm::ivec4 screenRect(const glm::dmat4& clipFromBox, const glm::dvec3& low, const glm::dvec3& high,
                      glm::ivec2 size);

inline bool isEmptyRect(const glm::ivec4& rect)
{
    return rect.z <= rect.x || rect.w <= rect.y;
}

} // namespace volclip::render
