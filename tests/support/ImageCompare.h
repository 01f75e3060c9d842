#pragma once

#include "volclip/io/Image.h"

#include <iostream>
#include <string>

namespace volclip::test {

/// How two pictures differ.
struct ImageDifference {
    int maxChannelDelta = 0;
    /// Fraction of pixels whose largest channel delta exceeds the tolerance given to compare().
    double failingFraction = 0.0;
    /// Peak signal-to-noise ratio over RGB in dB (infinity when identical).
    double psnrDb = 0.0;
};

ImageDifference compareImages(const io::Image& actual, const io::Image& expected,
                              int pixelTolerance);

/// Write actual, expected and an amplified difference as PNGs under the test output folder,
/// named after `name`; returns the folder (for the failure message).
std::string writeComparison(const std::string& name, const io::Image& actual,
                            const io::Image& expected);

/// Mean of the RGB channels over all pixels, 0..255.
double meanBrightness(const io::Image& image);
/// Fraction of pixels that differ from the top-left pixel (the background) by more than
/// `tolerance` in some channel.
double coverage(const io::Image& image, int tolerance = 8);

} // namespace volclip::test

/// Assert that `actual` matches `expected` with a PSNR of at least `minPsnr` dB; on failure the
/// three pictures are written out and the message says where.
#define VOLCLIP_EXPECT_IMAGES_CLOSE(name, actual, expected, minPsnr)                              \
    do {                                                                                           \
        const auto volclipDiff = ::volclip::test::compareImages((actual), (expected), 8);          \
        std::cout << "[ image    ] " << (name) << ": PSNR " << volclipDiff.psnrDb << " dB, max delta " \
                  << volclipDiff.maxChannelDelta << "\n";                                          \
        EXPECT_GE(volclipDiff.psnrDb, (minPsnr))                                                   \
            << "max delta " << volclipDiff.maxChannelDelta << ", failing pixels "                 \
            << volclipDiff.failingFraction * 100.0 << "%, pictures in "                            \
            << (volclipDiff.psnrDb >= (minPsnr)                                                    \
                    ? std::string("-")                                                             \
                    : ::volclip::test::writeComparison((name), (actual), (expected)));             \
    } while (false)
