#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace volclip::test {
namespace {

using io::RawImage;
using io::ScalarType;

template <typename T>
RawImage rawOf(ScalarType type, const std::vector<T>& values)
{
    RawImage raw;
    raw.grid.dims = {int(values.size()), 1, 1};
    raw.type = type;
    raw.bytes = bytesOf(values);
    return raw;
}

TEST(VolumeTest, Int16WithNegativeValuesIsExact)
{
    std::vector<std::int16_t> values;
    for (int v = -1024; v <= 3071; v += 3) values.push_back(std::int16_t(v));
    const RawImage raw = rawOf(ScalarType::Int16, values);
    const io::Volume volume = io::volumeFromRaw(raw, "ct");
    EXPECT_EQ(volume.minValue, -1024.0);
    EXPECT_EQ(volume.maxValue, 3071.0);
    EXPECT_EQ(volume.scale, 1.0);
    EXPECT_EQ(volume.sourceType, ScalarType::Int16);
    for (std::size_t i = 0; i < values.size(); ++i)
        ASSERT_EQ(volume.intensity(volume.stored[i]), double(values[i])) << i;
}

TEST(VolumeTest, NegativeSlopeStaysExactWithPositiveScale)
{
    RawImage raw = rawOf(ScalarType::UInt8, std::vector<std::uint8_t>{0, 10, 255});
    raw.slope = -2.0;
    raw.intercept = 5.0;
    const io::Volume volume = io::volumeFromRaw(raw, "neg");
    EXPECT_GT(volume.scale, 0.0);
    EXPECT_EQ(volume.minValue, -505.0);
    EXPECT_EQ(volume.maxValue, 5.0);
    for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(volume.intensity(volume.stored[i]), raw.value(i));
}

TEST(VolumeTest, FloatIsQuantizedWithinHalfAStep)
{
    std::vector<float> values;
    for (int i = 0; i < 5000; ++i) values.push_back(std::sin(float(i) * 0.37f) * 812.5f + 3.25f);
    const RawImage raw = rawOf(ScalarType::Float32, values);
    const io::Volume volume = io::volumeFromRaw(raw, "float");
    EXPECT_NEAR(volume.scale, (volume.maxValue - volume.minValue) / 65535.0, 1e-12);
    for (std::size_t i = 0; i < values.size(); ++i)
        ASSERT_LE(std::abs(volume.intensity(volume.stored[i]) - values[i]),
                  volume.scale * 0.5 + 1e-9);
    EXPECT_NEAR(volume.intensityFromNormalized(1.0), volume.maxValue, 1e-9);
    EXPECT_NEAR(volume.intensityFromNormalized(0.0), volume.minValue, 1e-9);
}

TEST(VolumeTest, WideIntegerRangeIsQuantized)
{
    const std::vector<std::int32_t> values{-1000000, 0, 5, 2000000};
    const io::Volume volume = io::volumeFromRaw(rawOf(ScalarType::Int32, values), "wide");
    EXPECT_NEAR(volume.scale, 3000000.0 / 65535.0, 1e-9);
    for (std::size_t i = 0; i < values.size(); ++i)
        EXPECT_LE(std::abs(volume.intensity(volume.stored[i]) - values[i]),
                  volume.scale * 0.5 + 1e-6);
}

TEST(VolumeTest, ConstantImageHasUnitScale)
{
    const io::Volume volume =
        io::volumeFromRaw(rawOf(ScalarType::Float64, std::vector<double>(10, 42.5)), "flat");
    EXPECT_EQ(volume.scale, 1.0);
    EXPECT_EQ(volume.minValue, 42.5);
    EXPECT_EQ(volume.maxValue, 42.5);
    for (std::uint16_t s : volume.stored) EXPECT_EQ(volume.intensity(s), 42.5);
}

TEST(VolumeTest, NanAndInfAreRefused)
{
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    expectError(
        [&] {
            io::volumeFromRaw(rawOf(ScalarType::Float32, std::vector<float>{1, nan}), "n.nii");
        },
        "n.nii", "NaN");
    expectError(
        [&] {
            io::volumeFromRaw(rawOf(ScalarType::Float32, std::vector<float>{-inf, 1}), "i.nii");
        },
        "i.nii", "Inf");
}

// A huge scl_slope makes max - min overflow to Inf, and quantizing would convert the NaN to
// uint16 (undefined behaviour): refused (a NIfTI fuzzer case).
TEST(VolumeTest, RangeWiderThanADoubleIsRefused)
{
    expectError(
        [&] {
            io::volumeFromRaw(rawOf(ScalarType::Float64, std::vector<double>{-1e308, 0, 1e308}),
                              "wide.nii");
        },
        "wide.nii", "span more than a double can hold");
    RawImage scaled = rawOf(ScalarType::Float32, std::vector<float>{-1e4f, 1e4f, 70.0f});
    scaled.slope = 1e304;
    expectError([&] { io::volumeFromRaw(scaled, "slope.nii"); }, "slope.nii", "span more");
}

// The same NaN from the other end: a range so small that 65535 / range is Inf.
TEST(VolumeTest, RangeTooSmallToDivideByIsConstant)
{
    const io::Volume volume =
        io::volumeFromRaw(rawOf(ScalarType::Float64, std::vector<double>{0, 1e-310, 0}), "tiny");
    EXPECT_EQ(volume.minValue, 0.0);
    EXPECT_EQ(volume.maxValue, 1e-310);
    EXPECT_EQ(volume.scale, 1.0);
    EXPECT_EQ(volume.stored, std::vector<std::uint16_t>(3, 0));
}

TEST(VolumeTest, PercentileFollowsTheHistogram)
{
    std::vector<std::uint8_t> values;
    for (int v = 0; v < 100; ++v)
        for (int n = 0; n < 10; ++n) values.push_back(std::uint8_t(v));
    const io::Volume volume = io::volumeFromRaw(rawOf(ScalarType::UInt8, values), "p");
    EXPECT_EQ(volume.percentile(0.0), 0.0);
    EXPECT_EQ(volume.percentile(0.5), 49.0);
    EXPECT_EQ(volume.percentile(0.995), 99.0);
    EXPECT_EQ(volume.percentile(1.0), 99.0);
}

TEST(LabelMapTest, IntegralFloatsAndScalingAreAccepted)
{
    RawImage raw = rawOf(ScalarType::Float32, std::vector<float>{0, 1, 2, 7, 2});
    const io::LabelMap map = io::labelMapFromRaw(raw, "f");
    EXPECT_EQ(map.labels, (std::vector<std::uint16_t>{0, 1, 2, 7, 2}));
    EXPECT_EQ(map.distinctLabels(), (std::vector<std::uint16_t>{1, 2, 7}));
    raw.slope = 2.0;
    raw.intercept = 1.0;
    EXPECT_EQ(io::labelMapFromRaw(raw, "f").labels, (std::vector<std::uint16_t>{1, 3, 5, 15, 5}));
}

TEST(LabelMapTest, BadLabelValuesNameFileAndValue)
{
    expectError(
        [] {
            io::labelMapFromRaw(rawOf(ScalarType::Float32, std::vector<float>{1, 2.5f}), "a.nii");
        },
        "a.nii", "non-integral label value 2.5");
    expectError(
        [] {
            io::labelMapFromRaw(rawOf(ScalarType::Int16, std::vector<std::int16_t>{1, -3}),
                                "b.nii");
        },
        "b.nii", "negative label value -3");
    expectError(
        [] {
            io::labelMapFromRaw(rawOf(ScalarType::Int32, std::vector<std::int32_t>{70000}),
                                "c.nii");
        },
        "c.nii", "70000");
}

} // namespace
} // namespace volclip::test
