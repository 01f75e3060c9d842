#pragma once

#include <glm/glm.hpp>

namespace volclip::render {

/// GL_LINEAR at `position` in texel index space (texel centres at integers): the 8 texels
/// around it, weighted trilinearly, in corner order x, then y, then z. `texel(glm::ivec3)` gives
/// any texel, outside the grid too: it decides the wrap mode (clamp to edge, a border).
template <class TexelAt>
auto trilinearAt(const glm::vec3& position, const TexelAt& texel)
{
    const glm::vec3 base = glm::floor(position);
    const glm::vec3 w = position - base;
    decltype(texel(glm::ivec3(0)) * 1.0f) value{0.0f};
    for (int corner = 0; corner < 8; ++corner) {
        const glm::ivec3 offset{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
        const float weight = (offset.x ? w.x : 1.0f - w.x) * (offset.y ? w.y : 1.0f - w.y) *
                             (offset.z ? w.z : 1.0f - w.z);
        value += weight * texel(glm::ivec3(base) + offset);
    }
    return value;
}

} // namespace volclip::render
