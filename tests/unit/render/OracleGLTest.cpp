// Oracles that share no code with the renderer: where a world point appears (a pinhole camera
// written here), what a ray through a constant medium composites to (the emission-absorption
// formula), what MIP shows (a known maximum), and what a clip object leaves of a constant
// volume (ray-sphere and ray-box intersection). The GPU ray caster and the CPU reference are
// both held to them; each check is also shown to fail on a seeded defect.

#include "ImageCompare.h"
#include "Pinhole.h"

#include "volclip/gl/Context.h"
#include "volclip/io/Volume.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Shape.h"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <array>
#include <functional>
#include <iostream>
#include <sstream>

namespace volclip::test {
namespace {

using namespace volclip::render;

/// A volume whose stored values are the intensities (scale 1, offset 0).
io::Volume volumeOf(const io::Grid& grid, const std::function<std::uint16_t(glm::ivec3)>& intensity)
{
    io::Volume volume;
    volume.grid = grid;
    volume.stored.resize(grid.voxelCount());
    for (int z = 0; z < grid.dims.z; ++z)
        for (int y = 0; y < grid.dims.y; ++y)
            for (int x = 0; x < grid.dims.x; ++x)
                volume.stored[grid.index(x, y, z)] = intensity({x, y, z});
    const auto [low, high] = std::minmax_element(volume.stored.begin(), volume.stored.end());
    volume.minValue = *low;
    volume.maxValue = *high;
    return volume;
}

/// Two control points: colour and opacity per voxel length linear in between.
TransferFunction linearTf(glm::dvec3 colourAt0, double opacityAt0, glm::dvec3 colourAt1000,
                          double opacityAt1000)
{
    TransferFunction tf;
    tf.points = {{0.0, colourAt0, opacityAt0}, {1000.0, colourAt1000, opacityAt1000}};
    tf.shading = false;
    return tf;
}

/// The test's own reading of a linear transfer function between 0 and 1000.
glm::dvec4 linearTfAt(const TransferFunction& tf, double value)
{
    const double w = value / 1000.0;
    return glm::mix(glm::dvec4(tf.points[0].colour, tf.points[0].opacity),
                    glm::dvec4(tf.points[1].colour, tf.points[1].opacity), w);
}

/// A pixel's colour on 0..255 as doubles.
glm::dvec3 rgbAt(const io::Image& image, int x, int y)
{
    const std::uint8_t* p = image.pixel(x, y);
    return {p[0], p[1], p[2]};
}

class OracleGLTest : public ::testing::Test {
protected:
    void SetUp() override { context_ = gl::createHeadlessContext(); }

    io::Image gpu(const io::Volume& volume, const TransferFunction& tf, const OrbitCamera& camera,
                  const RenderSettings& settings, const ClipSet& clips = {})
    {
        RayCaster rayCaster(volume);
        rayCaster.setTransferFunction(tf);
        rayCaster.setClipSet(clips);
        return rayCaster.render(camera, settings);
    }

    std::unique_ptr<gl::Context> context_;
};

// --- Projection and orientation -----------------------------------------------------------

/// Brightness-weighted centres of the 8-connected groups of pixels brighter than `threshold`.
std::vector<glm::dvec2> brightSpots(const io::Image& image, int threshold)
{
    const auto brightness = [&](int x, int y) {
        const std::uint8_t* p = image.pixel(x, y);
        return int(std::max({p[0], p[1], p[2]}));
    };
    std::vector<char> seen(std::size_t(image.width) * image.height, 0);
    std::vector<glm::dvec2> spots;
    for (int y0 = 0; y0 < image.height; ++y0)
        for (int x0 = 0; x0 < image.width; ++x0) {
            if (seen[std::size_t(y0) * image.width + x0] || brightness(x0, y0) <= threshold)
                continue;
            glm::dvec2 sum(0.0);
            double weight = 0.0;
            std::vector<glm::ivec2> stack{{x0, y0}};
            seen[std::size_t(y0) * image.width + x0] = 1;
            while (!stack.empty()) {
                const glm::ivec2 p = stack.back();
                stack.pop_back();
                const double w = brightness(p.x, p.y) - threshold;
                sum += w * (glm::dvec2(p) + 0.5);
                weight += w;
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const glm::ivec2 q = p + glm::ivec2(dx, dy);
                        if (q.x < 0 || q.y < 0 || q.x >= image.width || q.y >= image.height)
                            continue;
                        char& visited = seen[std::size_t(q.y) * image.width + q.x];
                        if (visited || brightness(q.x, q.y) <= threshold) continue;
                        visited = 1;
                        stack.push_back(q);
                    }
            }
            spots.push_back(sum / weight);
        }
    return spots;
}

/// Whether the picture shows exactly one bright spot within `maxPixels` of each expected place.
::testing::AssertionResult spotsAt(const io::Image& image, const std::vector<glm::dvec2>& expected,
                                   double maxPixels)
{
    const std::vector<glm::dvec2> spots = brightSpots(image, 40);
    std::ostringstream text;
    text << spots.size() << " spots for " << expected.size() << " voxels;";
    bool ok = spots.size() == expected.size();
    for (const glm::dvec2& place : expected) {
        double nearest = 1e300;
        glm::dvec2 found(0.0);
        for (const glm::dvec2& spot : spots)
            if (glm::distance(spot, place) < nearest) {
                nearest = glm::distance(spot, place);
                found = spot;
            }
        text << " (" << place.x << ", " << place.y << ") -> " << nearest << " px;";
        ok = ok && nearest <= maxPixels;
    }
    return ok ? ::testing::AssertionSuccess() << text.str()
              : ::testing::AssertionFailure() << text.str();
}

struct ProjectionCase {
    std::string name;
    io::Volume volume;
    OrbitCamera camera;
    RenderSettings settings;
    std::vector<glm::dvec2> expected; ///< where the pinhole puts each bright voxel
};

/// Single bright voxels (intensity 1000 on 0) at index positions that no view lines up, on a
/// grid of 28 x 24 x 20 voxels with the given world transform.
const std::array<glm::ivec3, 5> kBrightVoxels{
    {{4, 5, 3}, {23, 6, 15}, {7, 19, 13}, {20, 18, 5}, {13, 11, 9}}};

std::vector<ProjectionCase> projectionCases()
{
    const glm::dmat4 rotation =
        glm::rotate(glm::dmat4(1.0), glm::radians(30.0), glm::normalize(glm::dvec3(1.0, 2.0, 0.5)));
    const std::pair<const char*, glm::dmat4> grids[] = {
        {"anisotropic", glm::translate(glm::dmat4(1.0), glm::dvec3(12.0, -7.0, 20.0)) *
                            glm::scale(glm::dmat4(1.0), glm::dvec3(1.5, 0.8, 2.2))},
        // x and z run against RAS, as in LPS-ordered DICOM or radiological NIfTI files.
        {"flipped", glm::translate(glm::dmat4(1.0), glm::dvec3(-30.0, 4.0, 11.0)) *
                        glm::scale(glm::dmat4(1.0), glm::dvec3(-1.2, 1.0, -1.0))},
        {"oblique", glm::translate(glm::dmat4(1.0), glm::dvec3(5.0, 9.0, -14.0)) * rotation *
                        glm::scale(glm::dmat4(1.0), glm::dvec3(1.1, -0.9, 1.6))},
    };
    struct View {
        const char* name;
        double azimuth, elevation, zoom;
        glm::dvec3 pan, viewUp, front;
        glm::ivec2 size;
    };
    const View views[] = {
        {"front", 0.0, 0.0, 1.0, {0, 0, 0}, {0, 0, 1}, {0, 1, 0}, {160, 96}},
        {"turned-zoomed-panned",
         35.0,
         20.0,
         1.25,
         {4.0, -3.0, 2.0},
         {0, 0, 1},
         {0, 1, 0},
         {120, 144}},
        {"behind-below", -160.0, -20.0, 0.9, {0, 0, 0}, {0, 0, 1}, {0, 1, 0}, {128, 128}},
        {"other-up-and-front",
         55.0,
         55.0,
         1.2,
         {-3.0, 2.0, 5.0},
         {0.2, 1.0, 0.3},
         {1.0, 0.0, 0.2},
         {144, 96}},
    };
    std::vector<ProjectionCase> cases;
    for (const auto& [gridName, worldFromVoxel] : grids)
        for (const View& view : views) {
            ProjectionCase c;
            c.name = std::string(gridName) + "/" + view.name;
            io::Grid grid;
            grid.dims = {28, 24, 20};
            grid.worldFromVoxel = worldFromVoxel;
            c.volume = volumeOf(grid, [](glm::ivec3 v) {
                return std::uint16_t(std::find(kBrightVoxels.begin(), kBrightVoxels.end(), v) !=
                                             kBrightVoxels.end()
                                         ? 1000
                                         : 0);
            });
            c.camera = OrbitCamera::framing(grid);
            c.camera.azimuthDeg = view.azimuth;
            c.camera.elevationDeg = view.elevation;
            c.camera.zoom = view.zoom;
            c.camera.target += view.pan;
            c.camera.viewUp = view.viewUp;
            c.camera.front = view.front;
            c.settings.size = view.size;
            c.settings.shading = false;
            const Pinhole pinhole = Pinhole::of(c.camera, view.size);
            for (const glm::ivec3& voxel : kBrightVoxels)
                c.expected.push_back(pinhole.project(
                    glm::dvec3(worldFromVoxel * glm::dvec4(glm::dvec3(voxel), 1.0))));
            cases.push_back(std::move(c));
        }
    return cases;
}

/// How far a spot may lie from the pinhole's place: measured at most 0.10 px over every case,
/// GPU and reference. A third of a pixel still catches a convention that is off by half a pixel
/// (pixel corners taken for centres).
constexpr double kSpotPixels = 0.35;

TransferFunction brightVoxelTf()
{
    TransferFunction tf = linearTf({1.0, 1.0, 1.0}, 0.0, {1.0, 1.0, 1.0}, 1.0);
    tf.mode = RenderMode::MaximumIntensity;
    return tf;
}

TEST_F(OracleGLTest, BrightVoxelsAppearWhereAPinholeCameraPutsThem)
{
    double worst = 0.0;
    for (const ProjectionCase& c : projectionCases()) {
        SCOPED_TRACE(c.name);
        // The case must be able to fail: every voxel well inside the picture, none near another.
        for (std::size_t i = 0; i < c.expected.size(); ++i) {
            ASSERT_GT(std::min(c.expected[i].x, c.expected[i].y), 4.0);
            ASSERT_LT(c.expected[i].x, c.settings.size.x - 4.0);
            ASSERT_LT(c.expected[i].y, c.settings.size.y - 4.0);
            for (std::size_t j = 0; j < i; ++j)
                ASSERT_GT(glm::distance(c.expected[i], c.expected[j]), 9.0);
        }
        const TransferFunction tf = brightVoxelTf();
        const io::Image onGpu = gpu(c.volume, tf, c.camera, c.settings);
        const io::Image onCpu = reference::renderReference({c.volume, tf, c.camera, c.settings});
        EXPECT_TRUE(spotsAt(onGpu, c.expected, kSpotPixels)) << "GPU";
        EXPECT_TRUE(spotsAt(onCpu, c.expected, kSpotPixels)) << "reference";
        for (const io::Image* image : {&onGpu, &onCpu})
            for (const glm::dvec2& place : c.expected)
                for (const glm::dvec2& spot : brightSpots(*image, 40))
                    if (glm::distance(spot, place) < 3.0)
                        worst = std::max(worst, glm::distance(spot, place));
    }
    std::cout << "[ oracle   ] bright voxels: largest distance to the pinhole's place " << worst
              << " px\n";
}

TEST_F(OracleGLTest, TheProjectionCheckFailsOnAFlippedOrMirroredPicture)
{
    for (const ProjectionCase& c : projectionCases()) {
        SCOPED_TRACE(c.name);
        const io::Image picture = gpu(c.volume, brightVoxelTf(), c.camera, c.settings);
        ASSERT_TRUE(spotsAt(picture, c.expected, kSpotPixels));
        const auto flipped = spotsAt(flippedRows(picture), c.expected, kSpotPixels);
        const auto mirrored = spotsAt(mirroredColumns(picture), c.expected, kSpotPixels);
        std::cout << "[ mutation ] " << c.name << ": rows flipped: " << flipped.message()
                  << "\n             x mirrored: " << mirrored.message() << "\n";
        EXPECT_FALSE(flipped) << "rows flipped";
        EXPECT_FALSE(mirrored) << "x mirrored";
    }
}

// --- Compositing in closed form -----------------------------------------------------------

/// A constant medium (intensity 500 everywhere) on a 40 x 24 x 32 grid of 1.25 mm voxels, x
/// against RAS; viewed along each axis through the grid's centre, the central ray of a 33 x 33
/// picture crosses exactly dims[axis] voxels.
struct ConstantMedium {
    io::Volume volume;
    TransferFunction tf =
        linearTf({0.1, 0.3, 0.9}, 0.0, {0.9, 0.5, 0.1}, 0.06); // at 500: alpha 0.03
    glm::dvec3 background{0.2, 0.1, 0.05};

    ConstantMedium()
    {
        io::Grid grid;
        grid.dims = {40, 24, 32};
        grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(25.0, -10.0, 7.0)) *
                              glm::scale(glm::dmat4(1.0), glm::dvec3(-1.25, 1.25, 1.25));
        volume = volumeOf(grid, [](glm::ivec3) { return std::uint16_t(500); });
    }

    /// Looking along an index axis (0 x, 1 y, 2 z).
    OrbitCamera cameraAlong(int axis) const
    {
        OrbitCamera camera = OrbitCamera::framing(volume.grid);
        camera.front = glm::dvec3(axis == 0, axis == 1, axis == 2);
        camera.viewUp = axis == 2 ? glm::dvec3(0, 1, 0) : glm::dvec3(0, 0, 1);
        return camera;
    }

    RenderSettings settings(float step) const
    {
        RenderSettings s;
        s.size = {33, 33};
        s.shading = false;
        s.stepVoxels = step;
        s.background = glm::vec3(background);
        return s;
    }

    /// Emission-absorption through a path of `voxels` of the medium: opacity 1 - (1 - a)^L for
    /// the opacity a of one voxel's length, the medium's colour times it over the background.
    glm::dvec3 expected(double voxels) const
    {
        const glm::dvec4 c = linearTfAt(tf, 500.0);
        const double opacity = 1.0 - std::pow(1.0 - c.a, voxels);
        return 255.0 * (glm::dvec3(c) * opacity + background * (1.0 - opacity));
    }
};

::testing::AssertionResult pixelNear(const io::Image& image, int x, int y,
                                     const glm::dvec3& expected, double levels)
{
    const glm::dvec3 actual = rgbAt(image, x, y);
    const glm::dvec3 delta = glm::abs(actual - expected);
    const double off = std::max({delta.r, delta.g, delta.b});
    std::ostringstream text;
    text << "pixel (" << x << ", " << y << ") is (" << actual.r << ", " << actual.g << ", "
         << actual.b << "), expected (" << expected.r << ", " << expected.g << ", " << expected.b
         << "), off by " << off;
    return off <= levels ? ::testing::AssertionSuccess() << text.str()
                         : ::testing::AssertionFailure() << text.str();
}

TEST_F(OracleGLTest, CompositingThroughAConstantMediumFollowsEmissionAbsorption)
{
    const ConstantMedium medium;
    for (int axis = 0; axis < 3; ++axis)
        for (const float step : {1.0f, 0.5f, 0.25f}) {
            SCOPED_TRACE("axis " + std::to_string(axis) + ", step " + std::to_string(step));
            const OrbitCamera camera = medium.cameraAlong(axis);
            const RenderSettings settings = medium.settings(step);
            const glm::dvec3 expected = medium.expected(medium.volume.grid.dims[axis]);
            // The rounding to 8 bits alone, and a little float arithmetic: measured at most 0.43
            // level.
            const auto onGpu =
                pixelNear(gpu(medium.volume, medium.tf, camera, settings), 16, 16, expected, 0.6);
            const auto onCpu =
                pixelNear(reference::renderReference({medium.volume, medium.tf, camera, settings}),
                          16, 16, expected, 0.6);
            std::cout << "[ oracle   ] axis " << axis << ", step " << step << ": GPU "
                      << onGpu.message() << "; reference " << onCpu.message() << "\n";
            EXPECT_TRUE(onGpu) << "GPU";
            EXPECT_TRUE(onCpu) << "reference";
        }
}

TEST_F(OracleGLTest, TheClosedFormCheckFailsWithoutOpacityCorrection)
{
    // A renderer that composites the transfer function's opacity per sample, whatever the step,
    // draws what a correct one draws with opacity 1 - (1 - a)^(1 / step) per voxel length.
    const ConstantMedium medium;
    for (const float step : {0.5f, 0.25f}) {
        SCOPED_TRACE("step " + std::to_string(step));
        TransferFunction uncorrected = medium.tf;
        const double perSample = linearTfAt(medium.tf, 500.0).a;
        uncorrected.points[1].opacity =
            2.0 * (1.0 - std::pow(1.0 - perSample, 1.0 / step)); // at 500: half of it
        const io::Image picture =
            gpu(medium.volume, uncorrected, medium.cameraAlong(1), medium.settings(step));
        const auto result =
            pixelNear(picture, 16, 16, medium.expected(medium.volume.grid.dims[1]), 0.6);
        std::cout << "[ mutation ] no opacity correction at step " << step << ": "
                  << result.message() << "\n";
        EXPECT_FALSE(result);
    }
}

/// Intensity 200, two blocks of 4^3 voxels at 900 and 650, on an anisotropic grid, seen by
/// maximum intensity projection. Between the centres of a block's voxels the trilinear value
/// is the block's own, so a ray that crosses that core sees the block's value as its maximum; a
/// ray that stays a voxel away from both blocks sees 200.
struct KnownMaxima {
    const glm::ivec3 lowA{8, 6, 5}, highA{11, 9, 8}, lowB{18, 15, 12}, highB{21, 18, 15};
    io::Volume volume;
    TransferFunction tf = linearTf({0.2, 0.6, 1.0}, 0.0, {1.0, 0.8, 0.4}, 1.0);
    glm::dvec3 background{0.1, 0.0, 0.2};
    OrbitCamera camera;
    RenderSettings settings;

    KnownMaxima()
    {
        io::Grid grid;
        grid.dims = {30, 26, 22};
        grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-15.0, 8.0, 2.0)) *
                              glm::scale(glm::dmat4(1.0), glm::dvec3(1.2, 1.0, 1.4));
        volume = volumeOf(grid, [&](glm::ivec3 v) {
            return std::uint16_t(inBlock(v, lowA, highA)   ? 900
                                 : inBlock(v, lowB, highB) ? 650
                                                           : 200);
        });
        tf.mode = RenderMode::MaximumIntensity;
        camera = OrbitCamera::framing(grid);
        camera.azimuthDeg = 25.0;
        camera.elevationDeg = 15.0;
        settings.size = {96, 80};
        settings.background = glm::vec3(background);
    }

    static bool inBlock(glm::ivec3 v, glm::ivec3 low, glm::ivec3 high)
    {
        return glm::all(glm::greaterThanEqual(v, low)) && glm::all(glm::lessThanEqual(v, high));
    }

    /// MIP shows the transfer function's colour at the maximum over the background with its
    /// opacity.
    glm::dvec3 shown(double value) const
    {
        const glm::dvec4 c = linearTfAt(tf, value);
        return 255.0 * (glm::dvec3(c) * c.a + background * (1.0 - c.a));
    }

    /// The rounding to 8 bits and a little float arithmetic (measured: at most 0.45 level).
    static constexpr double kMipLevels = 0.6;

    /// Whether every pixel whose ray's maximum is known shows it, within kMipLevels; `known`
    /// counts those pixels for 900, 650 and 200.
    ::testing::AssertionResult check(const io::Image& image, std::array<int, 3>& known) const
    {
        const Pinhole pinhole = Pinhole::of(camera, settings.size);
        const glm::dmat4 voxelFromWorld = glm::inverse(volume.grid.worldFromVoxel);
        const glm::dvec3 eyeVoxel(voxelFromWorld * glm::dvec4(pinhole.eye, 1.0));
        known = {0, 0, 0};
        int wrong = 0;
        std::string first;
        for (int y = 0; y < settings.size.y; ++y)
            for (int x = 0; x < settings.size.x; ++x) {
                // The ray in voxel units.
                const glm::dvec3 direction =
                    glm::normalize(glm::dmat3(voxelFromWorld) * pinhole.direction(x, y));
                const auto through = [&](glm::dvec3 low, glm::dvec3 high) {
                    const auto stretch = boxInterval(eyeVoxel, direction, low, high);
                    return stretch ? stretch->length() : 0.0;
                };
                const double coreA = through(glm::dvec3(lowA) + 0.25, glm::dvec3(highA) - 0.25);
                const double nearA = through(glm::dvec3(lowA) - 1.0, glm::dvec3(highA) + 1.0);
                const double coreB = through(glm::dvec3(lowB) + 0.25, glm::dvec3(highB) - 0.25);
                const double nearB = through(glm::dvec3(lowB) - 1.0, glm::dvec3(highB) + 1.0);
                const double inVolume =
                    through(glm::dvec3(-0.5), glm::dvec3(volume.grid.dims) - 0.5);
                // A stretch of 0.6 voxel holds a sample of the lattice, 0.5 voxel apart.
                int kind = -1;
                if (coreA >= 0.6)
                    kind = 0;
                else if (coreB >= 0.6 && nearA == 0.0)
                    kind = 1;
                else if (nearA == 0.0 && nearB == 0.0 && inVolume >= 1.0)
                    kind = 2;
                if (kind < 0) continue;
                ++known[kind];
                const double maximum = kind == 0 ? 900.0 : kind == 1 ? 650.0 : 200.0;
                const auto near = pixelNear(image, x, y, shown(maximum), kMipLevels);
                if (!near && wrong++ == 0)
                    first =
                        std::string(near.message()) + " (maximum " + std::to_string(maximum) + ")";
            }
        std::ostringstream text;
        text << wrong << " of " << known[0] + known[1] + known[2]
             << " pixels with a known maximum wrong";
        if (wrong) return ::testing::AssertionFailure() << text.str() << "; the first: " << first;
        return ::testing::AssertionSuccess() << text.str();
    }
};

TEST_F(OracleGLTest, MaximumIntensityProjectionShowsTheKnownMaximumAlongEachRay)
{
    const KnownMaxima scene;
    std::array<int, 3> known{};
    EXPECT_TRUE(scene.check(gpu(scene.volume, scene.tf, scene.camera, scene.settings), known))
        << "GPU";
    // Each kind of ray is there to check.
    EXPECT_GT(known[0], 20);   // measured 26
    EXPECT_GT(known[1], 20);   // measured 25
    EXPECT_GT(known[2], 2000); // measured 2860
    EXPECT_TRUE(scene.check(
        reference::renderReference({scene.volume, scene.tf, scene.camera, scene.settings}), known))
        << "reference";
    std::cout << "[ oracle   ] MIP: pixels of known maximum 900, 650, 200: " << known[0] << ", "
              << known[1] << ", " << known[2] << "\n";
}

TEST_F(OracleGLTest, TheMipCheckFailsOnAMirroredPictureAndOnCompositing)
{
    const KnownMaxima scene;
    std::array<int, 3> known{};
    const io::Image picture = gpu(scene.volume, scene.tf, scene.camera, scene.settings);
    ASSERT_TRUE(scene.check(picture, known));
    // Composited front to back instead: the samples of 200 in front of a block hide its maximum.
    TransferFunction composite = scene.tf;
    composite.mode = RenderMode::Composite;
    const std::pair<const char*, io::Image> defects[] = {
        {"x mirrored", mirroredColumns(picture)},
        {"rows flipped", flippedRows(picture)},
        {"composited", gpu(scene.volume, composite, scene.camera, scene.settings)}};
    for (const auto& [defect, image] : defects) {
        const auto result = scene.check(image, known);
        std::cout << "[ mutation ] MIP " << defect << ": " << result.message() << "\n";
        EXPECT_FALSE(result) << defect;
    }
}

// --- Clipping against exact geometry ------------------------------------------------------

/// A clip object as the oracle sees it: a sphere or an axis-aligned box in world mm, grown
/// (or shrunk) by `growMm`.
struct AnalyticShape {
    bool sphere = true;
    glm::dvec3 centre{0.0};
    double radius = 0.0;
    glm::dvec3 low{0.0}, high{0.0};

    std::optional<Interval> interval(const glm::dvec3& origin, const glm::dvec3& direction,
                                     double growMm) const
    {
        if (sphere)
            return sphereInterval(origin, direction, centre, std::max(radius + growMm, 0.0));
        return boxInterval(origin, direction, low - growMm, high + growMm);
    }
};

/// A constant medium (intensity 500) on 40 x 36 x 32 voxels of 1.5 mm, x against RAS, seen
/// from azimuth 30 and elevation 20 at 128 x 96, unshaded, with a step of a quarter voxel.
/// What a clip object leaves of it follows from the visible path length alone.
struct ClippedMedium {
    io::Volume volume;
    TransferFunction tf =
        linearTf({0.3, 0.2, 0.8}, 0.0, {0.9, 0.8, 0.3}, 0.08); // at 500: alpha 0.04
    glm::dvec3 background{0.05, 0.1, 0.15};
    OrbitCamera camera;
    RenderSettings settings;
    static constexpr double kVoxelMm = 1.5;
    glm::dvec3 low{0.0}, high{0.0}; ///< the volume's box, world mm

    ClippedMedium()
    {
        io::Grid grid;
        grid.dims = {40, 36, 32};
        grid.worldFromVoxel =
            glm::translate(glm::dmat4(1.0), glm::dvec3(34.25, -33.25, -11.25)) *
            glm::scale(glm::dmat4(1.0), glm::dvec3(-kVoxelMm, kVoxelMm, kVoxelMm));
        volume = volumeOf(grid, [](glm::ivec3) { return std::uint16_t(500); });
        // Voxel -0.5 to dims - 0.5 along each axis, x mirrored.
        const glm::dvec3 a(grid.worldFromVoxel * glm::dvec4(-0.5, -0.5, -0.5, 1.0));
        const glm::dvec3 b(grid.worldFromVoxel * glm::dvec4(glm::dvec3(grid.dims) - 0.5, 1.0));
        low = glm::min(a, b);
        high = glm::max(a, b);
        camera = OrbitCamera::framing(grid);
        camera.azimuthDeg = 30.0;
        camera.elevationDeg = 20.0;
        camera.zoom = 1.3;
        settings.size = {128, 96};
        settings.shading = false;
        settings.stepVoxels = 0.25f;
        settings.background = glm::vec3(background);
    }

    glm::dvec3 shown(double voxels) const
    {
        const glm::dvec4 c = linearTfAt(tf, 500.0);
        const double opacity = 1.0 - std::pow(1.0 - c.a, std::max(voxels, 0.0));
        return 255.0 * (glm::dvec3(c) * opacity + background * (1.0 - opacity));
    }
};

/// Whether a picture of the clipped medium is what the shape leaves visible, within
/// `toleranceMm` of the shape's surface: each pixel must lie between the colours of the shape
/// grown and shrunk by it, widened by `samples` samples of path (the sample lattice can gain or
/// lose one at each end of a visible stretch) and one level of rounding. The pixels outside
/// may number at most `maxOutside` of those whose rays meet the shape.
::testing::AssertionResult clippedAsTheShapeSays(const io::Image& image,
                                                 const ClippedMedium& medium,
                                                 const AnalyticShape& shape, ClipMode mode,
                                                 double toleranceMm, double samples,
                                                 double maxOutside)
{
    const Pinhole pinhole = Pinhole::of(medium.camera, medium.settings.size);
    const double sampleVoxels = medium.settings.stepVoxels;
    int changed = 0, outside = 0;
    double worst = 0.0;
    glm::ivec2 worstPixel(-1);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const glm::dvec3 direction = pinhole.direction(x, y);
            const auto inVolume = boxInterval(pinhole.eye, direction, medium.low, medium.high);
            const double volumeVoxels =
                inVolume ? inVolume->length() / ClippedMedium::kVoxelMm : 0.0;
            const auto visibleVoxels = [&](double growMm) {
                const auto object = shape.interval(pinhole.eye, direction, growMm);
                const double inside =
                    inVolume && object
                        ? intersected(*inVolume, *object).length() / ClippedMedium::kVoxelMm
                        : 0.0;
                return mode == ClipMode::Probe ? inside : volumeVoxels - inside;
            };
            const auto reach = shape.interval(pinhole.eye, direction, toleranceMm);
            if (inVolume && reach && intersected(*inVolume, *reach).length() > 0.0) ++changed;
            const double a = visibleVoxels(-toleranceMm), b = visibleVoxels(toleranceMm);
            const glm::dvec3 one = medium.shown(std::min(a, b) - samples * sampleVoxels);
            const glm::dvec3 two = medium.shown(std::max(a, b) + samples * sampleVoxels);
            const glm::dvec3 lowest = glm::min(one, two) - 1.0, highest = glm::max(one, two) + 1.0;
            const glm::dvec3 actual = rgbAt(image, x, y);
            const glm::dvec3 beyond = glm::max(lowest - actual, actual - highest);
            const double off = std::max({beyond.r, beyond.g, beyond.b});
            if (off > 0.0) {
                ++outside;
                if (off > worst) {
                    worst = off;
                    worstPixel = {x, y};
                }
            }
        }
    const double fraction = changed ? double(outside) / changed : 1.0;
    std::ostringstream text;
    text << outside << " pixels, " << fraction * 100.0 << " % of the " << changed
         << " whose rays meet the shape, outside the colours of the shape +-" << toleranceMm
         << " mm, at most " << maxOutside * 100.0 << " % allowed; worst " << worst << " levels at ("
         << worstPixel.x << ", " << worstPixel.y << ")";
    return fraction <= maxOutside ? ::testing::AssertionSuccess() << text.str()
                                  : ::testing::AssertionFailure() << text.str();
}

struct ClipCase {
    std::string name;
    segmentation::Shape shape;
    AnalyticShape analytic;
};

std::vector<ClipCase> clipCases()
{
    // A sphere inside the volume, and a box that reaches out of it at the top.
    ClipCase sphere{"sphere", segmentation::Shape::parse("sphere:8,-4,10,12"), {}};
    sphere.analytic = {true, {8, -4, 10}, 12.0, {}, {}};
    ClipCase box{"box", segmentation::Shape::parse("box:-12,-20,0,14,6,40"), {}};
    box.analytic = {false, {}, 0.0, {-12, -20, 0}, {14, 6, 40}};
    return {sphere, box};
}

/// How close each technique comes to the shape, as the paper explains, in mm for clip voxels
/// of `clipVoxelMm`.
double toleranceMm(ClipTechnique technique, double clipVoxelMm)
{
    switch (technique) {
    // A nearest-sampled binary volume is the union of its inside voxels' cubes: the surface is
    // off by up to half a cube's diagonal (Fig. 7a).
    case ClipTechnique::VoxelBinary: return 0.5 * std::sqrt(3.0) * clipVoxelMm;
    // The trilinear distance field's 0.5 level sits on the faces, and rounds the box's edges and
    // corners by up to 0.58 voxel (Fig. 8).
    case ClipTechnique::VoxelDistance: return 0.6 * clipVoxelMm;
    // A mesh of 96 segments around the sphere: its chords lie 0.006 mm inside; the box is exact.
    default: return 0.01;
    }
}

/// The clip set of one technique for a shape; clip volumes on a grid of `resolution` voxels
/// along the volume's longest side.
ClipSet clipSetOf(const segmentation::Shape& shape, ClipTechnique technique, ClipMode mode,
                  const io::Grid& like, int resolution)
{
    ClipObject object;
    object.technique = technique;
    if (isDepthTechnique(technique)) {
        object.mesh = std::make_shared<io::Mesh>(shape.mesh(96));
    } else {
        const io::Grid grid = segmentation::gridWithResolution(like, resolution);
        const bool distance = technique == ClipTechnique::VoxelDistance;
        const auto field = segmentation::clipFieldFrom(
            segmentation::distanceFromShape(shape, grid, float(4.0 * grid.spacingMm().x)),
            distance ? segmentation::ClipFieldKind::Distance : segmentation::ClipFieldKind::Binary);
        object.volume = std::make_shared<ClipVolume>(
            ClipVolume{field.grid, field.values, distance, field.bandMm});
    }
    ClipSet clips;
    clips.mode = mode;
    clips.objects.push_back(object);
    return clips;
}

/// The clip volumes: 80 voxels along the volume's 60 mm, 0.75 mm each, twice as fine as the
/// volume's voxels (paper §7: the clip resolution is the clip object's own).
constexpr int kClipResolution = 80;

double clipVoxelMm(const ClipSet& clips)
{
    const auto& volume = clips.objects[0].volume;
    if (!volume) return 0.0;
    const glm::dvec3 spacing = volume->grid.spacingMm();
    return std::max({spacing.x, spacing.y, spacing.z});
}

/// Pixels outside the shape's colours, at most. Measured on llvmpipe, GPU and reference alike:
/// none for every technique and shape, but for the distance field's box probe, 0.31 % (8
/// pixels at the box's rounded edges, by at most 1.9 levels).
double maxOutsideFor(ClipTechnique technique)
{
    return technique == ClipTechnique::DepthPeel ? 0.002 : 0.01;
}

TEST_F(OracleGLTest, ClipObjectsLeaveWhatTheirExactGeometryLeaves)
{
    const ClippedMedium medium;
    for (const ClipCase& c : clipCases())
        for (const ClipTechnique technique :
             {ClipTechnique::VoxelBinary, ClipTechnique::VoxelDistance, ClipTechnique::DepthPeel})
            for (const ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
                const std::string name = c.name + "/" + clipTechniqueName(technique) +
                                         (mode == ClipMode::Probe ? "/probe" : "/cut");
                SCOPED_TRACE(name);
                const ClipSet clips =
                    clipSetOf(c.shape, technique, mode, medium.volume.grid, kClipResolution);
                const double tolerance = toleranceMm(technique, clipVoxelMm(clips));
                // One sample at each end of a visible stretch; a cut has two stretches.
                const double samples = mode == ClipMode::Probe ? 1.0 : 2.0;
                const io::Image onGpu =
                    gpu(medium.volume, medium.tf, medium.camera, medium.settings, clips);
                const io::Image onCpu = reference::renderReference(
                    {medium.volume, medium.tf, medium.camera, medium.settings, clips});
                const auto gpuResult = clippedAsTheShapeSays(
                    onGpu, medium, c.analytic, mode, tolerance, samples, maxOutsideFor(technique));
                const auto cpuResult = clippedAsTheShapeSays(
                    onCpu, medium, c.analytic, mode, tolerance, samples, maxOutsideFor(technique));
                std::cout << "[ oracle   ] " << name << ": GPU " << gpuResult.message()
                          << "; reference " << cpuResult.message() << "\n";
                EXPECT_TRUE(gpuResult) << "GPU";
                EXPECT_TRUE(cpuResult) << "reference";
                if (!gpuResult || !cpuResult) {
                    std::string file = "oracle-" + name;
                    std::replace(file.begin(), file.end(), '/', '-');
                    std::cout << "[ oracle   ] GPU and reference pictures in "
                              << writeComparison(file, onGpu, onCpu) << "\n";
                }
            }
}

TEST_F(OracleGLTest, ASphereCentredInTheViewClipsExactlyAtAnOddSize)
{
    // Head on, at an odd size, the central column's rays run through the centre of a sphere
    // centred on the volume: in the planes of its poles and seams, and of the faces of the
    // reference's search boxes.
    ClippedMedium medium;
    medium.camera.azimuthDeg = 0.0;
    medium.camera.elevationDeg = 0.0;
    medium.settings.size = {65, 49};
    const glm::dvec3 centre = medium.camera.target;
    const segmentation::Shape shape = segmentation::Shape::parse(
        "sphere:" + std::to_string(centre.x) + "," + std::to_string(centre.y) + "," +
        std::to_string(centre.z) + ",12");
    const AnalyticShape analytic{true, centre, 12.0, {}, {}};
    for (const ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
        SCOPED_TRACE(mode == ClipMode::Probe ? "probe" : "cut");
        const ClipSet clips =
            clipSetOf(shape, ClipTechnique::DepthPeel, mode, medium.volume.grid, kClipResolution);
        const double samples = mode == ClipMode::Probe ? 1.0 : 2.0;
        const double tolerance = toleranceMm(ClipTechnique::DepthPeel, 0.0);
        EXPECT_TRUE(clippedAsTheShapeSays(
            gpu(medium.volume, medium.tf, medium.camera, medium.settings, clips), medium, analytic,
            mode, tolerance, samples, maxOutsideFor(ClipTechnique::DepthPeel)))
            << "GPU";
        EXPECT_TRUE(clippedAsTheShapeSays(
            reference::renderReference(
                {medium.volume, medium.tf, medium.camera, medium.settings, clips}),
            medium, analytic, mode, tolerance, samples, maxOutsideFor(ClipTechnique::DepthPeel)))
            << "reference";
    }
}

TEST_F(OracleGLTest, TheClipCheckFailsForAClipObjectShiftedByOneVoxel)
{
    const ClippedMedium medium;
    for (const ClipCase& c : clipCases())
        for (const ClipTechnique technique :
             {ClipTechnique::VoxelBinary, ClipTechnique::VoxelDistance, ClipTechnique::DepthPeel})
            for (const ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
                SCOPED_TRACE(c.name + "/" + clipTechniqueName(technique) +
                             (mode == ClipMode::Probe ? "/probe" : "/cut"));
                ClipSet clips =
                    clipSetOf(c.shape, technique, mode, medium.volume.grid, kClipResolution);
                // One of the volume's voxels along x.
                clips.objects[0].worldFromObject =
                    glm::translate(glm::dmat4(1.0), glm::dvec3(ClippedMedium::kVoxelMm, 0.0, 0.0));
                const io::Image shifted =
                    gpu(medium.volume, medium.tf, medium.camera, medium.settings, clips);
                const double samples = mode == ClipMode::Probe ? 1.0 : 2.0;
                const auto result = clippedAsTheShapeSays(
                    shifted, medium, c.analytic, mode, toleranceMm(technique, clipVoxelMm(clips)),
                    samples, maxOutsideFor(technique));
                std::cout << "[ mutation ] " << c.name << "/" << clipTechniqueName(technique)
                          << (mode == ClipMode::Probe ? "/probe" : "/cut")
                          << " shifted: " << result.message() << "\n";
                EXPECT_FALSE(result);
            }
}

} // namespace
} // namespace volclip::test
