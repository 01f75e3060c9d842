#include "ImageCompare.h"

#include <gtest/gtest.h>

#include <cmath>

namespace volclip::test {
namespace {

/// A dark grey background with a square object of a colour gradient at (x0, y0), `side` wide.
io::Image pictureWithSquare(int x0, int y0, int side, int width = 128, int height = 96)
{
    io::Image image(width, height);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            std::uint8_t* p = image.pixel(x, y);
            const bool inside = x >= x0 && x < x0 + side && y >= y0 && y < y0 + side;
            p[0] = inside ? std::uint8_t(120 + 4 * (x - x0)) : 20;
            p[1] = inside ? std::uint8_t(200 - 3 * (y - y0)) : 20;
            p[2] = inside ? 90 : 30;
            p[3] = 255;
        }
    return image;
}

TEST(ImageCompareTest, IdenticalPicturesHaveNoDifference)
{
    const io::Image a = pictureWithSquare(40, 30, 12);
    const ImageDifference d = compareImages(a, a);
    EXPECT_EQ(d.maxChannelDelta, 0);
    EXPECT_EQ(d.failingFraction, 0.0);
    EXPECT_TRUE(std::isinf(d.psnrDb));
    EXPECT_EQ(d.maskPixels, 144u);
    EXPECT_TRUE(
        imagesWithin(a, a, {.maxChannelDelta = 0, .maxFailingFraction = 0.0, .minPsnrDb = 100.0}));
}

TEST(ImageCompareTest, TheMaskIsTheObjectOfEitherPictureAndNotTheBackground)
{
    // The object one pixel to the right: the mask holds the union of both squares.
    const io::Image expected = pictureWithSquare(40, 30, 12);
    const io::Image shifted = pictureWithSquare(41, 30, 12);
    const ImageDifference d = compareImages(shifted, expected);
    EXPECT_EQ(d.maskPixels, 13u * 12u);
    EXPECT_EQ(d.pixels, 128u * 96u);
    // An object missing from the picture: every object pixel fails.
    io::Image empty = pictureWithSquare(0, 0, 0);
    EXPECT_EQ(compareImages(empty, expected).failingFraction, 1.0);
    EXPECT_EQ(compareImages(empty, expected).maskPixels, 144u);
    // Background pixels off by at most 2 stay out of the mask.
    io::Image noisy = expected;
    noisy.pixel(5, 5)[0] += 2;
    EXPECT_EQ(compareImages(noisy, expected).maskPixels, 144u);
    noisy.pixel(6, 5)[1] += 3;
    EXPECT_EQ(compareImages(noisy, expected).maskPixels, 145u);
}

TEST(ImageCompareTest, AOnePixelShiftOfASmallObjectFailsThoughTheWholeFrameLooksClose)
{
    // What whole-frame PSNR missed: a small object one pixel off is 35 dB over the frame, above
    // the thresholds the tests used, but far below the object's own.
    const io::Image expected = pictureWithSquare(40, 30, 8, 160, 120);
    const io::Image shifted = pictureWithSquare(41, 30, 8, 160, 120);
    const ImageDifference d = compareImages(shifted, expected);
    EXPECT_GT(d.framePsnrDb, 35.0);
    EXPECT_LT(d.psnrDb, d.framePsnrDb - 15.0);
    EXPECT_GT(d.maxChannelDelta, 100);
    EXPECT_NEAR(d.failingFraction, 16.0 / 72.0, 1e-12); // the two edge columns of 8 pixels
    EXPECT_FALSE(imagesWithin(
        shifted, expected, {.maxChannelDelta = 255, .maxFailingFraction = 1.0, .minPsnrDb = 30.0}));
    EXPECT_FALSE(imagesWithin(shifted, expected, {.maxChannelDelta = 8}));
    EXPECT_FALSE(imagesWithin(shifted, expected, {.maxFailingFraction = 0.2}));
    EXPECT_TRUE(
        imagesWithin(shifted, expected,
                     {.maxChannelDelta = 255, .maxFailingFraction = 0.25, .minPsnrDb = 10.0}));
}

TEST(ImageCompareTest, TheFailingFractionCountsPixelsBeyondThePixelTolerance)
{
    io::Image expected = pictureWithSquare(10, 10, 10);
    io::Image actual = expected;
    for (int x = 10; x < 15; ++x) actual.pixel(x, 10)[0] += 9; // 5 pixels off by 9
    actual.pixel(10, 11)[2] += 8;                              // one off by 8: within
    const ImageDifference d = compareImages(actual, expected, 8);
    EXPECT_EQ(d.maxChannelDelta, 9);
    EXPECT_NEAR(d.failingFraction, 5.0 / 100.0, 1e-12);
    EXPECT_NEAR(compareImages(actual, expected, 9).failingFraction, 0.0, 1e-12);
    // PSNR over the mask: 5 * 81 + 64 squared over 100 pixels of 3 channels.
    EXPECT_NEAR(d.psnrDb, 10.0 * std::log10(255.0 * 255.0 / (469.0 / 300.0)), 1e-9);
}

TEST(ImageCompareTest, TwoPicturesOfBackgroundAloneFailUnlessAllowed)
{
    const io::Image empty = pictureWithSquare(0, 0, 0);
    EXPECT_EQ(compareImages(empty, empty).maskPixels, 0u);
    EXPECT_FALSE(imagesWithin(empty, empty, {.maxChannelDelta = 255}));
    EXPECT_TRUE(imagesWithin(empty, empty, {.maxChannelDelta = 0, .allowEmptyMask = true}));
}

TEST(ImageCompareTest, PicturesOfDifferentSizesFail)
{
    const io::Image a = pictureWithSquare(10, 10, 10, 128, 96);
    const io::Image b = pictureWithSquare(10, 10, 10, 96, 128);
    EXPECT_FALSE(imagesWithin(a, b, {.maxChannelDelta = 255}));
    EXPECT_EQ(compareImages(a, b).failingFraction, 1.0);
    EXPECT_EQ(compareImages(a, b).maxChannelDelta, 255);
}

TEST(ImageCompareTest, FlippedAndMirroredPicturesAreTheirOwnInverse)
{
    const io::Image a = pictureWithSquare(3, 70, 9);
    EXPECT_EQ(flippedRows(flippedRows(a)).rgba, a.rgba);
    EXPECT_EQ(mirroredColumns(mirroredColumns(a)).rgba, a.rgba);
    EXPECT_EQ(flippedRows(a).pixel(3, 95 - 70)[0], a.pixel(3, 70)[0]);
    EXPECT_EQ(mirroredColumns(a).pixel(127 - 3, 70)[0], a.pixel(3, 70)[0]);
    EXPECT_FALSE(imagesWithin(flippedRows(a), a, {.maxChannelDelta = 8}));
}

TEST(ImageCompareTest, CoverageOverlapIsIntersectionOverUnion)
{
    const io::Image a = pictureWithSquare(40, 30, 10);
    const io::Image b = pictureWithSquare(45, 30, 10);
    EXPECT_DOUBLE_EQ(coverageOverlap(a, a), 1.0);
    EXPECT_NEAR(coverageOverlap(a, b), 50.0 / 150.0, 1e-12);
    EXPECT_DOUBLE_EQ(coverageOverlap(a, pictureWithSquare(80, 30, 10)), 0.0);
}

} // namespace
} // namespace volclip::test
