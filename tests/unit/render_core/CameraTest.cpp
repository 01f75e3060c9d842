#include "volclip/render/Camera.h"
#include "volclip/render/RayGeometry.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace volclip;
using namespace volclip::render;

namespace {

io::Grid headGrid()
{
    io::Grid grid;
    grid.dims = {181, 217, 181};
    grid.worldFromVoxel[3] = glm::dvec4(-90.0, -126.0, -72.0, 1.0);
    return grid;
}

} // namespace

TEST(CameraTest, DefaultViewIsAnteriorWithSuperiorUp)
{
    const OrbitCamera camera = OrbitCamera::framing(headGrid());
    const glm::dvec3 toEye = glm::normalize(camera.eyeWorld() - camera.target);
    EXPECT_NEAR(toEye.y, 1.0, 1e-12);
    EXPECT_NEAR(camera.upWorld().z, 1.0, 1e-12);
    EXPECT_NEAR(camera.target.x, 0.0, 1e-9);
    EXPECT_NEAR(camera.target.y, -18.0, 1e-9);
}

TEST(CameraTest, PositiveAzimuthMovesTheEyeToThePatientsLeft)
{
    OrbitCamera camera = OrbitCamera::framing(headGrid());
    camera.azimuthDeg = 90.0;
    const glm::dvec3 toEye = glm::normalize(camera.eyeWorld() - camera.target);
    EXPECT_NEAR(toEye.x, -1.0, 1e-12); // RAS: left is -x
    camera.azimuthDeg = 0.0;
    camera.elevationDeg = 90.0;
    EXPECT_NEAR(glm::normalize(camera.eyeWorld() - camera.target).z, 1.0, 1e-12);
}

TEST(CameraTest, FramingFitsTheBoundingSphereAndZoomNarrowsTheAngle)
{
    const io::Grid grid = headGrid();
    OrbitCamera camera = OrbitCamera::framing(grid);
    const double radius = boundingRadiusMm(grid);
    EXPECT_NEAR(radius, 0.5 * std::sqrt(181.0 * 181 + 217.0 * 217 + 181.0 * 181), 1e-9);
    EXPECT_NEAR(camera.distanceMm * std::sin(glm::radians(15.0)), radius, 1e-9);
    camera.zoom = 2.0;
    EXPECT_NEAR(std::tan(glm::radians(camera.effectiveViewAngleDeg() / 2)),
                std::tan(glm::radians(15.0)) / 2.0, 1e-12);
}

TEST(CameraTest, CentralRayHitsTheVolumeCentreAndCornerRaysMissIt)
{
    const io::Grid grid = headGrid();
    const OrbitCamera camera = OrbitCamera::framing(grid);
    // An odd size puts a pixel centre on the optical axis.
    const RayGeometry geometry = RayGeometry::make(grid, camera, {65, 65});
    const VoxelRay centre = geometry.ray(32, 32);
    ASSERT_TRUE(centre.hitsVolume());
    // It passes through the middle of the box and enters through the anterior face (y = 216.5).
    const glm::vec3 mid =
        centre.originVoxel + 0.5f * (centre.tEnter + centre.tExit) * centre.directionVoxel;
    EXPECT_NEAR(mid.x, 90.0f, 1e-2f);
    EXPECT_NEAR(mid.z, 90.0f, 1e-2f);
    const glm::vec3 entry = centre.originVoxel + centre.tEnter * centre.directionVoxel;
    EXPECT_NEAR(entry.y, 216.5f, 1e-2f);
    EXPECT_NEAR(centre.tExit - centre.tEnter, 217.0f, 1.0f);
    EXPECT_FALSE(geometry.ray(0, 0).hitsVolume());
}
