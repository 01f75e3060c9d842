#include "volclip/render/Fade.h"

#include <glm/gtc/matrix_transform.hpp>

namespace volclip::render {

glm::dmat4 fadeTextureFromVoxel(const FadeField& fade, const io::Grid& volumeGrid)
{
    const glm::dmat4 textureFromFadeVoxel =
        glm::scale(glm::dmat4(1.0), 1.0 / glm::dvec3(fade.grid.dims)) *
        glm::translate(glm::dmat4(1.0), glm::dvec3(0.5));
    return textureFromFadeVoxel * fade.grid.voxelFromWorld() * volumeGrid.worldFromVoxel;
}

float fadeWeightAt(const FadeField& fade, const glm::vec3& coordinate)
{
    const glm::ivec3 dims = fade.grid.dims;
    const glm::vec3 shifted = coordinate * glm::vec3(dims) - 0.5f;
    const glm::vec3 base = glm::floor(shifted);
    const glm::vec3 w = shifted - base;
    float value = 0.0f;
    for (int corner = 0; corner < 8; ++corner) {
        const glm::ivec3 offset{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
        const glm::ivec3 index = glm::clamp(glm::ivec3(base) + offset, glm::ivec3(0), dims - 1);
        const float weight = (offset.x ? w.x : 1.0f - w.x) * (offset.y ? w.y : 1.0f - w.y) *
                             (offset.z ? w.z : 1.0f - w.z);
        value += weight * float(fade.weights[fade.grid.index(index.x, index.y, index.z)]);
    }
    return value / 255.0f;
}

} // namespace volclip::render
