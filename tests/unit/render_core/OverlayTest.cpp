#include "volclip/render/Overlay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace volclip::render {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// A 2 x 1 x 1 overlay on a unit grid.
OverlayVolume pair(float left, float right)
{
    OverlayVolume volume;
    volume.grid.dims = {2, 1, 1};
    volume.values = {left, right};
    summarize(volume);
    return volume;
}

void expectColour(const glm::vec3& actual, const glm::vec3& expected, const char* what)
{
    EXPECT_NEAR(actual.r, expected.r, 1e-5f) << what;
    EXPECT_NEAR(actual.g, expected.g, 1e-5f) << what;
    EXPECT_NEAR(actual.b, expected.b, 1e-5f) << what;
}

} // namespace

TEST(OverlayTest, EveryNamedMapRunsFromItsFirstColourToItsLast)
{
    for (const auto& entry : NameTable<ColourMapName>::entries) {
        const ColourMap map = builtinColourMap(entry.value);
        expectColour(map.at(0.0f), map.colours.front(), entry.name);
        expectColour(map.at(1.0f), map.colours.back(), entry.name);
        EXPECT_NE(map.colours.front(), map.colours.back()) << entry.name;
    }
    const ColourMap hot = builtinColourMap(ColourMapName::Hot);
    expectColour(hot.at(1.0f), {1, 1, 1}, "hot ends white");
    EXPECT_GT(hot.at(0.0f).r, 0.0f); // a value at the threshold is not black
    expectColour(builtinColourMap(ColourMapName::Grey).at(0.5f), glm::vec3(0.5f), "grey");
}

TEST(OverlayTest, AMapIsLinearBetweenItsEntriesAsGlLinearReadsThem)
{
    const ColourMap map = colourMapFromPoints({{-2.0, {0, 0, 0}}, {2.0, {1, 0.5f, 0}}});
    // Entry i at -2 + 4 i / 255.
    expectColour(map.colours[51], glm::vec3(0.2f, 0.1f, 0.0f), "entry 51");
    expectColour(map.at(51.0f / 255.0f), map.colours[51], "at an entry");
    expectColour(map.at(51.5f / 255.0f), 0.5f * (map.colours[51] + map.colours[52]), "between");
    expectColour(map.at(-1.0f), map.colours.front(), "clamped below");
    expectColour(map.at(3.0f), map.colours.back(), "clamped above");
}

TEST(OverlayTest, BelowTheThresholdIsTransparentAndAboveItTheMapSaturates)
{
    Overlay overlay;
    overlay.low = 2.0f;
    overlay.high = 6.0f;
    overlay.opacity = 0.7f;
    EXPECT_LT(overlayMapCoordinate(overlay, 1.99f), 0.0f);
    EXPECT_LT(overlayMapCoordinate(overlay, kNaN), 0.0f);
    EXPECT_FLOAT_EQ(overlayMapCoordinate(overlay, 2.0f), 0.0f);
    EXPECT_FLOAT_EQ(overlayMapCoordinate(overlay, 4.0f), 0.5f);
    EXPECT_FLOAT_EQ(overlayMapCoordinate(overlay, 9.0f), 1.0f);
    EXPECT_FLOAT_EQ(overlayMapCoordinate(overlay, -4.0f), 0.5f); // by |value|
    EXPECT_EQ(overlayColour(overlay, 1.0f), glm::vec4(0.0f));
    // Negative values take the negative map.
    const glm::vec4 positive = overlayColour(overlay, 4.0f);
    const glm::vec4 negative = overlayColour(overlay, -4.0f);
    expectColour(glm::vec3(positive), overlay.positive.at(0.5f), "positive");
    expectColour(glm::vec3(negative), overlay.negative.at(0.5f), "negative");
    EXPECT_FLOAT_EQ(negative.a, 0.7f);
    // One threshold: everything at or above it takes the map's last colour.
    overlay.high = overlay.low;
    EXPECT_FLOAT_EQ(overlayMapCoordinate(overlay, 2.0f), 1.0f);
}

TEST(OverlayTest, ASampleIsTheMeanOfTheNeighboursWithAValue)
{
    const OverlayVolume both = pair(2.0f, 4.0f);
    EXPECT_FLOAT_EQ(overlaySampleAt(both, {0.25f, 0, 0}).value, 2.5f);
    EXPECT_TRUE(overlaySampleAt(both, {0.25f, 0, 0}).valid);
    // NaN is no value: a sample next to it takes its neighbour's alone, not a blend with 0.
    const OverlayVolume oneNaN = pair(2.0f, kNaN);
    const OverlaySample nearValue = overlaySampleAt(oneNaN, {0.4f, 0, 0});
    EXPECT_TRUE(nearValue.valid);
    EXPECT_FLOAT_EQ(nearValue.value, 2.0f);
    // Past halfway to the NaN voxel, the voxels with a value hold less than half the weight.
    EXPECT_FALSE(overlaySampleAt(oneNaN, {0.6f, 0, 0}).valid);
    EXPECT_FALSE(overlaySampleAt(pair(kNaN, kNaN), {0.5f, 0, 0}).valid);
    // Outside the grid there are no values: up to half a voxel past the edge voxels it shows.
    EXPECT_TRUE(overlaySampleAt(both, {-0.4f, 0, 0}).valid);
    EXPECT_FALSE(overlaySampleAt(both, {-0.6f, 0, 0}).valid);
    EXPECT_FALSE(overlaySampleAt(both, {0.0f, 0.6f, 0}).valid);
    EXPECT_FLOAT_EQ(oneNaN.maxAbs, 2.0f);
    EXPECT_FALSE(oneNaN.hasNegative);
    EXPECT_TRUE(pair(-1.0f, 0.5f).hasNegative);
}

TEST(OverlayTest, WithinOneSampleTheOverlayGoesOverTheAnatomy)
{
    const glm::vec4 anatomy(0.0f, 0.0f, 1.0f, 0.5f);
    EXPECT_EQ(sampleOver(glm::vec4(1.0f, 0.0f, 0.0f, 1.0f), anatomy), glm::vec4(1, 0, 0, 1));
    EXPECT_EQ(sampleOver(glm::vec4(0.0f), anatomy), anatomy);
    const glm::vec4 half = sampleOver(glm::vec4(1.0f, 0.0f, 0.0f, 0.5f), anatomy);
    EXPECT_FLOAT_EQ(half.a, 0.75f);
    // Premultiplied: red 0.5, blue 0.25, over alpha 0.75.
    EXPECT_FLOAT_EQ(half.r, 0.5f / 0.75f);
    EXPECT_FLOAT_EQ(half.b, 0.25f / 0.75f);
    EXPECT_FLOAT_EQ(overlayStepAlpha(0.5f, 2.0f), 0.75f);
    EXPECT_FLOAT_EQ(overlayStepAlpha(1.0f, 0.5f), 1.0f);
}

} // namespace volclip::render
