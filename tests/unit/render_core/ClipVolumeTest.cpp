#include "volclip/render/ClipObject.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>

using namespace volclip;
using namespace volclip::render;

namespace {

/// Different sizes on every axis, so a swapped axis or a divisor taken from the wrong axis shows.
constexpr glm::ivec3 kDims{10, 7, 5};

ClipVolume emptyVolume(glm::ivec3 dims = kDims)
{
    ClipVolume volume;
    volume.grid.dims = dims;
    volume.values.assign(volume.grid.voxelCount(), 0);
    volume.distance = false;
    return volume;
}

void fillBlock(ClipVolume& volume, glm::ivec3 first, glm::ivec3 last, std::uint8_t value)
{
    for (int z = first.z; z <= last.z; ++z)
        for (int y = first.y; y <= last.y; ++y)
            for (int x = first.x; x <= last.x; ++x)
                volume.values[volume.grid.index(x, y, z)] = value;
}

void set(ClipVolume& volume, int x, int y, int z, std::uint8_t value)
{
    volume.values[volume.grid.index(x, y, z)] = value;
}

glm::vec3 box(const ClipVolume& volume, bool high)
{
    glm::vec3 low(-7.0f), up(-7.0f);
    clipVolumeInsideBox(volume, low, up);
    return high ? up : low;
}

/// Expect the inside box to be exactly [low, high] (texture coordinates).
void expectBox(const ClipVolume& volume, const glm::vec3& low, const glm::vec3& high)
{
    const glm::vec3 actualLow = box(volume, false);
    const glm::vec3 actualHigh = box(volume, true);
    for (int axis = 0; axis < 3; ++axis) {
        EXPECT_FLOAT_EQ(actualLow[axis], low[axis]) << "low, axis " << axis;
        EXPECT_FLOAT_EQ(actualHigh[axis], high[axis]) << "high, axis " << axis;
    }
}

/// The texture coordinate of the centre of texel i of n: GL puts texel centres at (i + 0.5) / n.
float centre(int i, int n)
{
    return (float(i) + 0.5f) / float(n);
}

glm::vec3 centreOf(int x, int y, int z)
{
    return {centre(x, kDims.x), centre(y, kDims.y), centre(z, kDims.z)};
}

/// GL_LINEAR with a zero border written as a sum of tent filters: every texel of the grid weighted
/// by max(0, 1 - |u - centre|) per axis, with u = coordinate * n in texel units. Nothing outside
/// the grid is summed, which is the zero border. It shares no code with the renderer's lookup.
double tentOracle(const ClipVolume& volume, const glm::dvec3& coordinate)
{
    const glm::ivec3 n = volume.grid.dims;
    const glm::dvec3 u = coordinate * glm::dvec3(n);
    double sum = 0.0;
    for (int z = 0; z < n.z; ++z) {
        const double wz = std::max(0.0, 1.0 - std::abs(u.z - (z + 0.5)));
        if (wz == 0.0) continue;
        for (int y = 0; y < n.y; ++y) {
            const double wy = std::max(0.0, 1.0 - std::abs(u.y - (y + 0.5)));
            if (wy == 0.0) continue;
            for (int x = 0; x < n.x; ++x) {
                const double wx = std::max(0.0, 1.0 - std::abs(u.x - (x + 0.5)));
                sum += wx * wy * wz * volume.values[volume.grid.index(x, y, z)];
            }
        }
    }
    return sum / 255.0;
}

} // namespace

TEST(ClipVolumeTest, InsideBoxIsTheInsideVoxelsGrownByOne)
{
    ClipVolume volume = emptyVolume();
    // Inside voxels x 3..5, y 2..4, z 1..2, with values at and above the threshold 128.
    fillBlock(volume, {3, 2, 1}, {5, 4, 2}, 200);
    set(volume, 3, 2, 1, 128);
    set(volume, 5, 4, 2, 255);
    // Voxels at 127 are outside (below 0.5) wherever they are: they must not widen the box.
    set(volume, 0, 0, 0, 127);
    set(volume, 9, 6, 4, 127);
    set(volume, 8, 1, 3, 100);
    // Voxel i covers texture coordinates [i / n, (i + 1) / n]; grown by one voxel the box of
    // voxels lo..hi is [(lo - 1) / n, (hi + 2) / n]: x [2/10, 7/10], y [1/7, 6/7], z [0, 4/5].
    expectBox(volume, {0.2f, 1.0f / 7.0f, 0.0f}, {0.7f, 6.0f / 7.0f, 0.8f});
}

TEST(ClipVolumeTest, InsideBoxOfOneVoxelIsThreeVoxelsWide)
{
    ClipVolume volume = emptyVolume();
    set(volume, 4, 3, 2, 128); // the threshold itself is inside
    expectBox(volume, {0.3f, 2.0f / 7.0f, 0.2f}, {0.6f, 5.0f / 7.0f, 0.8f});
}

TEST(ClipVolumeTest, InsideBoxIsEmptyWhenNoVoxelReachesTheThreshold)
{
    ClipVolume volume = emptyVolume();
    EXPECT_TRUE(glm::all(glm::greaterThan(box(volume, false), box(volume, true))));
    // Everything just below 0.5: still no inside voxel.
    volume.values.assign(volume.values.size(), 127);
    const glm::vec3 low = box(volume, false);
    const glm::vec3 high = box(volume, true);
    EXPECT_GT(low.x, high.x);
    EXPECT_GT(low.y, high.y);
    EXPECT_GT(low.z, high.z);
}

TEST(ClipVolumeTest, InsideBoxOfTheWholeGridReachesOneVoxelBeyondEveryFace)
{
    ClipVolume volume = emptyVolume();
    volume.values.assign(volume.values.size(), 255);
    // Voxels 0..n-1 grown by one: [-1/n, (n + 1)/n] on each axis. Beyond [0, 1] is harmless
    // (the zero border is outside) but is what the header promises.
    expectBox(volume, {-0.1f, -1.0f / 7.0f, -0.2f}, {1.1f, 8.0f / 7.0f, 1.2f});
}

TEST(ClipVolumeTest, InsideBoxOfABlockTouchingTheBorderGrowsPastIt)
{
    ClipVolume volume = emptyVolume();
    // x 0..2 (low face), y 4..6 (high face), z 0..4 (both faces).
    fillBlock(volume, {0, 4, 0}, {2, 6, 4}, 255);
    expectBox(volume, {-0.1f, 3.0f / 7.0f, -0.2f}, {0.4f, 8.0f / 7.0f, 1.2f});
}

TEST(ClipVolumeTest, OutsideTheInsideBoxEveryLookupIsOutside)
{
    // What the box is for: GPU and reference skip lookups outside it, so no trilinear or nearest
    // value there may reach 0.5. Checked against the tent-filter oracle on a dense lattice.
    ClipVolume volume = emptyVolume();
    fillBlock(volume, {2, 1, 1}, {6, 4, 3}, 255);
    set(volume, 8, 5, 0, 127);
    const glm::vec3 low = box(volume, false);
    const glm::vec3 high = box(volume, true);
    int outsideSamples = 0;
    for (int k = -8; k <= 48; ++k)
        for (int j = -8; j <= 64; ++j)
            for (int i = -8; i <= 88; ++i) {
                const glm::vec3 c{i / 80.0f, j / 56.0f, k / 40.0f};
                if (glm::all(glm::greaterThanEqual(c, low)) &&
                    glm::all(glm::lessThanEqual(c, high)))
                    continue;
                ++outsideSamples;
                ASSERT_LT(tentOracle(volume, glm::dvec3(c)), 0.5) << i << " " << j << " " << k;
            }
    EXPECT_GT(outsideSamples, 1000);
}

TEST(ClipVolumeTest, LookupsAtTexelCentresReturnTheTexel)
{
    ClipVolume volume = emptyVolume();
    // Every voxel its own value, so a lookup of the wrong texel shows.
    for (int z = 0; z < kDims.z; ++z)
        for (int y = 0; y < kDims.y; ++y)
            for (int x = 0; x < kDims.x; ++x)
                set(volume, x, y, z, std::uint8_t((x * 7 + y * 31 + z * 67) % 256));
    for (int z = 0; z < kDims.z; ++z)
        for (int y = 0; y < kDims.y; ++y)
            for (int x = 0; x < kDims.x; ++x) {
                const float expected = volume.values[volume.grid.index(x, y, z)] / 255.0f;
                const glm::vec3 c = centreOf(x, y, z);
                ASSERT_FLOAT_EQ(clipVolumeAt(volume, c, true), expected)
                    << x << " " << y << " " << z;
                // Trilinear at a centre: the weight of the neighbours is float rounding only.
                ASSERT_NEAR(clipVolumeAt(volume, c, false), expected, 1e-5f)
                    << x << " " << y << " " << z;
            }
}

TEST(ClipVolumeTest, NearestTakesTheTexelWhoseCellHoldsTheCoordinate)
{
    ClipVolume volume = emptyVolume();
    set(volume, 4, 3, 2, 200);
    set(volume, 5, 3, 2, 60);
    // Texel 4 of 10 covers x in [0.4, 0.5): near both ends of its cell it is still texel 4,
    // though a trilinear lookup there mixes in its neighbours.
    const float y = centre(3, 7), z = centre(2, 5);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.401f, y, z}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.499f, y, z}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.501f, y, z}, true), 60.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.399f, y, z}, true), 0.0f);
    // The same along y (texel 3 of 7 covers [3/7, 4/7)) and z (texel 2 of 5 covers [0.4, 0.6)).
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, 3.05f / 7.0f, z}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, 3.95f / 7.0f, z}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, 4.05f / 7.0f, z}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, y, 0.41f}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, y, 0.59f}, true), 200.0f / 255.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.45f, y, 0.39f}, true), 0.0f);
}

TEST(ClipVolumeTest, LinearBetweenTexelCentresIsTrilinear)
{
    ClipVolume volume = emptyVolume();
    // The eight texels around the point, x 2..3, y 3..4, z 1..2, in x, then y, then z order.
    set(volume, 2, 3, 1, 10);
    set(volume, 3, 3, 1, 20);
    set(volume, 2, 4, 1, 30);
    set(volume, 3, 4, 1, 40);
    set(volume, 2, 3, 2, 50);
    set(volume, 3, 3, 2, 60);
    set(volume, 2, 4, 2, 70);
    set(volume, 3, 4, 2, 80);
    // A texel further out that a lookup with the wrong base texel would pick up.
    set(volume, 4, 4, 2, 250);
    // A quarter of the way from texel 2 to 3 in x, half from 3 to 4 in y, three quarters from 1
    // to 2 in z. Along x: 12.5, 32.5, 52.5, 72.5; along y: 22.5, 62.5; along z: 52.5.
    const glm::vec3 c{(2.5f + 0.25f) / 10.0f, (3.5f + 0.5f) / 7.0f, (1.5f + 0.75f) / 5.0f};
    EXPECT_NEAR(clipVolumeAt(volume, c, false), 52.5f / 255.0f, 1e-5f);
    // Nearest there is the texel of the cell: x 2.75 -> 2, y 4.0 -> 4, z 2.25 -> 2.
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, c, true), 70.0f / 255.0f);
    // Along one axis only, between texel 3 and 4 of row (y 4, z 2): 80 * 0.4 + 250 * 0.6.
    const glm::vec3 d{(3.5f + 0.6f) / 10.0f, centre(4, 7), centre(2, 5)};
    EXPECT_NEAR(clipVolumeAt(volume, d, false), (80.0f * 0.4f + 250.0f * 0.6f) / 255.0f, 1e-5f);
}

TEST(ClipVolumeTest, OutsideTheGridTheBorderIsZero)
{
    ClipVolume volume = emptyVolume();
    volume.values.assign(volume.values.size(), 255);
    const float y = centre(3, 7), z = centre(2, 5);
    // Nearest: the border beyond every face, where clamp-to-edge would give the edge texel (1).
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {-0.01f, y, z}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {1.01f, y, z}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.5f, -0.01f, z}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.5f, 1.01f, z}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.5f, y, -0.01f}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.5f, y, 1.01f}, true), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.01f, y, z}, true), 1.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {0.99f, y, z}, true), 1.0f);
    // Linear: on a face, half edge texel and half border; a quarter texel beyond the last
    // centre 3/4 of it; at the border texel's centre nothing of the grid.
    EXPECT_NEAR(clipVolumeAt(volume, {0.0f, y, z}, false), 0.5f, 1e-5f);
    EXPECT_NEAR(clipVolumeAt(volume, {1.0f, y, z}, false), 0.5f, 1e-5f);
    EXPECT_NEAR(clipVolumeAt(volume, {0.975f, y, z}, false), 0.75f, 1e-5f);
    EXPECT_NEAR(clipVolumeAt(volume, {0.5f, 1.0f + 0.25f / 7.0f, z}, false), 0.25f, 1e-5f);
    EXPECT_NEAR(clipVolumeAt(volume, {0.5f, y, -0.1f}, false), 0.0f, 1e-6f);
    EXPECT_NEAR(clipVolumeAt(volume, {-0.05f, y, z}, false), 0.0f, 1e-6f);
    // At a corner of the grid one texel in eight is inside: 1/8 of 1.
    EXPECT_NEAR(clipVolumeAt(volume, {0.0f, 0.0f, 0.0f}, false), 0.125f, 1e-5f);
    EXPECT_NEAR(clipVolumeAt(volume, {1.0f, 1.0f, 1.0f}, false), 0.125f, 1e-5f);
    // Far outside: zero, not a wrapped texel.
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {-3.0f, 7.5f, 0.5f}, false), 0.0f);
    EXPECT_FLOAT_EQ(clipVolumeAt(volume, {-3.0f, 7.5f, 0.5f}, true), 0.0f);
}

TEST(ClipVolumeTest, LinearMatchesTheTentFilterEverywhere)
{
    ClipVolume volume = emptyVolume();
    for (std::size_t i = 0; i < volume.values.size(); ++i)
        volume.values[i] = std::uint8_t((i * 97 + 13) % 256);
    std::mt19937 random(7);
    std::uniform_real_distribution<float> coordinate(-0.25f, 1.25f);
    for (int sample = 0; sample < 2000; ++sample) {
        const glm::vec3 c{coordinate(random), coordinate(random), coordinate(random)};
        ASSERT_NEAR(clipVolumeAt(volume, c, false), tentOracle(volume, glm::dvec3(c)), 2e-5)
            << c.x << " " << c.y << " " << c.z;
    }
}
