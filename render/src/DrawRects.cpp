#include "DrawRects.h"

#include <algorithm>

namespace volclip::render {

namespace {

/// `draw` once for each non-empty rectangle inside `viewport`, scissored to it; the scissor
/// state is left as it was.
template <typename Draw>
void forEachScissored(const std::vector<glm::ivec4>& rects, glm::ivec4 viewport, Draw&& draw)
{
    if (std::all_of(rects.begin(), rects.end(), isEmpty)) return;
    GLint previous[4];
    glGetIntegerv(GL_SCISSOR_BOX, previous);
    const bool wasOn = glIsEnabled(GL_SCISSOR_TEST) == GL_TRUE;
    glEnable(GL_SCISSOR_TEST);
    for (const glm::ivec4& rect : rects) {
        if (isEmpty(rect)) continue;
        glScissor(viewport.x + rect.x, viewport.y + rect.y, rect.z - rect.x, rect.w - rect.y);
        draw();
    }
    glScissor(previous[0], previous[1], previous[2], previous[3]);
    if (!wasOn) glDisable(GL_SCISSOR_TEST);
}

} // namespace

std::vector<glm::ivec4> complementRects(glm::ivec4 whole, glm::ivec4 inner)
{
    if (isEmpty(inner)) return {whole};
    return {{whole.x, whole.y, whole.z, inner.y},  // below
            {whole.x, inner.w, whole.z, whole.w},  // above
            {whole.x, inner.y, inner.x, inner.w},  // left
            {inner.z, inner.y, whole.z, inner.w}}; // right
}

void drawInRects(const gl::Program& program, const std::vector<glm::ivec4>& rects,
                 glm::ivec4 viewport, GLsizei vertices, GLsizei instances)
{
    glUseProgram(program.id());
    const auto draw = [&] { glDrawArraysInstanced(GL_TRIANGLES, 0, vertices, instances); };
    // The whole viewport needs no scissor (and keeps a caller's own).
    if (rects.size() == 1 && rects[0] == glm::ivec4(0, 0, viewport.z, viewport.w)) {
        draw();
        return;
    }
    forEachScissored(rects, viewport, draw);
}

void clearRects(const std::vector<glm::ivec4>& rects, glm::ivec4 viewport, const float (&colour)[4])
{
    forEachScissored(rects, viewport, [&] { glClearBufferfv(GL_COLOR, 0, colour); });
}

} // namespace volclip::render
