#pragma once

#include "volclip/gl/GlObject.h"

#include <glm/glm.hpp>

#include <vector>

namespace volclip::render {

/// Rectangles are pixels (x0, y0, x1, y1) of a viewport; empty when x1 <= x0 or y1 <= y0.
inline bool isEmpty(glm::ivec4 rect)
{
    return rect.z <= rect.x || rect.w <= rect.y;
}

/// The parts of `whole` outside `inner` (inner inside whole): up to four bands, empty ones among
/// them when inner touches whole's edges.
std::vector<glm::ivec4> complementRects(glm::ivec4 whole, glm::ivec4 inner);

/// Draw `vertices` vertices `instances` times with `program` in each non-empty rectangle of
/// `viewport` (x, y, width, height), scissored to it; the whole viewport without a scissor (a
/// caller's own stays). The scissor state is left as it was.
void drawInRects(const gl::Program& program, const std::vector<glm::ivec4>& rects,
                 glm::ivec4 viewport, GLsizei vertices, GLsizei instances);

/// Clear each non-empty rectangle of `viewport` to `colour`, scissored to it.
void clearRects(const std::vector<glm::ivec4>& rects, glm::ivec4 viewport,
                const float (&colour)[4]);

} // namespace volclip::render
