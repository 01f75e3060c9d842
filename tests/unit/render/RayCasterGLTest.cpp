#include "ImageCompare.h"
#include "TestData.h"
#include "Tolerances.h"

#include "volclip/gl/Context.h"
#include "volclip/gl/Memory.h"
#include "volclip/io/Phantom.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <iostream>
#include <optional>

using namespace volclip;
using namespace volclip::render;

namespace {

class RayCasterGLTest : public ::testing::Test {
protected:
    void SetUp() override { context_ = gl::createHeadlessContext(); }
    void TearDown() override { context_.reset(); }

    /// GPU picture and reference picture of the same scene.
    std::pair<io::Image, io::Image> renderBoth(const io::Volume& volume, const TransferFunction& tf,
                                               const OrbitCamera& camera,
                                               const RenderSettings& settings)
    {
        RayCaster rayCaster(volume);
        rayCaster.setTransferFunction(tf);
        return {rayCaster.render(camera, settings),
                reference::renderReference({volume, tf, camera, settings})};
    }

    std::unique_ptr<gl::Context> context_;
};

struct PhantomScene {
    io::Phantom phantom = io::makePhantom(64);
    Window window{phantom.volume.minValue, phantom.volume.maxValue};
    OrbitCamera camera = OrbitCamera::framing(phantom.volume.grid);
    RenderSettings settings;
    PhantomScene()
    {
        settings.size = {128, 128};
        camera.azimuthDeg = 30.0;
        camera.elevationDeg = 20.0;
    }
};

} // namespace

TEST_F(RayCasterGLTest, ContextIsOpenGl45Core)
{
    GLint major = 0;
    GLint minor = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    glGetIntegerv(GL_MINOR_VERSION, &minor);
    EXPECT_GE(major * 10 + minor, 45) << context_->description();
}

TEST_F(RayCasterGLTest, ShadedCompositeMatchesTheReference)
{
    PhantomScene scene;
    const auto tf = transferFunctionPreset("mr-default", scene.window);
    const auto [gpu, cpu] = renderBoth(scene.phantom.volume, tf, scene.camera, scene.settings);
    EXPECT_GT(test::coverage(cpu), 0.12) << "the phantom must fill a good part of the picture";
    VOLCLIP_EXPECT_IMAGES_CLOSE("shaded-composite", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, TheImageCheckFailsOnAFlippedOrMirroredPicture)
{
    // Seeded defects: the GPU picture upside down (a read-back in GL's row order) or mirrored
    // (an x axis taken the wrong way round) must fail the check that the tests above pass.
    PhantomScene scene;
    const auto tf = transferFunctionPreset("mr-default", scene.window);
    const auto [gpu, cpu] = renderBoth(scene.phantom.volume, tf, scene.camera, scene.settings);
    ASSERT_TRUE(test::imagesWithin(gpu, cpu, test::kRoundingOnly));
    EXPECT_FALSE(test::imagesWithin(test::flippedRows(gpu), cpu, test::kRoundingOnly));
    EXPECT_FALSE(test::imagesWithin(test::mirroredColumns(gpu), cpu, test::kRoundingOnly));
}

TEST_F(RayCasterGLTest, TranslucentUnshadedMatchesTheReference)
{
    PhantomScene scene;
    scene.settings.shading = false;
    scene.settings.background = {0.1f, 0.2f, 0.3f};
    const auto tf = transferFunctionPreset("mr-translucent", scene.window);
    const auto [gpu, cpu] = renderBoth(scene.phantom.volume, tf, scene.camera, scene.settings);
    EXPECT_GT(test::coverage(cpu), 0.12);
    VOLCLIP_EXPECT_IMAGES_CLOSE("translucent-unshaded", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, MaximumIntensityProjectionMatchesTheReference)
{
    PhantomScene scene;
    const auto tf = transferFunctionPreset("mip", scene.window);
    const auto [gpu, cpu] = renderBoth(scene.phantom.volume, tf, scene.camera, scene.settings);
    EXPECT_GT(test::meanBrightness(cpu), 20.0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("mip", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, ObliqueAnisotropicGridMatchesTheReference)
{
    PhantomScene scene;
    io::Volume volume = scene.phantom.volume;
    // Rotated, mirrored and anisotropic, as scanner grids are: the world transform must be
    // honoured by sampling, gradients and the box.
    glm::dmat4 rotation =
        glm::rotate(glm::dmat4(1.0), glm::radians(25.0), glm::dvec3(0.3, 1.0, 0.2));
    volume.grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(10.0, -20.0, 5.0)) *
                                 rotation * glm::scale(glm::dmat4(1.0), glm::dvec3(-1.3, 0.9, 1.6));
    const OrbitCamera camera = OrbitCamera::framing(volume.grid);
    const auto tf = transferFunctionPreset("mr-default", scene.window);
    const auto [gpu, cpu] = renderBoth(volume, tf, camera, scene.settings);
    EXPECT_GT(test::coverage(cpu), 0.12);
    VOLCLIP_EXPECT_IMAGES_CLOSE("oblique-grid", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, EmptySpaceSkippingLeavesThePictureAsItIs)
{
    // With a transfer function that starts high, most blocks are empty and skipped; the GPU
    // picture must still equal the reference, which samples every step.
    PhantomScene scene;
    const io::Volume& volume = scene.phantom.volume;
    TransferFunction tf;
    const double low = volume.minValue + 0.7 * (volume.maxValue - volume.minValue);
    tf.points = {{low, {1.0, 0.8, 0.6}, 0.0}, {volume.maxValue, {1.0, 1.0, 1.0}, 0.6}};
    const auto [gpu, cpu] = renderBoth(volume, tf, scene.camera, scene.settings);
    EXPECT_GT(test::coverage(cpu), 0.02);
    VOLCLIP_EXPECT_IMAGES_CLOSE("empty-space-skipping", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, ARenderInBandsIsTheWholeRenderByteForByte)
{
    // An odd size, so that the last band is short and the bands' edges (multiples of 4 rows)
    // fall inside the phantom.
    PhantomScene scene;
    scene.settings.size = {131, 101};
    RayCaster rayCaster(scene.phantom.volume);
    rayCaster.setTransferFunction(transferFunctionPreset("mr-default", scene.window));
    const io::Image whole = rayCaster.render(scene.camera, scene.settings);
    int bands = 1;
    const std::optional<io::Image> banded =
        rayCaster.render(scene.camera, scene.settings, DrawInBands{8, [&](int rowsDone, int rows) {
                                                                       EXPECT_LT(rowsDone, rows);
                                                                       ++bands;
                                                                       return 12;
                                                                   }});
    ASSERT_TRUE(banded.has_value());
    EXPECT_GE(bands, 8);
    EXPECT_GT(test::coverage(whole), 0.12);
    EXPECT_TRUE(banded->rgba == whole.rgba) << "the bands drew another picture";

    // A band's callback that stops the frame: no picture, and the next render is whole again.
    int calls = 0;
    const std::optional<io::Image> stopped =
        rayCaster.render(scene.camera, scene.settings, DrawInBands{8, [&](int, int) {
                                                                       ++calls;
                                                                       return 0;
                                                                   }});
    EXPECT_FALSE(stopped.has_value());
    EXPECT_EQ(calls, 1);
    EXPECT_TRUE(rayCaster.render(scene.camera, scene.settings).rgba == whole.rgba);
}

TEST_F(RayCasterGLTest, Colin27MatchesTheReference)
{
    VOLCLIP_REQUIRE_MRICRON(path, "ch2.nii.gz");
    const io::Volume volume = io::readVolume(path);
    const auto tf =
        transferFunctionPreset("mr-default", {volume.minValue, volume.percentile(0.999)});
    OrbitCamera camera = OrbitCamera::framing(volume.grid);
    camera.azimuthDeg = 40.0;
    RenderSettings settings;
    settings.size = {128, 128};
    const auto [gpu, cpu] = renderBoth(volume, tf, camera, settings);
    EXPECT_GT(test::coverage(cpu), 0.2);
    VOLCLIP_EXPECT_IMAGES_CLOSE("colin27", gpu, cpu, test::kRoundingOnly);
}

TEST_F(RayCasterGLTest, SmallerStepsKeepTheSameOpacity)
{
    // Opacity is per voxel length: halving the step must not make the volume more opaque.
    PhantomScene scene;
    scene.settings.shading = false;
    const auto tf = transferFunctionPreset("mr-translucent", scene.window);
    RayCaster rayCaster(scene.phantom.volume);
    rayCaster.setTransferFunction(tf);
    const io::Image half = rayCaster.render(scene.camera, scene.settings);
    scene.settings.stepVoxels = 0.25f;
    const io::Image quarter = rayCaster.render(scene.camera, scene.settings);
    // Measured: max delta 1, object PSNR 56.7 dB; without the opacity correction the quarter
    // step's picture is far more opaque (OracleGLTest checks the correction in closed form).
    VOLCLIP_EXPECT_IMAGES_CLOSE(
        "step-invariance", quarter, half,
        {.maxChannelDelta = 3, .maxFailingFraction = 0.0, .minPsnrDb = 52.0});
}

namespace {

TEST(RayCasterBigVolumeGLTest, A512CubedVolumeRendersInTwoBytesPerVoxel)
{
    const auto context = gl::createHeadlessContext();
    const io::Volume volume = io::makePhantom(512).volume; // 256 MiB of voxels
    const std::size_t idle = gl::allocatedBytes();
    RayCaster rayCaster(volume);
    rayCaster.setTransferFunction(
        transferFunctionPreset("mr-default", {volume.minValue, volume.maxValue}));
    RenderSettings settings;
    settings.size = {96, 96};
    const io::Image image = rayCaster.render(OrbitCamera::framing(volume.grid), settings);
    EXPECT_GT(test::coverage(image), 0.1); // the head, framed: about 17 % of the picture
    // The volume at 2 bytes per voxel; the block grid, tables and framebuffer on top of it are
    // small (nothing else proportional to the volume). Measured by what the GL reports for every
    // live texture, buffer and renderbuffer, not by the ray caster's own account, which must
    // agree with it (the bench prints that account).
    const std::size_t used = gl::allocatedBytes() - idle;
    const double perVoxel = double(used) / double(volume.grid.voxelCount());
    std::cout << "[ memory   ] 512^3: " << perVoxel << " bytes per voxel as the GL reports them\n";
    EXPECT_GE(perVoxel, 2.0);
    EXPECT_LT(perVoxel, 2.01); // measured 2.0023
    EXPECT_NEAR(double(rayCaster.gpuBytes()), double(used), 0.005 * double(used));
}

} // namespace
