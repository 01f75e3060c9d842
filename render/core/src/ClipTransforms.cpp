#include "volclip/render/ClipTransforms.h"

#include <glm/gtc/matrix_transform.hpp>

namespace volclip::render {

ClipObjectTransforms clipObjectTransforms(const ClipObject& object, const io::Grid& volumeGrid)
{
    ClipObjectTransforms transforms;
    transforms.objectFromWorld = glm::inverse(object.worldFromObject);
    transforms.objectFromVoxel = transforms.objectFromWorld * volumeGrid.worldFromVoxel;
    if (!object.volume) return transforms;
    const io::Grid& clipGrid = object.volume->grid;
    // texture <- clip voxel <- object <- world <- volume voxel, in double, rounded once.
    const glm::dmat4 textureFromClipVoxel =
        glm::scale(glm::dmat4(1.0), 1.0 / glm::dvec3(clipGrid.dims)) *
        glm::translate(glm::dmat4(1.0), glm::dvec3(0.5));
    transforms.clipTextureFromVoxel =
        glm::mat4(textureFromClipVoxel * clipGrid.voxelFromWorld() * transforms.objectFromWorld *
                  volumeGrid.worldFromVoxel);
    // d texture / d world is the linear part of texture <- volume voxel <- world; a gradient
    // goes through its transpose. From the float matrix, as the lookups use it.
    transforms.worldGradientFromTexture = glm::mat3(glm::transpose(
        glm::dmat3(glm::dmat4(transforms.clipTextureFromVoxel) * volumeGrid.voxelFromWorld())));
    return transforms;
}

} // namespace volclip::render
