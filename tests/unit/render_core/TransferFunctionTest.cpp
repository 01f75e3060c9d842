#include "volclip/core/Error.h"
#include "volclip/render/TransferFunction.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace volclip::render;

TEST(TransferFunctionTest, EvaluatesPiecewiseLinearAndClampsOutside)
{
    TransferFunction tf;
    tf.points = {{100.0, {0.0, 0.0, 0.0}, 0.0}, {200.0, {1.0, 0.5, 0.0}, 0.8}};
    EXPECT_DOUBLE_EQ(tf.evaluate(150.0).a, 0.4);
    EXPECT_DOUBLE_EQ(tf.evaluate(150.0).g, 0.25);
    EXPECT_DOUBLE_EQ(tf.evaluate(50.0).a, 0.0);
    EXPECT_DOUBLE_EQ(tf.evaluate(1e6).a, 0.8);
}

TEST(TransferFunctionTest, TableLookupReproducesTheFunctionInScannerUnits)
{
    TransferFunction tf;
    tf.points = {{-500.0, {0.0, 0.0, 0.0}, 0.0},
                 {0.0, {1.0, 1.0, 1.0}, 0.2},
                 {1500.0, {0.2, 0.4, 1.0}, 1.0}};
    const TransferTable table = bakeTransferFunction(tf, 1024);
    EXPECT_DOUBLE_EQ(table.domainMin, -500.0);
    EXPECT_DOUBLE_EQ(table.domainMax, 1500.0);
    // Between texel centres linear interpolation is exact for a piecewise-linear function
    // except within one texel of a kink; the kink at 0 is avoided.
    for (double value : {-400.0, -250.0, 300.0, 750.0, 1400.0}) {
        const glm::dvec4 expected = tf.evaluate(value);
        const glm::vec4 actual = table.lookup(value);
        EXPECT_NEAR(actual.a, expected.a, 1e-5) << value;
        EXPECT_NEAR(actual.b, expected.b, 1e-5) << value;
    }
    // Both ends of the table are exact, so the clamped ends are the end points.
    EXPECT_EQ(table.lookup(-1e9).a, 0.0f);
    EXPECT_EQ(table.lookup(1e9).a, 1.0f);
    EXPECT_EQ(table.lookup(1500.0).a, 1.0f);
    // The mapping from normalized samples agrees with coordinateOf.
    const glm::dvec2 mapping = table.coordinateMapping(2.0, -700.0);
    const double t = 0.01;
    EXPECT_NEAR(mapping.x * t + mapping.y, table.coordinateOf(-700.0 + 2.0 * 65535.0 * t), 1e-12);
}

TEST(TransferFunctionTest, OpacityCorrectionComposesToTheSameOpacityPerVoxel)
{
    TransferFunction tf;
    tf.points = {{0.0, {1.0, 1.0, 1.0}, 0.3}, {1.0, {1.0, 1.0, 1.0}, 0.3}};
    const TransferTable half = correctedForStep(bakeTransferFunction(tf, 16), 0.5f);
    // Two half-voxel steps must be as opaque as one voxel-long step.
    const float alpha = half.rgba[3].a;
    EXPECT_NEAR(1.0f - (1.0f - alpha) * (1.0f - alpha), 0.3f, 1e-6);
    EXPECT_NEAR(alpha, 1.0 - std::sqrt(0.7), 1e-6);
}

TEST(TransferFunctionTest, MaxOpacityOverARangeIsConservative)
{
    TransferFunction tf;
    tf.points = {{0.0, {1.0, 1.0, 1.0}, 0.0},
                 {50.0, {1.0, 1.0, 1.0}, 0.0},
                 {51.0, {1.0, 1.0, 1.0}, 0.5},
                 {100.0, {1.0, 1.0, 1.0}, 0.5}};
    const TransferTable table = bakeTransferFunction(tf, 100);
    EXPECT_EQ(maxOpacityOver(table, 0.0, 40.0), 0.0f);
    EXPECT_GT(maxOpacityOver(table, 0.0, 50.9), 0.0f);
    // Every value in a range called transparent must look up as transparent.
    for (double v = 0.0; v <= 49.0; v += 0.01) ASSERT_EQ(table.lookup(v).a, 0.0f) << v;
}

TEST(TransferFunctionTest, PresetsAreLaidOverTheWindowAndUnknownNamesListTheKnownOnes)
{
    for (const auto& name : transferFunctionPresetNames()) {
        const TransferFunction tf = transferFunctionPreset(name, {100.0, 300.0});
        EXPECT_DOUBLE_EQ(tf.minValue(), 100.0) << name;
        EXPECT_DOUBLE_EQ(tf.maxValue(), 300.0) << name;
    }
    EXPECT_EQ(transferFunctionPreset("mip", {0, 1}).mode, RenderMode::MaximumIntensity);
    EXPECT_EQ(transferFunctionPreset("mr-default", {0, 1}).mode, RenderMode::Composite);
    try {
        transferFunctionPreset("ct-lung", {0, 1});
        FAIL() << "expected an error";
    } catch (const volclip::Error& e) {
        EXPECT_NE(std::string(e.what()).find("mr-brain"), std::string::npos) << e.what();
    }
}
