#include "volclip/render/Fade.h"

#include "volclip/render/Trilinear.h"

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
    const auto texel = [&](const glm::ivec3& index) { // GL_CLAMP_TO_EDGE
        const glm::ivec3 i = glm::clamp(index, glm::ivec3(0), dims - 1);
        return float(fade.weights[fade.grid.index(i.x, i.y, i.z)]);
    };
    return trilinearAt(coordinate * glm::vec3(dims) - 0.5f, texel) / 255.0f;
}

} // namespace volclip::render
