#include "volclip/render/ClipTransforms.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <memory>

using namespace volclip;
using namespace volclip::render;

namespace {

/// A volume of 2 mm voxels from the origin, and a clip object whose clip volume has 1 mm voxels
/// from (-10, -10, -10), 20 x 40 x 10 of them.
struct Scene {
    io::Grid volumeGrid;
    ClipObject object;
    Scene()
    {
        volumeGrid.dims = {32, 32, 32};
        volumeGrid.worldFromVoxel = glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
        auto volume = std::make_shared<ClipVolume>();
        volume->grid.dims = {20, 40, 10};
        volume->grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-10.0));
        object.technique = ClipTechnique::VoxelDistance;
        object.volume = volume;
    }
};

glm::vec3 apply(const glm::mat4& m, const glm::vec3& p)
{
    return glm::vec3(m * glm::vec4(p, 1.0f));
}

} // namespace

TEST(ClipTransformsTest, VolumeVoxelsMapOntoClipTextureCoordinatesThroughTheClipTransform)
{
    Scene scene;
    // Volume voxel (1, 2, 3) is at (2, 4, 6) mm, clip voxel (12, 14, 16): its texel's centre.
    const ClipObjectTransforms still = clipObjectTransforms(scene.object, scene.volumeGrid);
    const glm::vec3 expected = (glm::vec3(12, 14, 16) + 0.5f) / glm::vec3(20, 40, 10);
    const glm::vec3 at = apply(still.clipTextureFromVoxel, {1, 2, 3});
    for (int axis = 0; axis < 3; ++axis) EXPECT_NEAR(at[axis], expected[axis], 1e-6f) << axis;
    // Moving the object 4 mm along +x moves the same world point 4 clip voxels back along x.
    scene.object.worldFromObject = glm::translate(glm::dmat4(1.0), glm::dvec3(4.0, 0.0, 0.0));
    const ClipObjectTransforms moved = clipObjectTransforms(scene.object, scene.volumeGrid);
    EXPECT_NEAR(apply(moved.clipTextureFromVoxel, {1, 2, 3}).x, (8.5f) / 20.0f, 1e-6f);
    const glm::dvec3 objectPoint(moved.objectFromVoxel * glm::dvec4(1.0, 2.0, 3.0, 1.0));
    EXPECT_NEAR(objectPoint.x, -2.0, 1e-12);
    EXPECT_NEAR(objectPoint.y, 4.0, 1e-12);
    const glm::dvec3 eye(moved.objectFromWorld * glm::dvec4(4.0, 0.0, 0.0, 1.0));
    EXPECT_NEAR(glm::length(eye), 0.0, 1e-12);
}

TEST(ClipTransformsTest, GradientsPerTextureCoordinateBecomeGradientsPerMillimetre)
{
    Scene scene;
    const ClipObjectTransforms transforms = clipObjectTransforms(scene.object, scene.volumeGrid);
    // A field rising by 1 per texture coordinate along y rises by 1 / 40 per mm (1 mm voxels,
    // 40 of them).
    const glm::vec3 world = transforms.worldGradientFromTexture * glm::vec3(0.0f, 1.0f, 0.0f);
    EXPECT_NEAR(world.x, 0.0f, 1e-7f);
    EXPECT_NEAR(world.y, 1.0f / 40.0f, 1e-7f);
    EXPECT_NEAR(world.z, 0.0f, 1e-7f);
}

TEST(ClipTransformsTest, AnObjectWithoutAClipVolumeHasOnlyItsObjectTransforms)
{
    Scene scene;
    scene.object.volume = nullptr;
    scene.object.worldFromObject = glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
    const ClipObjectTransforms transforms = clipObjectTransforms(scene.object, scene.volumeGrid);
    EXPECT_EQ(transforms.clipTextureFromVoxel, glm::mat4(1.0f));
    // 2 mm voxels and a scale of 2: object units are volume voxels.
    EXPECT_NEAR(transforms.objectFromVoxel[0][0], 1.0, 1e-12);
}
