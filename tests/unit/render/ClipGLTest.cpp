#include "ImageCompare.h"
#include "PhantomScene.h"
#include "TestData.h"
#include "Tolerances.h"

#include "volclip/gl/Context.h"
#include "volclip/gl/Memory.h"
#include "volclip/io/Phantom.h"
#include "volclip/reference/ReferenceRenderer.h"
#include "volclip/render/RayCaster.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Shape.h"

#include <glm/gtc/constants.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <unistd.h>
#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::render;

namespace {

/// A closed, outward torus around the z axis: concave, depth complexity 4.
io::Mesh torus(const glm::dvec3& centre, double major, double minor, int segments = 96)
{
    io::Mesh mesh;
    const int rings = segments / 2;
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < rings; ++j) {
            const double u = 2.0 * glm::pi<double>() * i / segments;
            const double v = 2.0 * glm::pi<double>() * j / rings;
            const double r = major + minor * std::cos(v);
            mesh.positions.push_back(glm::vec3(
                centre + glm::dvec3(r * std::cos(u), r * std::sin(u), minor * std::sin(v))));
        }
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < rings; ++j) {
            const auto index = [&](int a, int b) {
                return unsigned((a % segments) * rings + (b % rings));
            };
            const unsigned p00 = index(i, j), p10 = index(i + 1, j);
            const unsigned p01 = index(i, j + 1), p11 = index(i + 1, j + 1);
            mesh.triangles.push_back({p00, p10, p11});
            mesh.triangles.push_back({p00, p11, p01});
        }
    return mesh;
}

std::shared_ptr<const ClipVolume> clipVolumeOf(const segmentation::Shape& shape,
                                               const io::Grid& like, int resolution, bool distance)
{
    const io::Grid grid = segmentation::gridWithResolution(like, resolution);
    const glm::dvec3 spacing = grid.spacingMm();
    const auto field = segmentation::distanceFromShape(shape, grid, float(4.0 * spacing.x));
    const auto clip =
        segmentation::clipFieldFrom(field, distance ? segmentation::ClipFieldKind::Distance
                                                    : segmentation::ClipFieldKind::Binary);
    return std::make_shared<ClipVolume>(ClipVolume{clip.grid, clip.values, distance, clip.bandMm});
}

ClipSet single(ClipTechnique technique, ClipMode mode, std::shared_ptr<const io::Mesh> mesh,
               std::shared_ptr<const ClipVolume> volume = nullptr)
{
    ClipSet set;
    set.mode = mode;
    ClipObject object;
    object.technique = technique;
    object.mesh = std::move(mesh);
    object.volume = std::move(volume);
    set.objects.push_back(object);
    return set;
}

/// Voxel clip objects against the reference's lookups of the same clip volume: where a sample
/// lies within rounding of the 0.5 level the two can decide differently, and the ray's colour
/// changes there. Measured: max delta 8-20, 0-0.52 % of the object's pixels off by more than 8,
/// object PSNR 48.5-61.8 dB (sphere probes and cuts, CSG with a distance object, a skewed
/// clip grid).
const test::ImageTolerance kVoxelLookups{
    .maxChannelDelta = 32, .maxFailingFraction = 0.01, .minPsnrDb = 45.0};

/// A concave mesh whose silhouette rays graze it: the GPU's depth layers are rasterized at
/// pixel centres in float, the reference intersects in double. Measured on the torus probe:
/// max delta 15, 0.16 % of the object's pixels off by more than 8, 53.5 dB.
const test::ImageTolerance kGrazingMesh{
    .maxChannelDelta = 32, .maxFailingFraction = 0.005, .minPsnrDb = 49.0};

/// The slicing compositor against the ray-cast reference: a slice meets each ray at other
/// depths than the ray's own samples, and slices are not lit at the clip surface, so where the
/// skin rises steeply along a ray the two sample other intensities. Measured (4 pictures):
/// max delta 46-84, 3.0-4.1 % of the object's pixels off by more than 24, 28.5-30.2 dB.
const test::ImageTolerance kSlicesAgainstRays{
    .maxChannelDelta = 100, .maxFailingFraction = 0.06, .minPsnrDb = 27.0, .pixelDelta = 24};

class ClipGLTest : public test::PhantomSceneTest {
protected:
    double psnr(const io::Image& a, const io::Image& b)
    {
        return test::compareImages(a, b, 8).psnrDb;
    }

    // The phantom's head is centred on the world origin, 32 mm in radius; both objects reach
    // out of it, so cutting them away shows.
    const segmentation::Shape sphere_ = segmentation::Shape::parse("sphere:10,14,12,18");
    const segmentation::Shape cube_ = segmentation::Shape::parse("box:-6,-2,-4,26,28,24");
};

} // namespace

TEST_F(ClipGLTest, DepthPeelIsExactForConvexAndConcaveMeshes)
{
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    const auto torusMesh = std::make_shared<io::Mesh>(torus({0, 0, 4}, 16.0, 7.0));
    for (const auto& [name, mesh] :
         {std::pair{"sphere", sphereMesh}, std::pair{"torus", torusMesh}})
        for (ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
            const ClipSet clips = single(ClipTechnique::DepthPeel, mode, mesh);
            const io::Image expected = reference(clips);
            const io::Image actual = gpu(clips);
            const std::string label =
                std::string("peel-") + name + (mode == ClipMode::Probe ? "-probe" : "-cut");
            EXPECT_GT(test::coverage(expected), 0.05) << label;
            VOLCLIP_EXPECT_IMAGES_CLOSE(label, actual, expected,
                                        label == "peel-torus-probe" ? kGrazingMesh
                                                                    : test::kRoundingOnly);
        }
}

TEST_F(ClipGLTest, DepthPairIsExactForConvexMeshesButNotForATorus)
{
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    for (ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
        const ClipSet clips = single(ClipTechnique::DepthPair, mode, sphereMesh);
        VOLCLIP_EXPECT_IMAGES_CLOSE(mode == ClipMode::Probe ? "pair-probe" : "pair-cut", gpu(clips),
                                    reference(clips), test::kRoundingOnly);
    }
    // The paper's own limit: two depth layers cannot describe a torus seen at an angle. With an
    // opaque transfer function the second pass through the torus is hidden anyway, so look
    // through it with a translucent one.
    tf_ = transferFunctionPreset("mr-translucent", {volume_.minValue, volume_.maxValue});
    settings_.shading = false;
    const auto torusMesh = std::make_shared<io::Mesh>(torus({0, 0, 4}, 16.0, 7.0));
    const ClipSet pair = single(ClipTechnique::DepthPair, ClipMode::Probe, torusMesh);
    const ClipSet peel = single(ClipTechnique::DepthPeel, ClipMode::Probe, torusMesh);
    const io::Image exact = reference(peel);
    const double pairPsnr = psnr(gpu(pair), exact);
    std::cout << "[ artefact ] torus probe, translucent: depth-pair " << pairPsnr
              << " dB against the exact picture\n";
    // Measured 25.5 dB; depth-peel draws the same picture (measured: identical).
    EXPECT_LT(pairPsnr, 30.0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("peel-torus-translucent", gpu(peel), exact, test::kRoundingOnly);
}

TEST_F(ClipGLTest, DepthSingleIsWrongBehindACube)
{
    // Fig. 7h: one depth layer keeps everything behind the cube's front faces.
    const auto cubeMesh = std::make_shared<io::Mesh>(cube_.mesh());
    const ClipSet singleProbe = single(ClipTechnique::DepthSingle, ClipMode::Probe, cubeMesh);
    const ClipSet pairProbe = single(ClipTechnique::DepthPair, ClipMode::Probe, cubeMesh);
    const io::Image exact = reference(pairProbe);
    const double singlePsnr = psnr(gpu(singleProbe), exact);
    const double pairPsnr = psnr(gpu(pairProbe), exact);
    std::cout << "[ artefact ] cube probe: depth-single " << singlePsnr << " dB, depth-pair "
              << pairPsnr << " dB\n";
    // Measured: depth-single 18.9 dB; depth-pair identical within the object (its cube is
    // convex, so two layers are exact).
    EXPECT_TRUE(test::imagesWithin(gpu(pairProbe), exact, test::kRoundingOnly));
    EXPECT_LT(singlePsnr, 25.0);
}

TEST_F(ClipGLTest, VoxelTechniquesMatchTheirReferenceLookups)
{
    for (bool distance : {false, true})
        for (ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
            const ClipSet clips =
                single(distance ? ClipTechnique::VoxelDistance : ClipTechnique::VoxelBinary, mode,
                       nullptr, clipVolumeOf(sphere_, volume_.grid, 48, distance));
            const std::string label = std::string(distance ? "voxel-distance" : "voxel-binary") +
                                      (mode == ClipMode::Probe ? "-probe" : "-cut");
            VOLCLIP_EXPECT_IMAGES_CLOSE(label, gpu(clips), reference(clips), kVoxelLookups);
        }
}

TEST_F(ClipGLTest, TheImageChecksFailForAClipObjectShiftedByOneVoxel)
{
    // A seeded defect: the GPU's clip object one volume voxel off along x (its transform), the
    // reference's where it belongs. Each comparison above, with its own tolerance, must fail.
    const glm::dmat4 shift =
        glm::translate(glm::dmat4(1.0), glm::dvec3(volume_.grid.spacingMm().x, 0.0, 0.0));
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    const auto torusMesh = std::make_shared<io::Mesh>(torus({0, 0, 4}, 16.0, 7.0));
    struct Case {
        std::string name;
        ClipSet clips;
        test::ImageTolerance tolerance;
    };
    std::vector<Case> cases;
    for (ClipMode mode : {ClipMode::Probe, ClipMode::Cut}) {
        const std::string suffix = mode == ClipMode::Probe ? "-probe" : "-cut";
        cases.push_back({"peel-sphere" + suffix, single(ClipTechnique::DepthPeel, mode, sphereMesh),
                         test::kRoundingOnly});
        cases.push_back({"peel-torus" + suffix, single(ClipTechnique::DepthPeel, mode, torusMesh),
                         mode == ClipMode::Probe ? kGrazingMesh : test::kRoundingOnly});
        cases.push_back({"pair-sphere" + suffix, single(ClipTechnique::DepthPair, mode, sphereMesh),
                         test::kRoundingOnly});
        for (bool distance : {false, true})
            cases.push_back(
                {std::string(distance ? "voxel-distance" : "voxel-binary") + suffix,
                 single(distance ? ClipTechnique::VoxelDistance : ClipTechnique::VoxelBinary, mode,
                        nullptr, clipVolumeOf(sphere_, volume_.grid, 48, distance)),
                 kVoxelLookups});
    }
    for (const Case& c : cases) {
        const io::Image expected = reference(c.clips);
        ASSERT_TRUE(test::imagesWithin(gpu(c.clips), expected, c.tolerance)) << c.name;
        ClipSet shifted = c.clips;
        shifted.objects[0].worldFromObject = shift;
        const auto result = test::imagesWithin(gpu(shifted), expected, c.tolerance);
        std::cout << "[ mutation ] " << c.name << " shifted by one voxel: " << result.message()
                  << "\n";
        EXPECT_FALSE(result) << c.name;
    }
}

TEST_F(ClipGLTest, NearestBinaryVolumeErrsMoreThanTheDistanceField)
{
    // Fig. 7a/b: at the same clip resolution the binary volume's staircase is further from the
    // exact sphere than the trilinear distance field's smooth surface.
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(96));
    ClipSet binary = single(ClipTechnique::VoxelBinary, ClipMode::Cut, sphereMesh,
                            clipVolumeOf(sphere_, volume_.grid, 24, false));
    ClipSet distance = single(ClipTechnique::VoxelDistance, ClipMode::Cut, sphereMesh,
                              clipVolumeOf(sphere_, volume_.grid, 24, true));
    const io::Image exact = reference(distance, {}, reference::ReferenceClipping::ExactMeshes);
    const double binaryPsnr = psnr(gpu(binary), exact);
    const double distancePsnr = psnr(gpu(distance), exact);
    std::cout << "[ artefact ] sphere cut at 24^3: voxel-binary " << binaryPsnr
              << " dB, voxel-distance " << distancePsnr << " dB\n";
    // Measured 26.5 and 36.8 dB.
    EXPECT_LT(binaryPsnr + 8.0, distancePsnr);
}

TEST_F(ClipGLTest, DistanceFieldRoundsTheCornersOfACube)
{
    // Fig. 8: where the 0.5 level of the trilinear distance field crosses the cube's diagonal
    // lies inside the corner, while across a face it is where the face is.
    const io::Grid grid = segmentation::gridWithResolution(volume_.grid, 24);
    const float band = float(4.0 * grid.spacingMm().x);
    const auto clip = segmentation::clipFieldFrom(
        segmentation::distanceFromShape(cube_, grid, band), segmentation::ClipFieldKind::Distance);
    const auto field = [&](const glm::dvec3& world) {
        // Trilinear at a world point, as GL_LINEAR samples it.
        const glm::dvec3 u = glm::dvec3(grid.voxelFromWorld() * glm::dvec4(world, 1.0));
        const glm::ivec3 base{glm::floor(u)};
        const glm::dvec3 w = u - glm::floor(u);
        double value = 0.0;
        for (int corner = 0; corner < 8; ++corner) {
            const glm::ivec3 o{corner & 1, (corner >> 1) & 1, (corner >> 2) & 1};
            const glm::ivec3 i = glm::clamp(base + o, glm::ivec3(0), grid.dims - 1);
            value += (o.x ? w.x : 1 - w.x) * (o.y ? w.y : 1 - w.y) * (o.z ? w.z : 1 - w.z) *
                     clip.values[grid.index(i.x, i.y, i.z)] / 255.0;
        }
        return value;
    };
    const auto crossing = [&](const glm::dvec3& inside, const glm::dvec3& outside) {
        // Distance from `outside` to where the field rises through 0.5 along the segment.
        for (double s = 0.0; s <= 1.0; s += 1e-4)
            if (field(glm::mix(outside, inside, s)) > 0.5) return s * glm::length(inside - outside);
        return glm::length(inside - outside);
    };
    const glm::dvec3 corner = cube_.boxMax;
    const glm::dvec3 diagonal = glm::normalize(glm::dvec3(1.0));
    const double h = grid.spacingMm().x;
    const double cornerInset =
        crossing(corner - 2.0 * h * diagonal, corner + 2.0 * h * diagonal) - 2.0 * h;
    const glm::dvec3 faceCentre{0.5 * (cube_.boxMin.x + cube_.boxMax.x),
                                0.5 * (cube_.boxMin.y + cube_.boxMax.y), cube_.boxMax.z};
    const double faceInset =
        crossing(faceCentre - glm::dvec3(0, 0, 2 * h), faceCentre + glm::dvec3(0, 0, 2 * h)) -
        2.0 * h;
    std::cout << "[ artefact ] cube corner inset " << cornerInset / h << " voxels, face "
              << faceInset / h << "\n";
    // Measured 0.0004 voxel off the face and 0.58 voxel inside the corner.
    EXPECT_LT(std::abs(faceInset), 0.05 * h);
    EXPECT_GT(cornerInset, 0.45 * h);
    EXPECT_LT(cornerInset, 0.7 * h);
}

TEST_F(ClipGLTest, MovingTheClipObjectNeedsNoNewGeometry)
{
    // §6: the affine transform moves the clip object; rendering it equals clipping with a
    // mesh or field built at the new place.
    const auto mesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    const glm::dmat4 move =
        transformAboutCentre(sphere_.centre, {-9.0, 5.0, -6.0}, {10, 20, 30}, 0.8);
    const segmentation::Shape moved = segmentation::Shape::parse("sphere:1,19,6,14.4");
    for (ClipTechnique technique : {ClipTechnique::DepthPeel, ClipTechnique::VoxelDistance}) {
        ClipSet clips =
            single(technique, ClipMode::Cut, mesh, clipVolumeOf(sphere_, volume_.grid, 48, true));
        RayCaster rayCaster(volume_);
        rayCaster.setTransferFunction(tf_);
        rayCaster.setClipSet(clips);
        const io::Image before = rayCaster.render(camera_, settings_);
        rayCaster.setClipTransform(0, move);
        const io::Image after = rayCaster.render(camera_, settings_);
        const ClipSet rebuilt =
            single(technique, ClipMode::Cut, std::make_shared<io::Mesh>(moved.mesh(48)),
                   clipVolumeOf(moved, volume_.grid, 48, true));
        const io::Image expected =
            reference(rebuilt, {}, reference::ReferenceClipping::ExactMeshes);
        EXPECT_LT(psnr(before, expected), 24.0)
            << "the move must change the picture"; // measured 18.6 dB
        // `expected` clips with a mesh tessellated at the new place, exactly: the moved mesh's
        // facets, or the moved field's voxels, lie elsewhere along the rim. Measured: max delta
        // 20 (depth-peel) and 30 (voxel-distance), 3.6 % and 2.0 % of the object's pixels off
        // by more than 8, 39.9 and 41.3 dB.
        VOLCLIP_EXPECT_IMAGES_CLOSE(
            std::string("moved-") + clipTechniqueName(technique), after, expected,
            {.maxChannelDelta = 40, .maxFailingFraction = 0.05, .minPsnrDb = 37.0});
    }
}

TEST_F(ClipGLTest, CsgCombinesClipObjects)
{
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    const auto cubeMesh = std::make_shared<io::Mesh>(cube_.mesh());
    for (ClipOperation operation :
         {ClipOperation::Union, ClipOperation::Intersection, ClipOperation::Difference}) {
        ClipSet clips = single(ClipTechnique::DepthPeel, ClipMode::Probe, cubeMesh);
        ClipObject second;
        second.technique = ClipTechnique::VoxelDistance;
        second.operation = operation;
        second.mesh = sphereMesh;
        second.volume = clipVolumeOf(sphere_, volume_.grid, 64, true);
        clips.objects.push_back(second);
        const io::Image expected = reference(clips);
        EXPECT_GT(test::coverage(expected), 0.01);
        VOLCLIP_EXPECT_IMAGES_CLOSE("csg-" + std::to_string(int(operation)), gpu(clips), expected,
                                    kVoxelLookups);
    }
}

namespace {

/// Mean absolute difference of each pixel's brightness to its right and lower neighbours, over
/// the pixels where `mask` differs from `other`: how grainy a region looks.
double roughness(const io::Image& image, const io::Image& a, const io::Image& b)
{
    double sum = 0.0;
    int count = 0;
    const auto brightness = [](const io::Image& im, int x, int y) {
        const std::uint8_t* p = im.pixel(x, y);
        return (p[0] + p[1] + p[2]) / 3.0;
    };
    for (int y = 0; y + 1 < image.height; ++y)
        for (int x = 0; x + 1 < image.width; ++x) {
            if (std::abs(brightness(a, x, y) - brightness(b, x, y)) < 8.0) continue;
            sum += std::abs(brightness(image, x, y) - brightness(image, x + 1, y)) +
                   std::abs(brightness(image, x, y) - brightness(image, x, y + 1));
            ++count;
        }
    return count ? sum / count : 0.0;
}

} // namespace

TEST_F(ClipGLTest, ClipSurfaceShadingCalmsTheCutFace)
{
    // TVCG 2003: lit with the clip surface's normal, a cut face shows the tissue's colours
    // instead of the noise of the volume gradient on a surface the data does not have.
    const auto cubeMesh = std::make_shared<io::Mesh>(cube_.mesh());
    ClipSet clips = single(ClipTechnique::DepthPeel, ClipMode::Cut, cubeMesh);
    settings_.size = {192, 192};
    const io::Image uncut = gpu({});
    const io::Image calm = gpu(clips);
    VOLCLIP_EXPECT_IMAGES_CLOSE("surface-shading-on", calm, reference(clips), test::kRoundingOnly);
    clips.surfaceShadingVoxels = 0.0f;
    const io::Image noisy = gpu(clips);
    VOLCLIP_EXPECT_IMAGES_CLOSE("surface-shading-off", noisy, reference(clips),
                                test::kRoundingOnly);
    const double calmRoughness = roughness(calm, calm, uncut);
    const double noisyRoughness = roughness(noisy, noisy, uncut);
    std::cout << "[ shading  ] cut face roughness: gradient " << noisyRoughness
              << ", clip surface normal " << calmRoughness << "\n";
    EXPECT_LT(calmRoughness, 0.8 * noisyRoughness);
}

TEST_F(ClipGLTest, PixelsThatMissEveryObjectAreDrawnWithoutTheClipProgram)
{
    // Where every ray misses every clip object, a cut keeps all samples and a probe none: those
    // pixels take the program without clipping, or show the background
    // (RayCaster::setClipFootprintEnabled). Not one byte of the picture may change, with either
    // compositor, and the footprint must be smaller than the picture, or this tests nothing.
    settings_.size = {160, 120};
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    RayCaster rayCaster(volume_);
    rayCaster.setTransferFunction(tf_);
    const int pixels = settings_.size.x * settings_.size.y;
    const glm::ivec4 whole(0, 0, settings_.size.x, settings_.size.y);
    const auto bothWays = [&](const ClipSet& clips, const std::string& label) {
        rayCaster.setClipSet(clips);
        rayCaster.setClipFootprintEnabled(true);
        const io::Image split = rayCaster.render(camera_, settings_);
        const glm::ivec4 footprint = rayCaster.lastClipFootprint();
        rayCaster.setClipFootprintEnabled(false);
        const io::Image unsplit = rayCaster.render(camera_, settings_);
        EXPECT_EQ(rayCaster.lastClipFootprint(), whole) << label;
        EXPECT_TRUE(split.rgba == unsplit.rgba) << label;
        return std::pair{footprint, split};
    };
    for (const Compositor compositor : {Compositor::RayCast, Compositor::Slices}) {
        settings_.compositor = compositor;
        rayCaster.setClipSet({});
        const io::Image uncut = rayCaster.render(camera_, settings_);
        for (const ClipMode mode : {ClipMode::Cut, ClipMode::Probe})
            for (ClipTechnique technique :
                 {ClipTechnique::DepthSingle, ClipTechnique::DepthPair, ClipTechnique::DepthPeel,
                  ClipTechnique::VoxelBinary, ClipTechnique::VoxelDistance}) {
                const bool voxel = !isDepthTechnique(technique);
                const bool distance = technique == ClipTechnique::VoxelDistance;
                ClipSet clips =
                    single(technique, mode, sphereMesh,
                           voxel ? clipVolumeOf(sphere_, volume_.grid, 64, distance) : nullptr);
                const std::string label =
                    std::string(compositor == Compositor::Slices ? "slices " : "") +
                    clipTechniqueName(technique) + (mode == ClipMode::Cut ? " cut" : " probe");
                const auto [footprint, picture] = bothWays(clips, label);
                EXPECT_FALSE(picture.rgba == uncut.rgba) << label << ": the clip shows";
                const int area = (footprint.z - footprint.x) * (footprint.w - footprint.y);
                EXPECT_GT(area, pixels / 20) << label;
                EXPECT_LT(area, pixels / 2) << label;
                // Two objects: the footprint holds both. The second is the sphere moved down
                // and left.
                ClipObject moved = clips.objects[0];
                moved.worldFromObject =
                    glm::translate(glm::dmat4(1.0), glm::dvec3(-24.0, -6.0, -14.0));
                moved.operation = ClipOperation::Union;
                clips.objects.push_back(moved);
                const glm::ivec4 both = bothWays(clips, label + " and another").first;
                EXPECT_LE(both.x, footprint.x) << label;
                EXPECT_LE(both.y, footprint.y) << label;
                EXPECT_GE(both.z, footprint.z) << label;
                EXPECT_GE(both.w, footprint.w) << label;
                EXPECT_GT((both.z - both.x) * (both.w - both.y), area) << label;
            }
    }
    settings_.compositor = Compositor::RayCast;

    // Through a translucent head a box inside it changes pixels out to its silhouette, whose
    // corners make the footprint: it may be no larger than what changes by more than its margin
    // of a pixel, and for the voxel object the inside box's rounding out to whole clip voxels
    // (measured: 3 to 5 pixels per side, depth-peel 0 to 3).
    tf_ = transferFunctionPreset("mr-translucent", {volume_.minValue, volume_.maxValue});
    rayCaster.setTransferFunction(tf_);
    rayCaster.setClipSet({});
    const io::Image translucent = rayCaster.render(camera_, settings_);
    const segmentation::Shape box = segmentation::Shape::parse("box:-12,-12,-12,12,12,12");
    const auto boxMesh = std::make_shared<io::Mesh>(box.mesh());
    for (ClipTechnique technique : {ClipTechnique::DepthPeel, ClipTechnique::VoxelBinary}) {
        const std::string label = std::string("box, ") + clipTechniqueName(technique);
        const auto [footprint, cut] = bothWays(
            single(technique, ClipMode::Cut, boxMesh,
                   isDepthTechnique(technique) ? nullptr
                                               : clipVolumeOf(box, volume_.grid, 64, false)),
            label);
        glm::ivec4 changed(settings_.size.x, settings_.size.y, 0, 0);
        for (int y = 0; y < settings_.size.y; ++y)
            for (int x = 0; x < settings_.size.x; ++x) {
                const std::size_t p = 4 * std::size_t(y * settings_.size.x + x);
                if (std::equal(&cut.rgba[p], &cut.rgba[p] + 3, &translucent.rgba[p])) continue;
                changed = glm::ivec4(
                    glm::min(glm::ivec2(changed), glm::ivec2(x, y)),
                    glm::max(glm::ivec2(changed.z, changed.w), glm::ivec2(x + 1, y + 1)));
            }
        std::cout << "[ footprint] " << label << ": changed pixels " << changed.x << ".."
                  << changed.z << " x " << changed.y << ".." << changed.w << ", footprint "
                  << footprint.x << ".." << footprint.z << " x " << footprint.y << ".."
                  << footprint.w << "\n";
        for (int side = 0; side < 2; ++side) {
            EXPECT_LE(footprint[side], changed[side]) << label;
            EXPECT_GE(footprint[side], changed[side] - 6) << label;
            EXPECT_GE(footprint[side + 2], changed[side + 2]) << label;
            EXPECT_LE(footprint[side + 2], changed[side + 2] + 6) << label;
        }
    }

    // The clip program draws everything where the outside needs it: tags exempt from a probe,
    // MIP (the transfer function's colour at 0 where nothing is kept), the eye inside the object.
    rayCaster.setClipFootprintEnabled(true);
    const ClipSet probe = single(ClipTechnique::DepthPeel, ClipMode::Probe, sphereMesh);
    TagSet exempt;
    exempt.tags = std::make_shared<io::LabelMap>(phantom_.labels);
    exempt.styles.resize(
        *std::max_element(phantom_.labels.labels.begin(), phantom_.labels.labels.end()));
    exempt.untagged.clipped = false;
    rayCaster.setTagSet(exempt);
    rayCaster.setClipSet(probe);
    rayCaster.render(camera_, settings_);
    EXPECT_EQ(rayCaster.lastClipFootprint(), whole) << "exempt tags";
    rayCaster.setTagSet({});
    rayCaster.setTransferFunction(
        transferFunctionPreset("mip", {volume_.minValue, volume_.maxValue}));
    rayCaster.render(camera_, settings_);
    EXPECT_EQ(rayCaster.lastClipFootprint(), whole) << "MIP";
    rayCaster.setTransferFunction(tf_);
    const OrbitCamera outside = camera_;
    camera_.target = glm::dvec3(10, 14, 12);
    camera_.distanceMm = 6.0;
    for (ClipTechnique technique : {ClipTechnique::DepthPeel, ClipTechnique::VoxelBinary}) {
        rayCaster.setClipSet(single(technique, ClipMode::Cut, sphereMesh,
                                    isDepthTechnique(technique)
                                        ? nullptr
                                        : clipVolumeOf(sphere_, volume_.grid, 64, false)));
        rayCaster.render(camera_, settings_);
        EXPECT_EQ(rayCaster.lastClipFootprint(), whole) << clipTechniqueName(technique);
    }
    camera_ = outside;
}

TEST_F(ClipGLTest, VoxelClipSurfaceNormalsAreSmooth)
{
    // The normals of a voxel object's cut face come from the trilinear clip volume, also for a
    // binary (nearest-sampled) one. On a volume of one constant intensity the cut face shows
    // nothing but its lighting, so it can be held against the exact sphere mesh's normals
    // (depth-peel); a binary volume's own nearest steps would light it as a staircase.
    // The phantom's head, filled with one intensity (the sphere reaches out of it).
    io::Volume flat = volume_;
    const std::uint16_t tissue = volume_.stored[volume_.grid.index(32, 32, 32)];
    for (std::uint16_t& value : flat.stored) value = value > tissue / 8 ? tissue : 0;
    const auto render = [&](const ClipSet& clips) { return gpuOf(flat, clips); };
    settings_.size = {160, 160};
    camera_.azimuthDeg = -35.0; // looking into the cavity: from the sphere's centre's direction
    camera_.elevationDeg = 35.0;
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(96));
    const io::Image uncut = render({});
    const io::Image exact = render(single(ClipTechnique::DepthPeel, ClipMode::Cut, sphereMesh));
    // Mean brightness error against the exact normals over the pixels the cut changes.
    const auto faceError = [&](const io::Image& image) {
        double sum = 0.0;
        int count = 0;
        for (std::size_t p = 0; p < exact.rgba.size(); p += 4) {
            if (std::abs(int(exact.rgba[p]) - int(uncut.rgba[p])) < 8) continue;
            sum += std::abs(int(image.rgba[p]) - int(exact.rgba[p]));
            ++count;
        }
        EXPECT_GT(count, 500);
        return count ? sum / count : 0.0;
    };
    for (ClipTechnique technique : {ClipTechnique::VoxelBinary, ClipTechnique::VoxelDistance}) {
        ClipSet clips = single(technique, ClipMode::Cut, sphereMesh);
        clips.objects[0].volume =
            clipVolumeOf(sphere_, volume_.grid, 64, technique == ClipTechnique::VoxelDistance);
        const double lit = faceError(render(clips));
        clips.surfaceShadingVoxels = 0.0f;
        const double unlit = faceError(render(clips));
        std::cout << "[ shading  ] " << clipTechniqueName(technique)
                  << " sphere cut face, mean error against exact normals: " << lit
                  << " levels, without clip-surface shading " << unlit << "\n";
        EXPECT_LT(lit, 0.5 * unlit);
        // Measured 14.7 (binary) and 4.2 (distance) levels; the binary volume's own nearest
        // lookups gave 26.6 for binary. What is left for binary is mostly the staircase of the
        // surface itself.
        EXPECT_LT(lit, technique == ClipTechnique::VoxelBinary ? 20.0 : 6.0);
    }
    // A clip grid of other voxel counts per axis (and voxels that are not cubes) over the same
    // box: the normals must not lean towards the axes with fewer voxels.
    io::Grid skewed = volume_.grid;
    skewed.dims = {40, 64, 24};
    const glm::dvec4 corner = volume_.grid.worldFromVoxel * glm::dvec4(-0.5, -0.5, -0.5, 1.0);
    for (int axis = 0; axis < 3; ++axis)
        skewed.worldFromVoxel[axis] *= double(volume_.grid.dims[axis]) / skewed.dims[axis];
    skewed.worldFromVoxel[3] = glm::dvec4(0.0, 0.0, 0.0, 1.0);
    skewed.worldFromVoxel[3] = corner - skewed.worldFromVoxel * glm::dvec4(-0.5, -0.5, -0.5, 0.0);
    const double band =
        4.0 * std::max({skewed.spacingMm().x, skewed.spacingMm().y, skewed.spacingMm().z});
    const auto field =
        segmentation::clipFieldFrom(segmentation::distanceFromShape(sphere_, skewed, float(band)),
                                    segmentation::ClipFieldKind::Distance);
    ClipSet clips = single(
        ClipTechnique::VoxelDistance, ClipMode::Cut, sphereMesh,
        std::make_shared<ClipVolume>(ClipVolume{field.grid, field.values, true, field.bandMm}));
    const double lit = faceError(render(clips));
    std::cout << "[ shading  ] voxel-distance on a 40 x 64 x 24 clip grid: " << lit << " levels\n";
    EXPECT_LT(lit, 8.0); // coarser on two axes than the 64^3 grid above
    VOLCLIP_EXPECT_IMAGES_CLOSE("voxel-distance-skewed-grid", render(clips),
                                reference::renderReference({flat, tf_, camera_, settings_, clips}),
                                kVoxelLookups);
}

TEST_F(ClipGLTest, OverlayDrawsTheClipMeshTranslucently)
{
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(48));
    ClipSet clips = single(ClipTechnique::DepthPeel, ClipMode::Probe, sphereMesh);
    const io::Image plain = gpu(clips);
    clips.overlayOpacity = 0.35f;
    const io::Image overlaid = gpu(clips);
    VOLCLIP_EXPECT_IMAGES_CLOSE("overlay", overlaid, reference(clips), test::kRoundingOnly);
    // The overlay colour is light blue: the picture turns bluer where the sphere is.
    double blueGain = 0.0;
    for (std::size_t p = 0; p < plain.rgba.size(); p += 4)
        blueGain += double(overlaid.rgba[p + 2]) - double(plain.rgba[p + 2]);
    EXPECT_GT(blueGain / double(plain.width * plain.height), 3.0);
}

TEST_F(ClipGLTest, WireframeOverlayDrawsTheClipMeshEdges)
{
    // A coarse sphere, so its edges are far apart on screen.
    const auto sphereMesh = std::make_shared<io::Mesh>(sphere_.mesh(8));
    ClipSet clips = single(ClipTechnique::DepthPeel, ClipMode::Probe, sphereMesh);
    settings_.size = {256, 256};
    const io::Image plain = gpu(clips);
    clips.overlayOpacity = 0.8f;
    const io::Image faces = gpu(clips);
    clips.overlayWireframe = true;
    const io::Image wire = gpu(clips);
    VOLCLIP_EXPECT_IMAGES_CLOSE("wireframe", wire, reference(clips), test::kRoundingOnly);
    const auto changed = [&](const io::Image& image) {
        int count = 0;
        for (std::size_t p = 0; p < plain.rgba.size(); p += 4)
            for (int c = 0; c < 3; ++c)
                if (std::abs(int(image.rgba[p + c]) - int(plain.rgba[p + c])) > 8) {
                    ++count;
                    break;
                }
        return count;
    };
    const int wirePixels = changed(wire);
    const int facePixels = changed(faces);
    std::cout << "[ overlay  ] pixels changed: wireframe " << wirePixels << ", translucent faces "
              << facePixels << "\n";
    // The faces overlay changes the whole sphere; the wireframe only lines across it.
    EXPECT_GT(wirePixels, facePixels / 20);
    EXPECT_LT(wirePixels, facePixels * 7 / 10);
}

TEST_F(ClipGLTest, SlicingCompositorMatchesTheRayCastReference)
{
    // The paper's pipeline: view-aligned slices blended front to back, clipped per fragment.
    // Slices sample other points of each ray than the reference's ray lattice and skip the
    // clip-surface shading, so both pictures are compared without it.
    const auto torusMesh = std::make_shared<io::Mesh>(torus({0, 0, 4}, 16.0, 7.0));
    ClipSet peel = single(ClipTechnique::DepthPeel, ClipMode::Cut, torusMesh);
    ClipSet voxel = single(ClipTechnique::VoxelDistance, ClipMode::Probe, nullptr,
                           clipVolumeOf(sphere_, volume_.grid, 48, true));
    peel.surfaceShadingVoxels = 0.0f;
    voxel.surfaceShadingVoxels = 0.0f;
    const std::pair<const char*, ClipSet> cases[] = {
        {"none", {}}, {"peel-torus-cut", peel}, {"voxel-sphere-probe", voxel}};
    for (const auto& [name, clips] : cases) {
        const io::Image expected = reference(clips);
        settings_.compositor = Compositor::Slices;
        const io::Image sliced = gpu(clips);
        settings_.compositor = Compositor::RayCast;
        EXPECT_GT(test::coverage(expected), 0.05) << name;
        VOLCLIP_EXPECT_IMAGES_CLOSE(std::string("slices-") + name, sliced, expected,
                                    kSlicesAgainstRays);
    }
}

TEST_F(ClipGLTest, ClipPlanesNarrowEveryRayAsTheReferenceDoes)
{
    // Two planes: x < 4 kept and z > -10 kept (the normal points to the side kept).
    ClipSet planes;
    planes.planes = {{{4.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}}, {{0.0, 0.0, -10.0}, {0.0, 0.0, 2.0}}};
    const io::Image expected = reference(planes);
    const io::Image unclipped = reference({});
    // Measured: 25.7 % of the object's pixels change.
    EXPECT_GT(test::compareImages(expected, unclipped, 8).failingFraction, 0.2)
        << "the planes must cut";
    VOLCLIP_EXPECT_IMAGES_CLOSE("planes", gpu(planes), expected, test::kRoundingOnly);
    settings_.compositor = Compositor::Slices;
    VOLCLIP_EXPECT_IMAGES_CLOSE("planes-slices", gpu(planes), expected, kSlicesAgainstRays);
    settings_.compositor = Compositor::RayCast;
    // The same half-space as a box's depth layers (the paper's way) gives nearly the same picture.
    ClipSet box = single(ClipTechnique::DepthPair, ClipMode::Cut,
                         std::make_shared<io::Mesh>(
                             segmentation::Shape::parse("box:4,-200,-200,200,200,200").mesh(2)));
    box.surfaceShadingVoxels = 0.0f;
    ClipSet plane;
    plane.planes = {{{4.0, 0.0, 0.0}, {-1.0, 0.0, 0.0}}};
    // The box's faces are rasterized into depth layers at pixel centres, the plane is met
    // analytically: along the cut edge some pixels differ. Measured: max delta 47, 0.037 % of
    // the object's pixels off by more than 8, 50.1 dB.
    VOLCLIP_EXPECT_IMAGES_CLOSE(
        "plane-vs-box", gpu(plane), gpu(box),
        {.maxChannelDelta = 64, .maxFailingFraction = 0.002, .minPsnrDb = 46.0});
}

TEST(GpuMemoryGLTest, VolumeAndLabelsTakeTwoBytesPerVoxelAndAClipFieldOne)
{
    // The memory budget: volume 2 bytes per voxel, labels 2, a clip field 1, and nothing else
    // that grows with the volume but the block grid. Measured by what the GL reports for every
    // live texture and buffer (gl::allocatedBytes), and held against the ray caster's own
    // account (RayCaster::gpuBytes, printed by the bench).
    const auto context = gl::createHeadlessContext();
    const io::Phantom phantom = io::makePhantom(160);
    const double voxels = double(phantom.volume.grid.voxelCount());
    RenderSettings settings;
    settings.size = {64, 64};
    const OrbitCamera camera = OrbitCamera::framing(phantom.volume.grid);
    const std::size_t idle = gl::allocatedBytes();
    RayCaster rayCaster(phantom.volume);
    rayCaster.setTransferFunction(
        transferFunctionPreset("mr-default", {phantom.volume.minValue, phantom.volume.maxValue}));
    rayCaster.render(camera, settings);
    const auto used = [&] { return double(gl::allocatedBytes() - idle); };
    const double plain = used();
    EXPECT_NEAR(plain / voxels, 2.0, 0.01);
    EXPECT_NEAR(double(rayCaster.gpuBytes()), plain, 0.005 * plain);

    TagSet tags;
    tags.tags = std::make_shared<io::LabelMap>(phantom.labels);
    const int maxLabel =
        *std::max_element(phantom.labels.labels.begin(), phantom.labels.labels.end());
    tags.styles.resize(std::size_t(maxLabel));
    rayCaster.setTagSet(tags);
    rayCaster.render(camera, settings);
    const double tagged = used();
    // On top of the labels: a table per tag (and tag 0) of 1024 RGBA floats, whatever the volume.
    const double tagTables = double(tags.styles.size() + 1) * 1024.0 * 16.0;
    EXPECT_NEAR((tagged - plain - tagTables) / voxels, 2.0, 0.01);
    EXPECT_NEAR(double(rayCaster.gpuBytes()), tagged, 0.005 * tagged);
    rayCaster.setTagSet({});

    // A clip field over the whole volume, at its resolution: the sphere fills a good part of it.
    const segmentation::Shape sphere = segmentation::Shape::parse("sphere:0,0,0,60");
    for (const bool distance : {false, true}) {
        SCOPED_TRACE(distance ? "voxel-distance" : "voxel-binary");
        ClipSet clips = single(distance ? ClipTechnique::VoxelDistance : ClipTechnique::VoxelBinary,
                               ClipMode::Cut, nullptr,
                               clipVolumeOf(sphere, phantom.volume.grid, 160, distance));
        const double clipVoxels = double(clips.objects[0].volume->grid.voxelCount());
        rayCaster.setClipSet(clips);
        rayCaster.render(camera, settings);
        const double clipped = used();
        // The clip object's targets per pixel (64 x 64 here) are not proportional to the volume.
        const double perPixel = 64.0 * 64.0 * 64.0;
        EXPECT_LE(clipped - plain, clipVoxels + perPixel);
        EXPECT_GT(clipped - plain, (distance ? 0.4 : 1.0) * clipVoxels); // the box, or all of it
        EXPECT_NEAR(double(rayCaster.gpuBytes()), clipped, 0.005 * clipped);
        std::cout << "[ memory   ] " << (distance ? "voxel-distance" : "voxel-binary") << ": "
                  << (clipped - plain) / clipVoxels << " bytes per clip voxel, " << clipped / voxels
                  << " bytes per volume voxel in all\n";
    }
}

namespace {

/// Resident host memory of this process, bytes (/proc/self/statm).
std::size_t residentBytes()
{
    std::ifstream statm("/proc/self/statm");
    std::size_t pages = 0, resident = 0;
    statm >> pages >> resident;
    return resident * std::size_t(sysconf(_SC_PAGE_SIZE));
}

} // namespace

TEST(GpuMemoryGLTest, AThousandFramesWithAMovingClipObjectHoldMemorySteady)
{
    // A long session: the clip objects move every frame (a depth-peel mesh and a distance
    // volume), and are built anew every 100 frames, as the viewer does on a technique switch.
    const auto context = gl::createHeadlessContext();
    const io::Phantom phantom = io::makePhantom(64);
    RayCaster rayCaster(phantom.volume);
    rayCaster.setTransferFunction(
        transferFunctionPreset("mr-default", {phantom.volume.minValue, phantom.volume.maxValue}));
    const segmentation::Shape sphere = segmentation::Shape::parse("sphere:10,14,12,18");
    const auto mesh = std::make_shared<io::Mesh>(sphere.mesh(48));
    const auto volume = clipVolumeOf(sphere, phantom.volume.grid, 48, true);
    const auto clipSet = [&] {
        ClipSet clips = single(ClipTechnique::DepthPeel, ClipMode::Cut, mesh);
        ClipObject distance;
        distance.technique = ClipTechnique::VoxelDistance;
        distance.operation = ClipOperation::Union;
        distance.volume = volume;
        clips.objects.push_back(distance);
        return clips;
    };
    RenderSettings settings;
    settings.size = {48, 48};
    OrbitCamera camera = OrbitCamera::framing(phantom.volume.grid);
    std::size_t gpuAt100 = 0, hostAt100 = 0;
    io::Image first;
    for (int frame = 0; frame < 1000; ++frame) {
        if (frame % 100 == 0) rayCaster.setClipSet(clipSet());
        const double t = frame * 0.05;
        for (std::size_t object = 0; object < 2; ++object)
            rayCaster.setClipTransform(
                object, glm::translate(glm::dmat4(1.0),
                                       glm::dvec3(8.0 * std::sin(t), 6.0 * std::cos(t), 0.0)));
        camera.azimuthDeg = frame * 0.36;
        const io::Image image = rayCaster.render(camera, settings);
        if (frame == 0) first = image;
        if (frame == 100) {
            gpuAt100 = gl::allocatedBytes();
            hostAt100 = residentBytes();
        }
    }
    const std::size_t gpuAt1000 = gl::allocatedBytes();
    const std::size_t hostAt1000 = residentBytes();
    std::cout << "[ memory   ] after 100 and 1000 frames: GPU " << gpuAt100 << " and " << gpuAt1000
              << " bytes, host " << hostAt100 / 1024 << " and " << hostAt1000 / 1024 << " KiB\n";
    EXPECT_GT(test::coverage(first), 0.05); // the frames show the head
    EXPECT_EQ(gpuAt1000, gpuAt100);
    // Host: no growth beyond what allocators keep in reserve. One leaked copy of the clip objects
    // per rebuild (9 of them) or one small buffer per frame would add well over this.
#if defined(__SANITIZE_ADDRESS__)
    // AddressSanitizer holds freed memory in quarantine (up to 256 MiB), so the resident size
    // grows by design there; its leak checker covers the host side in that build instead.
#else
    EXPECT_LT(double(hostAt1000), double(hostAt100) + 4.0 * 1024.0 * 1024.0);
#endif
}
