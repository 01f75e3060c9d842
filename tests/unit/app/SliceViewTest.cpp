#include "SliceView.h"

#include "OverlayTestData.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtx/component_wise.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

using namespace volclip;
using namespace volclip::app;

namespace {

constexpr SliceAxis kAxes[] = {SliceAxis::Axial, SliceAxis::Coronal, SliceAxis::Sagittal};

/// Voxel spacing 1 x 2 x 3 mm and an origin away from 0, so that axes and offsets cannot be
/// mixed up unnoticed.
io::Grid anisotropicGrid(glm::ivec3 dims)
{
    io::Grid grid;
    grid.dims = dims;
    grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-10.0, 20.0, 5.0)) *
                          glm::scale(glm::dmat4(1.0), glm::dvec3(1.0, 2.0, 3.0));
    return grid;
}

io::Volume volumeOn(const io::Grid& grid, std::uint16_t value)
{
    io::Volume volume;
    volume.grid = grid;
    volume.stored.assign(grid.voxelCount(), value);
    return volume;
}

/// The world box of the voxel corners, worked out independently of sliceFrame.
void worldBox(const io::Grid& grid, glm::dvec3& lo, glm::dvec3& hi)
{
    lo = glm::dvec3(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (int x = 0; x < 2; ++x)
        for (int y = 0; y < 2; ++y)
            for (int z = 0; z < 2; ++z) {
                const glm::dvec3 voxel = glm::dvec3(x, y, z) * glm::dvec3(grid.dims) - 0.5;
                const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
                lo = glm::min(lo, world);
                hi = glm::max(hi, world);
            }
}

int normalAxisOf(SliceAxis axis)
{
    return axis == SliceAxis::Axial ? 2 : axis == SliceAxis::Coronal ? 1 : 0;
}

/// (u axis, v axis) of the world, as world axis indices: the view's two in-plane axes.
glm::ivec2 inPlaneAxesOf(SliceAxis axis)
{
    return axis == SliceAxis::Axial     ? glm::ivec2(0, 1)
           : axis == SliceAxis::Coronal ? glm::ivec2(0, 2)
                                        : glm::ivec2(1, 2);
}

glm::u8vec4 pixelAt(const SliceImage& image, int u, int v)
{
    return image.rgba[std::size_t(v) * std::size_t(image.size.x) + std::size_t(u)];
}

/// The pixel with the largest red channel (the first of equals, row by row).
glm::ivec2 brightestPixel(const SliceImage& image)
{
    glm::ivec2 best(-1);
    int bestValue = -1;
    for (int v = 0; v < image.size.y; ++v)
        for (int u = 0; u < image.size.x; ++u)
            if (pixelAt(image, u, v).r > bestValue) {
                bestValue = pixelAt(image, u, v).r;
                best = {u, v};
            }
    return best;
}

/// An axis-aligned cube [lo, lo + side]^3, 12 triangles, counter-clockwise seen from outside.
io::Mesh cubeMesh(glm::vec3 lo, float side)
{
    io::Mesh mesh;
    for (int i = 0; i < 8; ++i)
        mesh.positions.push_back(lo + side * glm::vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    const unsigned quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                  {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
        mesh.triangles.push_back({q[0], q[1], q[2]});
        mesh.triangles.push_back({q[0], q[2], q[3]});
    }
    return mesh;
}

/// A regular octahedron of `radius` around `centre`, counter-clockwise seen from outside.
io::Mesh octahedronMesh(glm::vec3 centre, float radius)
{
    io::Mesh mesh;
    mesh.positions = {centre + glm::vec3(radius, 0, 0),  centre + glm::vec3(0, radius, 0),
                      centre + glm::vec3(-radius, 0, 0), centre + glm::vec3(0, -radius, 0),
                      centre + glm::vec3(0, 0, radius),  centre + glm::vec3(0, 0, -radius)};
    for (unsigned i = 0; i < 4; ++i) {
        const unsigned next = (i + 1) % 4;
        mesh.triangles.push_back({i, next, 4});
        mesh.triangles.push_back({next, i, 5});
    }
    return mesh;
}

/// Every triangle's normal points away from the mesh's centroid: the fixtures are what they
/// claim to be.
void expectOutward(const io::Mesh& mesh)
{
    glm::dvec3 centroid(0.0);
    for (const glm::vec3& p : mesh.positions) centroid += glm::dvec3(p);
    centroid /= double(mesh.positions.size());
    for (const glm::uvec3& t : mesh.triangles) {
        const glm::dvec3 a(mesh.positions[t.x]), b(mesh.positions[t.y]), c(mesh.positions[t.z]);
        EXPECT_GT(glm::dot(glm::cross(b - a, c - a), (a + b + c) / 3.0 - centroid), 0.0);
    }
}

double totalLength(const std::vector<Segment2>& segments)
{
    double length = 0.0;
    for (const Segment2& s : segments) length += glm::length(s.b - s.a);
    return length;
}

/// Each segment's end is exactly one segment's start, and no segment has zero length: a closed
/// contour without gaps or duplicates.
void expectClosedChain(const std::vector<Segment2>& segments)
{
    for (const Segment2& s : segments) {
        EXPECT_NE(s.a, s.b);
        const auto next = std::count_if(segments.begin(), segments.end(),
                                        [&](const Segment2& t) { return t.a == s.b; });
        EXPECT_EQ(next, 1);
    }
}

/// A grid of 0.5 mm voxels covering [-10, 10]^3 mm.
io::Grid halfMillimetreGrid()
{
    io::Grid grid;
    grid.dims = glm::ivec3(40);
    grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-9.75)) *
                          glm::scale(glm::dmat4(1.0), glm::dvec3(0.5));
    return grid;
}

} // namespace

TEST(SliceViewTest, AxisNames)
{
    EXPECT_STREQ(sliceAxisName(SliceAxis::Axial), "axial");
    EXPECT_STREQ(sliceAxisName(SliceAxis::Coronal), "coronal");
    EXPECT_STREQ(sliceAxisName(SliceAxis::Sagittal), "sagittal");
}

TEST(SliceViewTest, FrameCoversTheBoxInPixelsOfTheSmallestSpacing)
{
    const io::Grid grid = anisotropicGrid({10, 20, 30});
    const glm::dvec3 extentMm = glm::dvec3(grid.dims) * grid.spacingMm();
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const SliceFrame frame = sliceFrame(grid, axis, 0.0);
        const glm::ivec2 along = inPlaneAxesOf(axis);
        EXPECT_EQ(frame.axis, axis);
        EXPECT_DOUBLE_EQ(frame.pixelMm, 1.0);
        // Axis-aligned, whole multiples of the pixel: exactly the box, no spare pixel.
        EXPECT_EQ(frame.size.x, int(std::lround(extentMm[along.x] / frame.pixelMm)));
        EXPECT_EQ(frame.size.y, int(std::lround(extentMm[along.y] / frame.pixelMm)));
    }

    // An oblique grid (rotated 30 degrees about z, then tilted): the raster covers its world
    // bounding box with less than one pixel to spare.
    io::Grid oblique = grid;
    oblique.worldFromVoxel = glm::rotate(glm::dmat4(1.0), glm::radians(30.0), {0.0, 0.0, 1.0}) *
                             glm::rotate(glm::dmat4(1.0), glm::radians(10.0), {1.0, 0.0, 0.0}) *
                             grid.worldFromVoxel;
    glm::dvec3 lo, hi;
    worldBox(oblique, lo, hi);
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const SliceFrame frame = sliceFrame(oblique, axis, 0.0);
        const glm::ivec2 along = inPlaneAxesOf(axis);
        EXPECT_DOUBLE_EQ(frame.pixelMm, 1.0);
        for (int i = 0; i < 2; ++i) {
            const double extent = hi[along[i]] - lo[along[i]];
            EXPECT_GE(frame.size[i] * frame.pixelMm, extent - 1e-9);
            EXPECT_LT((frame.size[i] - 1) * frame.pixelMm, extent);
        }
        // The raster is centred on the box.
        const glm::dvec3 centre = worldOfPixel(frame, 0.5 * (glm::dvec2(frame.size) - 1.0));
        EXPECT_NEAR(centre[along.x], 0.5 * (lo[along.x] + hi[along.x]), 1e-9);
        EXPECT_NEAR(centre[along.y], 0.5 * (lo[along.y] + hi[along.y]), 1e-9);
    }
}

TEST(SliceViewTest, PixelCornersLieOnTheBoxAndPixelsRoundTrip)
{
    const io::Grid grid = anisotropicGrid({10, 20, 30});
    glm::dvec3 lo, hi;
    worldBox(grid, lo, hi);
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const int normal = normalAxisOf(axis);
        const double position = 0.3 * lo[normal] + 0.7 * hi[normal];
        const SliceFrame frame = sliceFrame(grid, axis, position);
        EXPECT_DOUBLE_EQ(frame.positionMm, position);

        // Pixel centres sit at integers, so the raster's outer corners are at -0.5 and
        // size - 0.5, and those lie on the box's faces.
        const glm::dvec3 a = worldOfPixel(frame, {-0.5, -0.5});
        const glm::dvec3 b = worldOfPixel(frame, glm::dvec2(frame.size) - 0.5);
        const glm::ivec2 along = inPlaneAxesOf(axis);
        for (const int i : {along.x, along.y}) {
            EXPECT_NEAR(std::min(a[i], b[i]), lo[i], 1e-9);
            EXPECT_NEAR(std::max(a[i], b[i]), hi[i], 1e-9);
        }
        EXPECT_NEAR(glm::distance(worldOfPixel(frame, {1.0, 0.0}), worldOfPixel(frame, {0.0, 0.0})),
                    frame.pixelMm, 1e-12);

        for (const glm::dvec2 pixel : {glm::dvec2(0.0), glm::dvec2(3.25, 7.5),
                                       glm::dvec2(frame.size) - 1.0, glm::dvec2(-2.0, 40.0)}) {
            const glm::dvec3 world = worldOfPixel(frame, pixel);
            EXPECT_NEAR(world[normal], frame.positionMm, 1e-9); // on the plane
            const glm::dvec2 back = pixelOfWorld(frame, world);
            EXPECT_NEAR(back.x, pixel.x, 1e-9);
            EXPECT_NEAR(back.y, pixel.y, 1e-9);
            // Off the plane: projected onto it.
            glm::dvec3 off = world;
            off[normal] += 17.0;
            const glm::dvec2 projected = pixelOfWorld(frame, off);
            EXPECT_NEAR(projected.x, pixel.x, 1e-9);
            EXPECT_NEAR(projected.y, pixel.y, 1e-9);
        }
    }
}

TEST(SliceViewTest, PositionIsClampedIntoTheBoxRange)
{
    const io::Grid grid = anisotropicGrid({10, 20, 30});
    glm::dvec3 lo, hi;
    worldBox(grid, lo, hi);
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const int normal = normalAxisOf(axis);
        const SliceFrame below = sliceFrame(grid, axis, lo[normal] - 1000.0);
        EXPECT_NEAR(below.minPositionMm, lo[normal], 1e-9);
        EXPECT_NEAR(below.maxPositionMm, hi[normal], 1e-9);
        EXPECT_DOUBLE_EQ(below.positionMm, below.minPositionMm);
        EXPECT_NEAR(worldOfPixel(below, {2.0, 3.0})[normal], below.minPositionMm, 1e-9);
        const SliceFrame above = sliceFrame(grid, axis, hi[normal] + 0.01);
        EXPECT_DOUBLE_EQ(above.positionMm, above.maxPositionMm);
        EXPECT_NEAR(worldOfPixel(above, {2.0, 3.0})[normal], above.maxPositionMm, 1e-9);
    }
}

TEST(SliceViewTest, OrientationLettersFollowSlicer)
{
    const io::Grid grid = anisotropicGrid({4, 4, 4});
    const auto letters = [&](SliceAxis axis) {
        const std::array<char, 4> o = sliceFrame(grid, axis, 0.0).orientation;
        return std::string(o.begin(), o.end());
    };
    EXPECT_EQ(letters(SliceAxis::Axial), "RLAP");
    EXPECT_EQ(letters(SliceAxis::Coronal), "RLSI");
    EXPECT_EQ(letters(SliceAxis::Sagittal), "APSI"); // anterior on the left, as Slicer
}

/// RAS: +x is the patient's right, shown on the image's left (radiological, 'R' at the left
/// edge); +y anterior; +z superior, on top. A bright voxel at an extreme of one axis must show
/// up at the edge whose letter names that direction. Isotropic 1.5 mm voxels, so pixel centres
/// are voxel centres and the voxel is exactly one pixel.
TEST(SliceViewTest, BrightVoxelsAppearAtTheEdgeTheirLetterNames)
{
    io::Grid grid;
    grid.dims = {9, 7, 5};
    grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-30.0, 12.0, 40.0)) *
                          glm::scale(glm::dmat4(1.0), glm::dvec3(1.5));
    const glm::ivec3 centre = grid.dims / 2;
    const glm::ivec3 last = grid.dims - 1;
    struct Case {
        glm::ivec3 voxel;
        char letter;
    };
    const Case cases[] = {{{last.x, centre.y, centre.z}, 'R'}, {{0, centre.y, centre.z}, 'L'},
                          {{centre.x, last.y, centre.z}, 'A'}, {{centre.x, 0, centre.z}, 'P'},
                          {{centre.x, centre.y, last.z}, 'S'}, {{centre.x, centre.y, 0}, 'I'}};
    int views = 0;
    for (const Case& c : cases) {
        io::Volume volume = volumeOn(grid, 0);
        volume.stored[grid.index(c.voxel.x, c.voxel.y, c.voxel.z)] = 1000;
        const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(glm::dvec3(c.voxel), 1.0));
        for (const SliceAxis axis : kAxes) {
            const SliceFrame frame = sliceFrame(grid, axis, world[normalAxisOf(axis)]);
            const auto edge =
                std::find(frame.orientation.begin(), frame.orientation.end(), c.letter);
            if (edge == frame.orientation.end()) continue; // along this view's normal
            SCOPED_TRACE(std::string(sliceAxisName(axis)) + " " + c.letter);
            ++views;
            const SliceImage image = renderSlice(volume, frame, {0.0, 500.0}, nullptr);
            const glm::ivec2 bright = brightestPixel(image);
            EXPECT_EQ(pixelAt(image, bright.x, bright.y).r, 255);
            switch (edge - frame.orientation.begin()) {
            case 0: EXPECT_EQ(bright.x, 0); break;
            case 1: EXPECT_EQ(bright.x, frame.size.x - 1); break;
            case 2: EXPECT_EQ(bright.y, 0); break;
            default: EXPECT_EQ(bright.y, frame.size.y - 1); break;
            }
            // Only that pixel is lit, and the geometry alone puts the voxel there too.
            EXPECT_EQ(std::count_if(image.rgba.begin(), image.rgba.end(),
                                    [](glm::u8vec4 p) { return p.r > 0; }),
                      1);
            const glm::dvec2 pixel = pixelOfWorld(frame, world);
            EXPECT_NEAR(pixel.x, bright.x, 1e-9);
            EXPECT_NEAR(pixel.y, bright.y, 1e-9);
        }
    }
    EXPECT_EQ(views, 12); // each direction in the two views that show it
}

TEST(SliceViewTest, RenderMapsTheWindowOverTrilinearIntensity)
{
    // Trilinear interpolation reproduces a linear function exactly between the voxel centres,
    // so every pixel there has a grey known from its world position alone.
    const io::Grid grid = anisotropicGrid({6, 5, 4});
    io::Volume volume = volumeOn(grid, 0);
    const auto linear = [](glm::dvec3 voxel) {
        return 100.0 + 10.0 * voxel.x + 30.0 * voxel.y + 70.0 * voxel.z;
    };
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = 0; j < grid.dims.y; ++j)
            for (int i = 0; i < grid.dims.x; ++i)
                volume.stored[grid.index(i, j, k)] = std::uint16_t(linear({i, j, k}));
    const render::Window window{150.0, 400.0};
    const glm::dmat4 voxelFromWorld = grid.voxelFromWorld();
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const int normal = normalAxisOf(axis);
        // A plane between voxel centres, so the normal direction is interpolated too.
        const glm::dvec3 planeVoxel(1.3, 2.6, 1.4);
        const glm::dvec3 planeWorld(grid.worldFromVoxel * glm::dvec4(planeVoxel, 1.0));
        const SliceFrame frame = sliceFrame(grid, axis, planeWorld[normal]);
        const SliceImage image = renderSlice(volume, frame, window, nullptr);
        ASSERT_EQ(image.size, frame.size);
        ASSERT_EQ(image.rgba.size(), std::size_t(frame.size.x) * std::size_t(frame.size.y));
        int checked = 0;
        for (int v = 0; v < frame.size.y; ++v)
            for (int u = 0; u < frame.size.x; ++u) {
                const glm::dvec3 voxel(voxelFromWorld *
                                       glm::dvec4(worldOfPixel(frame, {u, v}), 1.0));
                if (glm::any(glm::lessThan(voxel, glm::dvec3(0.0))) ||
                    glm::any(glm::greaterThan(voxel, glm::dvec3(grid.dims - 1))))
                    continue;
                const double t =
                    std::clamp((linear(voxel) - window.low) / (window.high - window.low), 0.0, 1.0);
                const glm::u8vec4 pixel = pixelAt(image, u, v);
                // 1 level: float sampling and rounding.
                EXPECT_NEAR(pixel.r, t * 255.0, 1.0) << u << ", " << v;
                EXPECT_EQ(pixel.g, pixel.r);
                EXPECT_EQ(pixel.b, pixel.r);
                EXPECT_EQ(pixel.a, 255);
                ++checked;
            }
        EXPECT_GT(checked, frame.size.x * frame.size.y / 3);
    }
}

TEST(SliceViewTest, VoxelAtTheLevelIsMidGreyThroughScaleAndOffset)
{
    const io::Grid grid = anisotropicGrid({5, 4, 3});
    io::Volume volume = volumeOn(grid, 0);
    const glm::ivec3 voxel(3, 1, 2);
    volume.stored[grid.index(voxel.x, voxel.y, voxel.z)] = 1000;
    const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(glm::dvec3(voxel), 1.0));
    const SliceFrame frame = sliceFrame(grid, SliceAxis::Coronal, world.y);
    const glm::ivec2 pixel(glm::round(pixelOfWorld(frame, world)));

    const render::Window window = render::Window::fromWidthLevel(400.0, 1000.0);
    // Near, not equal: the level is 127.5 and float sampling may land either side.
    EXPECT_NEAR(pixelAt(renderSlice(volume, frame, window, nullptr), pixel.x, pixel.y).r, 128, 1);
    // Intensity, not the stored value, goes through the window: 2 * 1000 - 1000 = 1000 again,
    // and the background (stored 0) at -1000 is below the window.
    volume.scale = 2.0;
    volume.offset = -1000.0;
    const SliceImage scaled = renderSlice(volume, frame, window, nullptr);
    EXPECT_NEAR(pixelAt(scaled, pixel.x, pixel.y).r, 128, 1);
    EXPECT_EQ(pixelAt(scaled, 0, 0).r, 0);
    volume.offset = -800.0; // 1200: at the top of the window
    EXPECT_EQ(pixelAt(renderSlice(volume, frame, window, nullptr), pixel.x, pixel.y).r, 255);
}

TEST(SliceViewTest, OutsideTheVolumeIsBlack)
{
    // Rotated 45 degrees about z: the corners of the axial raster (the box of the rotated
    // grid) are outside the volume, its centre inside.
    io::Grid grid = anisotropicGrid({20, 10, 4});
    grid.worldFromVoxel =
        glm::rotate(glm::dmat4(1.0), glm::radians(45.0), {0.0, 0.0, 1.0}) * grid.worldFromVoxel;
    const io::Volume volume = volumeOn(grid, 500);
    const SliceFrame frame = sliceFrame(grid, SliceAxis::Axial, grid.centreWorld().z);
    const SliceImage image = renderSlice(volume, frame, {0.0, 100.0}, nullptr);
    const glm::dmat4 voxelFromWorld = grid.voxelFromWorld();
    int inside = 0, outside = 0;
    for (int v = 0; v < frame.size.y; ++v)
        for (int u = 0; u < frame.size.x; ++u) {
            const glm::dvec3 voxel(voxelFromWorld * glm::dvec4(worldOfPixel(frame, {u, v}), 1.0));
            const glm::dvec3 margin = glm::min(voxel + 0.5, glm::dvec3(grid.dims) - 0.5 - voxel);
            const double nearestFace = std::min({margin.x, margin.y, margin.z});
            if (std::abs(nearestFace) < 1e-3) continue; // on a face: either is right
            const glm::u8vec4 expected =
                nearestFace > 0.0 ? glm::u8vec4(255, 255, 255, 255) : glm::u8vec4(0, 0, 0, 255);
            EXPECT_EQ(pixelAt(image, u, v), expected) << u << ", " << v;
            ++(nearestFace > 0.0 ? inside : outside);
        }
    EXPECT_GT(inside, 100);
    EXPECT_GT(outside, 100);
    EXPECT_EQ(pixelAt(image, 0, 0), glm::u8vec4(0, 0, 0, 255));
}

namespace {

/// A label map on a coarser grid than the volume (2 mm voxels, shifted by a quarter voxel so no
/// pixel centre falls on a label voxel face): label 3 in x < 0, label 4 in x >= 4 (world),
/// nothing between.
io::LabelMap halvesLabelMap()
{
    io::LabelMap labels;
    labels.grid.dims = {12, 12, 12};
    labels.grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-11.5)) *
                                 glm::scale(glm::dmat4(1.0), glm::dvec3(2.0));
    labels.labels.assign(labels.grid.voxelCount(), 0);
    for (int k = 0; k < 12; ++k)
        for (int j = 0; j < 12; ++j)
            for (int i = 0; i < 12; ++i) {
                const double x = -11.5 + 2.0 * i;
                labels.labels[labels.grid.index(i, j, k)] = x < 0.0 ? 3 : x >= 4.0 ? 4 : 0;
            }
    return labels;
}

/// The label nearest to a world position, worked out independently of renderSlice.
std::uint16_t labelAtWorld(const io::LabelMap& labels, const glm::dvec3& world)
{
    const glm::dvec3 voxel(labels.grid.voxelFromWorld() * glm::dvec4(world, 1.0));
    const glm::ivec3 i(glm::floor(voxel + 0.5));
    if (glm::any(glm::lessThan(i, glm::ivec3(0))) ||
        glm::any(glm::greaterThanEqual(i, labels.grid.dims)))
        return 0;
    return labels.labels[labels.grid.index(i.x, i.y, i.z)];
}

} // namespace

TEST(SliceViewTest, FillBlendsTheLabelColourAtOpacityAndHiddenLabelsLeaveTheGrey)
{
    const io::Grid grid = halfMillimetreGrid();
    const io::Volume volume = volumeOn(grid, 1000);
    const render::Window window = render::Window::fromWidthLevel(400.0, 1000.0); // grey 128
    const io::LabelMap labels = halvesLabelMap();
    LabelOverlay overlay;
    overlay.labels = &labels;
    overlay.colourOfLabel.assign(65536, glm::u8vec4(0));
    overlay.colourOfLabel[3] = {255, 0, 40, 255};
    overlay.colourOfLabel[4] = {0, 255, 0, 0}; // hidden
    overlay.opacity = 0.5f;

    for (const SliceAxis axis : {SliceAxis::Axial, SliceAxis::Coronal}) {
        SCOPED_TRACE(sliceAxisName(axis));
        const SliceFrame frame = sliceFrame(grid, axis, 1.1);
        const SliceImage plain = renderSlice(volume, frame, window, nullptr);
        const SliceImage image = renderSlice(volume, frame, window, &overlay);
        ASSERT_NEAR(pixelAt(plain, frame.size.x / 2, frame.size.y / 2).r, 128, 1);
        int counts[5] = {};
        for (int v = 0; v < frame.size.y; ++v)
            for (int u = 0; u < frame.size.x; ++u) {
                const std::uint16_t id = labelAtWorld(labels, worldOfPixel(frame, {u, v}));
                const glm::u8vec4 grey = pixelAt(plain, u, v);
                const glm::u8vec4 got = pixelAt(image, u, v);
                if (id == 3) {
                    const glm::dvec3 expected =
                        0.5 * glm::dvec3(grey) + 0.5 * glm::dvec3(255, 0, 40);
                    EXPECT_NEAR(got.r, expected.r, 0.51);
                    EXPECT_NEAR(got.g, expected.g, 0.51);
                    EXPECT_NEAR(got.b, expected.b, 0.51);
                    EXPECT_EQ(got.a, 255);
                } else {
                    EXPECT_EQ(got, grey) << "label " << id << " at " << u << ", " << v;
                }
                ++counts[id];
            }
        // Both halves are in view: the test saw the label and the hidden one.
        EXPECT_GT(counts[3], 100);
        EXPECT_GT(counts[4], 100);
        EXPECT_GT(counts[0], 100);
    }
}

TEST(SliceViewTest, OutlineDrawsOnlyPixelsWithAnotherLabelBeside)
{
    // The label grid is the volume's, so in an axial slice each pixel is one label voxel.
    const io::Grid grid = halfMillimetreGrid();
    const io::Volume volume = volumeOn(grid, 1000);
    const render::Window window = render::Window::fromWidthLevel(400.0, 1000.0);
    io::LabelMap labels;
    labels.grid = grid;
    labels.labels.assign(grid.voxelCount(), 0);
    const glm::ivec2 blockLo(10, 12), blockSize(6, 5);
    for (int k = 0; k < grid.dims.z; ++k)
        for (int j = blockLo.y; j < blockLo.y + blockSize.y; ++j)
            for (int i = blockLo.x; i < blockLo.x + blockSize.x; ++i)
                labels.labels[grid.index(i, j, k)] = 7;
    LabelOverlay overlay;
    overlay.labels = &labels;
    overlay.colourOfLabel.assign(65536, glm::u8vec4(0));
    overlay.colourOfLabel[7] = {0, 0, 255, 255};
    overlay.opacity = 1.0f;

    const SliceFrame frame = sliceFrame(grid, SliceAxis::Axial, 0.0);
    const auto isBlue = [](glm::u8vec4 p) { return p == glm::u8vec4(0, 0, 255, 255); };
    const auto inBlock = [&](int u, int v) {
        const glm::dvec3 world = worldOfPixel(frame, {u, v});
        const glm::dvec3 voxel(grid.voxelFromWorld() * glm::dvec4(world, 1.0));
        const glm::ivec2 i(glm::round(glm::dvec2(voxel)));
        return glm::all(glm::greaterThanEqual(i, blockLo)) &&
               glm::all(glm::lessThan(i, blockLo + blockSize));
    };

    const SliceImage plain = renderSlice(volume, frame, window, nullptr);
    overlay.outline = false;
    const SliceImage filled = renderSlice(volume, frame, window, &overlay);
    overlay.outline = true;
    const SliceImage outlined = renderSlice(volume, frame, window, &overlay);
    int filledCount = 0, outlineCount = 0;
    for (int v = 0; v < frame.size.y; ++v)
        for (int u = 0; u < frame.size.x; ++u) {
            const bool inside = inBlock(u, v);
            const bool boundary = inside && !(inBlock(u - 1, v) && inBlock(u + 1, v) &&
                                              inBlock(u, v - 1) && inBlock(u, v + 1));
            EXPECT_EQ(isBlue(pixelAt(filled, u, v)), inside) << u << ", " << v;
            EXPECT_EQ(isBlue(pixelAt(outlined, u, v)), boundary) << u << ", " << v;
            if (!boundary) {
                EXPECT_EQ(pixelAt(outlined, u, v), pixelAt(plain, u, v));
            }
            filledCount += isBlue(pixelAt(filled, u, v));
            outlineCount += isBlue(pixelAt(outlined, u, v));
        }
    EXPECT_EQ(filledCount, blockSize.x * blockSize.y);
    EXPECT_EQ(outlineCount, blockSize.x * blockSize.y - (blockSize.x - 2) * (blockSize.y - 2));
}

TEST(SliceViewTest, OutlineClosesALabelAtTheRasterEdge)
{
    // A label filling the whole grid has no neighbour of another label inside the raster; its
    // outline is the raster's rim, where the labels beyond the box are 0.
    const io::Grid grid = anisotropicGrid({6, 5, 4});
    const io::Volume volume = volumeOn(grid, 0);
    io::LabelMap labels;
    labels.grid = grid;
    labels.labels.assign(grid.voxelCount(), 2);
    LabelOverlay overlay;
    overlay.labels = &labels;
    overlay.colourOfLabel.assign(65536, glm::u8vec4(0));
    overlay.colourOfLabel[2] = {200, 100, 50, 255};
    overlay.opacity = 1.0f;
    overlay.outline = true;
    const SliceFrame frame = sliceFrame(grid, SliceAxis::Sagittal, grid.centreWorld().x);
    const SliceImage image = renderSlice(volume, frame, {0.0, 1.0}, &overlay);
    for (int v = 0; v < frame.size.y; ++v)
        for (int u = 0; u < frame.size.x; ++u) {
            const bool rim = u == 0 || v == 0 || u == frame.size.x - 1 || v == frame.size.y - 1;
            EXPECT_EQ(pixelAt(image, u, v).r, rim ? 200 : 0) << u << ", " << v;
        }
}

TEST(SliceViewTest, LabelColoursComeFromTheTableElseFromTheId)
{
    io::LabelTable table;
    table.entries[2] = {"coloured", {10, 20, 30}, true};
    table.entries[3] = {"no colour", {200, 200, 200}, false};
    const std::vector<std::uint16_t> ids = {0, 2, 3, 7, 65535};
    const std::vector<glm::u8vec4> colours = labelColours(&table, ids);
    const std::vector<glm::u8vec4> untabled = labelColours(nullptr, ids);
    ASSERT_EQ(colours.size(), 65536u);
    ASSERT_EQ(untabled.size(), 65536u);

    EXPECT_EQ(colours[2], glm::u8vec4(10, 20, 30, 255));
    EXPECT_EQ(colours[0].a, 0);
    for (const std::uint16_t id : {3, 7, 65535}) {
        EXPECT_EQ(colours[id].a, 255) << id;
        EXPECT_EQ(colours[id], untabled[id]) << id; // generated, the same with or without table
    }
    EXPECT_NE(glm::u8vec3(colours[3]), glm::u8vec3(200, 200, 200)); // not the unset default
    for (const std::uint16_t id : {1, 4, 5, 6, 8, 1000}) EXPECT_EQ(colours[id].a, 0) << id;
    EXPECT_EQ(labelColours(nullptr, ids), untabled); // deterministic

    // Generated colours are distinct from each other for the IDs an atlas typically uses.
    std::vector<std::uint16_t> many(255);
    for (std::size_t i = 0; i < many.size(); ++i) many[i] = std::uint16_t(i + 1);
    const std::vector<glm::u8vec4> generated = labelColours(nullptr, many);
    for (std::size_t a = 1; a <= 255; ++a) {
        EXPECT_EQ(generated[a].a, 255);
        for (std::size_t b = a + 1; b <= 255; ++b)
            EXPECT_NE(glm::u8vec3(generated[a]), glm::u8vec3(generated[b])) << a << " " << b;
    }
}

TEST(SliceViewTest, CubeCutAtMidHeightGivesItsPerimeter)
{
    const float side = 6.0f;
    const io::Mesh cube = cubeMesh({-2.0f, -3.0f, -1.0f}, side);
    expectOutward(cube);
    const io::Grid grid = halfMillimetreGrid();
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const int normal = normalAxisOf(axis);
        const double middle = double(cube.positions[0][normal]) + 0.5 * side;
        const SliceFrame frame = sliceFrame(grid, axis, middle + 0.123);
        const std::vector<Segment2> segments = meshCrossSection(cube, glm::dmat4(1.0), frame);
        EXPECT_EQ(segments.size(), 8u); // two triangles on each of four side faces
        const double perimeterPixels = 4.0 * side / frame.pixelMm;
        EXPECT_NEAR(totalLength(segments), perimeterPixels, 1e-6 * perimeterPixels);
        expectClosedChain(segments);
        // The segments lie on the square's outline, in pixels.
        glm::dvec3 lo3(cube.positions[0]), hi3 = lo3 + double(side);
        const glm::dvec2 p = pixelOfWorld(frame, lo3), q = pixelOfWorld(frame, hi3);
        const glm::dvec2 lo = glm::min(p, q), hi = glm::max(p, q);
        for (const Segment2& s : segments)
            for (const glm::dvec2 end : {s.a, s.b}) {
                const glm::dvec2 toEdge = glm::min(glm::abs(end - lo), glm::abs(end - hi));
                EXPECT_LT(std::min(toEdge.x, toEdge.y), 1e-9);
                EXPECT_TRUE(glm::all(glm::greaterThan(end, lo - 1e-9)) &&
                            glm::all(glm::lessThan(end, hi + 1e-9)));
            }
    }
}

TEST(SliceViewTest, PlaneMissingTheMeshGivesNoSegments)
{
    const io::Mesh cube = cubeMesh({-2.0f, -3.0f, -1.0f}, 6.0f);
    const io::Grid grid = halfMillimetreGrid();
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        EXPECT_TRUE(meshCrossSection(cube, glm::dmat4(1.0), sliceFrame(grid, axis, 8.0)).empty());
        EXPECT_TRUE(meshCrossSection(cube, glm::dmat4(1.0), sliceFrame(grid, axis, -7.0)).empty());
        EXPECT_FALSE(meshCrossSection(cube, glm::dmat4(1.0), sliceFrame(grid, axis, 0.5)).empty());
    }
}

TEST(SliceViewTest, TranslatedMeshMovesItsSegmentsByTheMatchingPixels)
{
    const io::Mesh cube = cubeMesh({-2.0f, -3.0f, -1.0f}, 6.0f);
    const io::Grid grid = halfMillimetreGrid();
    const glm::dvec3 shiftMm(1.5, -2.0, 0.75);
    const glm::dmat4 moved = glm::translate(glm::dmat4(1.0), shiftMm);
    // RAS with u towards -x (axial, coronal) or +y (sagittal), v towards -y (axial) or -z.
    const struct {
        SliceAxis axis;
        glm::dvec2 shiftPixels;
    } cases[] = {{SliceAxis::Axial, glm::dvec2(-shiftMm.x, -shiftMm.y) / 0.5},
                 {SliceAxis::Coronal, glm::dvec2(-shiftMm.x, -shiftMm.z) / 0.5},
                 {SliceAxis::Sagittal, glm::dvec2(-shiftMm.y, -shiftMm.z) / 0.5}};
    for (const auto& c : cases) {
        SCOPED_TRACE(sliceAxisName(c.axis));
        const int normal = normalAxisOf(c.axis);
        const SliceFrame frame = sliceFrame(grid, c.axis, 0.4);
        // The moved cube cut at the same height relative to it.
        const SliceFrame movedFrame = sliceFrame(grid, c.axis, 0.4 + shiftMm[normal]);
        const std::vector<Segment2> still = meshCrossSection(cube, glm::dmat4(1.0), frame);
        const std::vector<Segment2> shifted = meshCrossSection(cube, moved, movedFrame);
        ASSERT_EQ(still.size(), shifted.size());
        ASSERT_FALSE(still.empty());
        for (std::size_t i = 0; i < still.size(); ++i) {
            EXPECT_NEAR(shifted[i].a.x - still[i].a.x, c.shiftPixels.x, 1e-9);
            EXPECT_NEAR(shifted[i].a.y - still[i].a.y, c.shiftPixels.y, 1e-9);
            EXPECT_NEAR(shifted[i].b.x - still[i].b.x, c.shiftPixels.x, 1e-9);
            EXPECT_NEAR(shifted[i].b.y - still[i].b.y, c.shiftPixels.y, 1e-9);
        }
        // Moved within the plane only: the same frame cuts it at the same height.
        glm::dvec3 inPlane = shiftMm;
        inPlane[normal] = 0.0;
        const std::vector<Segment2> slid =
            meshCrossSection(cube, glm::translate(glm::dmat4(1.0), inPlane), frame);
        ASSERT_EQ(slid.size(), still.size());
        EXPECT_NEAR(slid[0].a.x - still[0].a.x, c.shiftPixels.x, 1e-9);
        EXPECT_NEAR(slid[0].a.y - still[0].a.y, c.shiftPixels.y, 1e-9);
    }
}

TEST(SliceViewTest, VerticesOnThePlaneGiveNoGapsAndNoDegenerateSegments)
{
    const io::Grid grid = halfMillimetreGrid();

    // The cube's top face lies in the plane: on-plane vertices count as above, so the top
    // edges of the side faces are the contour, each once.
    const io::Mesh cube = cubeMesh({-2.0f, -3.0f, -1.0f}, 6.0f);
    const SliceFrame top = sliceFrame(grid, SliceAxis::Axial, 5.0);
    ASSERT_EQ(top.positionMm, 5.0);
    const std::vector<Segment2> topSegments = meshCrossSection(cube, glm::dmat4(1.0), top);
    EXPECT_EQ(topSegments.size(), 4u);
    EXPECT_NEAR(totalLength(topSegments), 4.0 * 6.0 / top.pixelMm, 1e-9);
    expectClosedChain(topSegments);
    // The bottom face in the plane is above it too: the whole cube is, nothing is cut.
    EXPECT_TRUE(
        meshCrossSection(cube, glm::dmat4(1.0), sliceFrame(grid, SliceAxis::Axial, -1.0)).empty());

    // An octahedron cut through its four equatorial vertices: a square through them.
    const io::Mesh octahedron = octahedronMesh({1.0f, -1.0f, 2.0f}, 4.0f);
    expectOutward(octahedron);
    for (const SliceAxis axis : kAxes) {
        SCOPED_TRACE(sliceAxisName(axis));
        const int normal = normalAxisOf(axis);
        const glm::dvec3 centre(1.0, -1.0, 2.0);
        const SliceFrame equator = sliceFrame(grid, axis, centre[normal]);
        const std::vector<Segment2> segments =
            meshCrossSection(octahedron, glm::dmat4(1.0), equator);
        EXPECT_EQ(segments.size(), 4u);
        const double perimeterPixels = 4.0 * std::sqrt(2.0) * 4.0 / equator.pixelMm;
        EXPECT_NEAR(totalLength(segments), perimeterPixels, 1e-6 * perimeterPixels);
        expectClosedChain(segments);
        // Through the top apex alone: a point, no segment.
        const SliceFrame apex = sliceFrame(grid, axis, centre[normal] + 4.0);
        EXPECT_TRUE(meshCrossSection(octahedron, glm::dmat4(1.0), apex).empty());
        // Just below it: a small closed square.
        const SliceFrame nearApex = sliceFrame(grid, axis, centre[normal] + 3.0);
        const std::vector<Segment2> small = meshCrossSection(octahedron, glm::dmat4(1.0), nearApex);
        EXPECT_EQ(small.size(), 4u);
        EXPECT_NEAR(totalLength(small), 4.0 * std::sqrt(2.0) / equator.pixelMm, 1e-6);
        expectClosedChain(small);
    }
}

// Overlays ---------------------------------------------------------------------------------------

namespace {

/// An anatomy of one value on a 1 mm grid whose voxel centres lie on whole millimetres, over both
/// of the z-map's blobs: slice pixels land on the MNI 2 mm grid's voxel centres at even mm.
io::Volume anatomyOverTheBlobs()
{
    io::Grid grid;
    grid.dims = {121, 121, 61};
    grid.worldFromVoxel = glm::translate(glm::dmat4(1.0), glm::dvec3(-60.0, -60.0, 0.0));
    return volumeOn(grid, 1000);
}

render::Overlay zMapOverlay(float low, float high, float opacity)
{
    render::Overlay overlay;
    overlay.volume = std::make_shared<const render::OverlayVolume>(test::zMapOverlayVolume());
    overlay.low = low;
    overlay.high = high;
    overlay.opacity = opacity;
    return overlay;
}

/// `below` with `colour` (0..1) over it at `alpha`, as the slices blend, worked out apart.
glm::ivec3 blended(glm::u8vec4 below, glm::vec3 colour, float alpha)
{
    return glm::ivec3(
        glm::round(glm::vec3(glm::u8vec3(below)) * (1.0f - alpha) + colour * 255.0f * alpha));
}

void expectNear(glm::u8vec4 actual, glm::ivec3 expected, const std::string& where)
{
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(int(actual[c]), expected[c], 1) << where << " c" << c;
}

} // namespace

TEST(SliceViewTest, EachBlobsCentreShowsItsMapsColourAtItsValueInEveryView)
{
    const io::Volume anatomy = anatomyOverTheBlobs();
    const render::Window window{0.0, 2000.0};
    render::OverlaySet overlays;
    overlays.overlays.push_back(zMapOverlay(2.0f, 8.0f, 0.6f));
    const render::Overlay& overlay = overlays.overlays[0];
    for (const test::ZMapBlob& blob : {test::kPositiveBlob, test::kNegativeBlob}) {
        // The value there from the map's formula, not from its voxels; the map that shows it.
        const float value = float(test::zMapValueAt(blob.centreMm));
        ASSERT_GT(std::abs(value), 5.9f);
        const float t = (std::abs(value) - overlay.low) / (overlay.high - overlay.low);
        const render::ColourMap& map = value < 0.0f ? overlay.negative : overlay.positive;
        for (const SliceAxis axis : kAxes) {
            const SliceFrame frame =
                sliceFrame(anatomy.grid, axis, blob.centreMm[normalAxisOf(axis)]);
            const glm::dvec2 pixel = pixelOfWorld(frame, blob.centreMm);
            ASSERT_EQ(pixel, glm::round(pixel)) << "the centre lies on a pixel centre";
            const SliceImage plain = renderSlice(anatomy, frame, window, nullptr);
            const SliceImage shown = renderSlice(anatomy, frame, window, nullptr, &overlays);
            const glm::u8vec4 below = pixelAt(plain, int(pixel.x), int(pixel.y));
            EXPECT_EQ(int(below.r), 128);
            const std::string where =
                std::string(sliceAxisName(axis)) + " blob " + std::to_string(blob.peak);
            expectNear(pixelAt(shown, int(pixel.x), int(pixel.y)),
                       blended(below, map.at(t), overlay.opacity), where);
            // The other map's colour would be far off: the sign picks the map.
            const render::ColourMap& other = value < 0.0f ? overlay.positive : overlay.negative;
            const glm::ivec3 wrong = blended(below, other.at(t), overlay.opacity);
            const glm::ivec3 got(glm::u8vec3(pixelAt(shown, int(pixel.x), int(pixel.y))));
            EXPECT_GT(glm::compMax(glm::abs(got - wrong)), 30) << where;
        }
    }
}

TEST(SliceViewTest, BelowTheThresholdAndOutsideTheMaskTheAnatomyShowsAsItIs)
{
    const io::Volume anatomy = anatomyOverTheBlobs();
    const render::Window window{0.0, 2000.0};
    // Low 0: every voxel with a value is coloured, so a pixel left grey has none (NaN).
    render::OverlaySet all;
    all.overlays.push_back(zMapOverlay(0.0f, 6.0f, 0.5f));
    render::OverlaySet thresholded;
    thresholded.overlays.push_back(zMapOverlay(2.0f, 6.0f, 0.5f));
    const SliceFrame frame = sliceFrame(anatomy.grid, SliceAxis::Axial, 50.0);
    const SliceImage plain = renderSlice(anatomy, frame, window, nullptr);
    const SliceImage everyValue = renderSlice(anatomy, frame, window, nullptr, &all);
    const SliceImage aboveTwo = renderSlice(anatomy, frame, window, nullptr, &thresholded);
    int masked = 0, belowThreshold = 0;
    for (int v = 0; v < frame.size.y; ++v)
        for (int u = 0; u < frame.size.x; ++u) {
            const glm::dvec3 world = worldOfPixel(frame, {u, v});
            const double value = test::zMapValueAt(world);
            const std::string where = "pixel " + std::to_string(u) + "," + std::to_string(v);
            // Half a voxel (1 mm) from the mask's edge either way the sample mixes in NaN
            // neighbours: only pixels clear of it are judged.
            const glm::dvec3 d =
                (world - glm::dvec3(0.0, -18.0, 8.0)) / glm::dvec3(70.0, 95.0, 80.0);
            const double inside = std::sqrt(glm::dot(d, d));
            if (inside > 1.05) {
                ++masked;
                EXPECT_EQ(pixelAt(everyValue, u, v), pixelAt(plain, u, v)) << where;
            } else if (inside < 0.95 && std::abs(value) < 1.5) {
                ++belowThreshold;
                EXPECT_EQ(pixelAt(aboveTwo, u, v), pixelAt(plain, u, v)) << where;
                EXPECT_NE(pixelAt(everyValue, u, v), pixelAt(plain, u, v)) << where;
            }
        }
    EXPECT_GT(masked, 500);
    EXPECT_GT(belowThreshold, 500);
}

TEST(SliceViewTest, ALaterOverlayLiesOverAnEarlierOne)
{
    const io::Volume anatomy = anatomyOverTheBlobs();
    const render::Window window{0.0, 2000.0};
    render::OverlaySet overlays;
    overlays.overlays.push_back(zMapOverlay(2.0f, 8.0f, 0.5f));
    overlays.overlays.push_back(zMapOverlay(2.0f, 8.0f, 1.0f));
    overlays.overlays[1].positive = render::builtinColourMap(render::ColourMapName::Viridis);
    const glm::dvec3 centre = test::kPositiveBlob.centreMm;
    const SliceFrame frame = sliceFrame(anatomy.grid, SliceAxis::Coronal, centre.y);
    const glm::dvec2 pixel = pixelOfWorld(frame, centre);
    const SliceImage shown = renderSlice(anatomy, frame, window, nullptr, &overlays);
    const float t = (float(test::zMapValueAt(centre)) - 2.0f) / 6.0f;
    // Opaque, the second hides the first and the anatomy.
    expectNear(pixelAt(shown, int(pixel.x), int(pixel.y)),
               glm::ivec3(glm::round(overlays.overlays[1].positive.at(t) * 255.0f)), "second");
    // Swapped, the half-transparent one lies over the opaque one.
    std::swap(overlays.overlays[0], overlays.overlays[1]);
    const SliceImage swapped = renderSlice(anatomy, frame, window, nullptr, &overlays);
    const glm::u8vec4 opaque(glm::u8vec3(glm::round(overlays.overlays[0].positive.at(t) * 255.0f)),
                             255);
    expectNear(pixelAt(swapped, int(pixel.x), int(pixel.y)),
               blended(opaque, overlays.overlays[1].positive.at(t), 0.5f), "swapped");
}

TEST(SliceViewTest, AnOverlaysValueAtAWorldPointIsItsSampleThroughItsOwnGrid)
{
    const render::OverlayVolume volume = test::zMapOverlayVolume();
    const render::OverlaySample atBlob = overlayValueAt(volume, test::kNegativeBlob.centreMm);
    ASSERT_TRUE(atBlob.valid);
    EXPECT_NEAR(atBlob.value, test::zMapValueAt(test::kNegativeBlob.centreMm), 1e-4);
    EXPECT_FALSE(overlayValueAt(volume, {0.0, 90.0, 80.0}).valid) << "outside the mask";
    EXPECT_FALSE(overlayValueAt(volume, {500.0, 0.0, 0.0}).valid) << "outside the grid";
}

TEST(SliceViewTest, TheReadoutOfASceneGivesEachOverlaysValueWithItsName)
{
    scene::Scene scene;
    scene.volume = std::make_shared<const io::Volume>(anatomyOverTheBlobs());
    scene.overlays.overlays = {zMapOverlay(2.3f, 6.0f, 0.5f)};
    scene.spec.overlays.resize(1);
    scene.spec.overlays[0].file = "/data/zstat1.nii.gz";
    const glm::dvec3 centre = test::kPositiveBlob.centreMm;
    const PointReadout atBlob = readPoint(scene, centre);
    ASSERT_EQ(atBlob.overlays.size(), 1u);
    EXPECT_EQ(atBlob.overlays[0].name, "zstat1.nii.gz");
    ASSERT_TRUE(atBlob.overlays[0].value);
    EXPECT_NEAR(*atBlob.overlays[0].value, test::zMapValueAt(centre), 1e-4);
    const std::string text = readoutText(atBlob);
    EXPECT_NE(text.find("zstat1.nii.gz 6"), std::string::npos) << text;
    // Where the map has no value (NaN outside its mask), the readout names none.
    const PointReadout outside = readPoint(scene, {0.0, 59.0, 59.0});
    ASSERT_TRUE(outside.insideVolume);
    ASSERT_EQ(outside.overlays.size(), 1u);
    EXPECT_FALSE(outside.overlays[0].value);
    EXPECT_EQ(readoutText(outside).find("zstat1"), std::string::npos);
}
