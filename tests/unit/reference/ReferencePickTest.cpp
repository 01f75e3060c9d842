// What a pixel's ray shows first (reference::pickReference, the viewer's 3D readout and 3D
// measurements), held to a pinhole camera and ray-sphere and ray-plane intersection written here.

#include "Pinhole.h"

#include "volclip/io/Volume.h"
#include "volclip/reference/ReferenceRenderer.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

namespace volclip::test {
namespace {

using namespace volclip::render;

constexpr double kRadiusMm = 20.0;

/// A ball of radius 20 mm (intensity 1000) in a 64 mm cube of 1 mm voxels centred on the origin;
/// outside it, 0.
io::Volume ball()
{
    io::Volume volume;
    volume.grid.dims = {64, 64, 64};
    volume.grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-31.5));
    volume.stored.resize(volume.grid.voxelCount());
    for (int z = 0; z < 64; ++z)
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x)
                volume.stored[volume.grid.index(x, y, z)] =
                    glm::length(glm::dvec3(x, y, z) - glm::dvec3(31.5)) < kRadiusMm ? 1000 : 0;
    volume.minValue = 0;
    volume.maxValue = 1000;
    return volume;
}

/// Opaque from 400 up, nothing below: the first visible sample is where the trilinear field
/// crosses 400, within a voxel of the ball's surface.
TransferFunction stepTf()
{
    TransferFunction tf;
    tf.points = {{0.0, glm::dvec3(1.0), 0.0},
                 {399.0, glm::dvec3(1.0), 0.0},
                 {400.0, glm::dvec3(1.0), 0.5},
                 {1000.0, glm::dvec3(1.0), 0.5}};
    tf.shading = false;
    return tf;
}

struct PickCase {
    io::Volume volume = ball();
    OrbitCamera camera = OrbitCamera::framing(volume.grid);
    RenderSettings settings;

    PickCase()
    {
        camera.azimuthDeg = 30.0;
        camera.elevationDeg = 15.0;
        settings.size = {64, 48};
        settings.stepVoxels = 0.25f;
        settings.shading = false;
    }

    Pinhole pinhole() const { return Pinhole::of(camera, settings.size); }

    reference::RayPick pick(glm::ivec2 pixel, const ClipSet& clips = {}) const
    {
        return reference::pickReference({volume, stepTf(), camera, settings, clips}, pixel);
    }
};

TEST(ReferencePickTest, APixelOverTheBallPicksItsSurfaceOnThatPixelsRay)
{
    const PickCase c;
    const Pinhole pinhole = c.pinhole();
    const glm::dvec3 eye = pinhole.eye;
    int hits = 0;
    for (const glm::ivec2 pixel : {glm::ivec2(32, 24), glm::ivec2(26, 20), glm::ivec2(38, 29),
                                   glm::ivec2(30, 16), glm::ivec2(2, 2), glm::ivec2(63, 47)}) {
        SCOPED_TRACE(testing::Message() << "pixel " << pixel.x << "," << pixel.y);
        const glm::dvec3 direction = pinhole.direction(pixel.x, pixel.y);
        const std::optional<Interval> sphere =
            sphereInterval(eye, direction, glm::dvec3(0.0), kRadiusMm);
        const reference::RayPick pick = c.pick(pixel);
        // Rays that miss the ball by more than a voxel show nothing; ones through it, its front.
        const bool throughBall =
            sphereInterval(eye, direction, glm::dvec3(0.0), kRadiusMm - 1.0).has_value();
        const bool pastBall =
            !sphereInterval(eye, direction, glm::dvec3(0.0), kRadiusMm + 1.0).has_value();
        if (pastBall) {
            EXPECT_FALSE(pick.hit);
            continue;
        }
        if (!throughBall) continue; // grazing: either is right
        ASSERT_TRUE(pick.hit);
        ++hits;
        // On the pixel's ray: no further from it than the step's rounding.
        const glm::dvec3 along = pick.worldMm - eye;
        EXPECT_LT(glm::length(along - glm::dot(along, direction) * direction), 0.05);
        // At the ball's front surface, to within a voxel (the trilinear field's 400 crossing).
        EXPECT_NEAR(glm::length(pick.worldMm - eye), sphere->near, 1.0);
        // Depth: from where the ray enters the volume's box to the surface.
        const std::optional<Interval> box =
            boxInterval(eye, direction, glm::dvec3(-32.0), glm::dvec3(32.0));
        ASSERT_TRUE(box.has_value());
        EXPECT_NEAR(pick.depthMm, sphere->near - box->near, 1.0);
    }
    EXPECT_GE(hits, 3) << "the test's pixels miss the ball";
    // Off the picture: no pick.
    EXPECT_FALSE(c.pick({64, 10}).hit);
    EXPECT_FALSE(c.pick({-1, 10}).hit);
}

TEST(ReferencePickTest, ACutBallIsPickedOnItsCutFaceNotOnTheSurfaceCutAway)
{
    const PickCase c;
    // A plane through the centre keeping x > 5: looking from azimuth 30 (towards the patient's
    // left, -x, of the front), the centre pixel's ray meets the cut face x = 5.
    ClipSet clips;
    clips.planes.push_back({glm::dvec3(5.0, 0.0, 0.0), glm::dvec3(1.0, 0.0, 0.0)});
    const glm::ivec2 pixel(32, 24);
    const reference::RayPick uncut = c.pick(pixel);
    const reference::RayPick cut = c.pick(pixel, clips);
    ASSERT_TRUE(uncut.hit);
    ASSERT_TRUE(cut.hit);
    EXPECT_LT(uncut.worldMm.x, 0.0) << "the front of the ball faces -x at azimuth 30";
    EXPECT_NEAR(cut.worldMm.x, 5.0, 0.3) << "the first sample past the plane";
    EXPECT_GT(cut.depthMm, uncut.depthMm + 5.0);
}

} // namespace
} // namespace volclip::test
