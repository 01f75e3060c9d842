#pragma once

#include "volclip/io/Image.h"

#include <gtest/gtest.h>

#include <optional>
#include <string>

namespace volclip::test {

/// How far a picture may be from the one it is compared with. Deltas are per RGB channel on
/// 0..255. Every bound is checked; a call site sets those near what it measures, with a
/// comment giving the measured values.
struct ImageTolerance {
    /// The largest channel difference allowed anywhere in the picture.
    int maxChannelDelta = 255;
    /// The largest fraction of the object's pixels (the mask, below) whose largest channel
    /// difference exceeds `pixelDelta`.
    double maxFailingFraction = 1.0;
    /// The least PSNR over the object's pixels, background excluded, in dB.
    double minPsnrDb = 0.0;
    int pixelDelta = 8;
    /// The background colour that the mask leaves out; default: the expected picture's top-left
    /// pixel.
    std::optional<glm::ivec3> background;
    /// Whether two pictures of background alone pass; by default they fail, since a comparison
    /// of two empty pictures says nothing of what should be drawn.
    bool allowEmptyMask = false;
};

/// How two pictures differ. The mask (the object) is every pixel where either picture differs
/// from the background by more than 2 in some channel, so that an object missing from one
/// picture still counts, and an empty background cannot raise the PSNR.
struct ImageDifference {
    int maxChannelDelta = 0;
    /// Fraction of the mask's pixels whose largest channel delta exceeds the pixel tolerance.
    double failingFraction = 0.0;
    /// Peak signal-to-noise ratio over RGB inside the mask, dB (infinity when identical there).
    double psnrDb = 0.0;
    /// The same over the whole frame, background included.
    double framePsnrDb = 0.0;
    /// Pixels in the mask, and in the frame.
    std::size_t maskPixels = 0;
    std::size_t pixels = 0;
};

ImageDifference compareImages(const io::Image& actual, const io::Image& expected,
                              int pixelTolerance = 8,
                              std::optional<glm::ivec3> background = std::nullopt);

/// Whether `actual` is within `tolerance` of `expected`; the message gives every measure. No
/// side effects, so that mutation tests can require a check to fail.
::testing::AssertionResult imagesWithin(const io::Image& actual, const io::Image& expected,
                                        const ImageTolerance& tolerance);

/// imagesWithin, which also prints the measures (`[ image    ] name: ...`) and, when the check
/// fails, writes the three pictures and names their folder in the message.
::testing::AssertionResult imagesClose(const std::string& name, const io::Image& actual,
                                       const io::Image& expected, const ImageTolerance& tolerance);

/// Write actual, expected and an amplified difference as PNGs under the test output folder,
/// named after `name`; returns the folder (for the failure message).
std::string writeComparison(const std::string& name, const io::Image& actual,
                            const io::Image& expected);

/// Mean of the RGB channels over all pixels, 0..255.
double meanBrightness(const io::Image& image);
/// Fraction of pixels that differ from the top-left pixel (the background) by more than
/// `tolerance` in some channel.
double coverage(const io::Image& image, int tolerance = 8);

/// Intersection over union of two pictures' coverage (pixels off their top-left pixel by more
/// than `tolerance`): 1 when the same pixels are covered, 0 when none are shared.
double coverageOverlap(const io::Image& a, const io::Image& b, int tolerance = 8);

/// The picture upside down, or mirrored left to right: seeded defects for mutation tests.
io::Image flippedRows(const io::Image& image);
io::Image mirroredColumns(const io::Image& image);

} // namespace volclip::test

/// Expect `actual` to be within an ImageTolerance of `expected` (imagesClose). The tolerance is
/// the last argument: a named one, or `{.maxChannelDelta = ..., ...}`.
#define VOLCLIP_EXPECT_IMAGES_CLOSE(name, actual, expected, ...)                                   \
    EXPECT_TRUE(::volclip::test::imagesClose((name), (actual), (expected),                         \
                                             ::volclip::test::ImageTolerance(__VA_ARGS__)))
