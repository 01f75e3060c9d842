#include "ImageCompare.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <sstream>

namespace volclip::test {

namespace {

double psnrOf(double squaredSum, std::size_t pixels)
{
    if (pixels == 0 || squaredSum == 0.0) return std::numeric_limits<double>::infinity();
    const double meanSquared = squaredSum / double(pixels * 3);
    return 10.0 * std::log10(255.0 * 255.0 / meanSquared);
}

std::string describe(const ImageDifference& d)
{
    std::ostringstream text;
    text << "max delta " << d.maxChannelDelta << ", failing " << d.failingFraction * 100.0
         << " % of " << d.maskPixels << " object pixels, PSNR " << d.psnrDb << " dB (object), "
         << d.framePsnrDb << " dB (frame)";
    return text.str();
}

} // namespace

ImageDifference compareImages(const io::Image& actual, const io::Image& expected,
                              int pixelTolerance, std::optional<glm::ivec3> background)
{
    ImageDifference difference;
    if (actual.width != expected.width || actual.height != expected.height ||
        expected.rgba.empty()) {
        difference.maxChannelDelta = 255;
        difference.failingFraction = 1.0;
        return difference;
    }
    const std::uint8_t* corner = expected.pixel(0, 0);
    const glm::ivec3 bg = background ? *background : glm::ivec3(corner[0], corner[1], corner[2]);
    constexpr int kBackgroundDelta = 2;
    double frameSquared = 0.0;
    double maskSquared = 0.0;
    std::size_t failing = 0;
    difference.pixels = std::size_t(actual.width) * actual.height;
    for (std::size_t p = 0; p < difference.pixels; ++p) {
        int pixelDelta = 0;
        double squared = 0.0;
        bool object = false;
        for (int c = 0; c < 3; ++c) {
            const int a = actual.rgba[p * 4 + c];
            const int e = expected.rgba[p * 4 + c];
            const int delta = std::abs(a - e);
            pixelDelta = std::max(pixelDelta, delta);
            squared += double(delta) * delta;
            object = object || std::abs(a - bg[c]) > kBackgroundDelta ||
                     std::abs(e - bg[c]) > kBackgroundDelta;
        }
        difference.maxChannelDelta = std::max(difference.maxChannelDelta, pixelDelta);
        frameSquared += squared;
        if (!object) continue;
        ++difference.maskPixels;
        maskSquared += squared;
        if (pixelDelta > pixelTolerance) ++failing;
    }
    difference.failingFraction =
        difference.maskPixels ? double(failing) / double(difference.maskPixels) : 0.0;
    difference.psnrDb = psnrOf(maskSquared, difference.maskPixels);
    difference.framePsnrDb = psnrOf(frameSquared, difference.pixels);
    return difference;
}

::testing::AssertionResult imagesWithin(const io::Image& actual, const io::Image& expected,
                                        const ImageTolerance& tolerance)
{
    if (actual.width != expected.width || actual.height != expected.height)
        return ::testing::AssertionFailure()
               << "sizes differ: " << actual.width << "x" << actual.height << " against "
               << expected.width << "x" << expected.height;
    const ImageDifference d =
        compareImages(actual, expected, tolerance.pixelDelta, tolerance.background);
    std::ostringstream broken;
    if (d.maskPixels == 0 && !tolerance.allowEmptyMask)
        broken << " both pictures are background alone;";
    if (d.maxChannelDelta > tolerance.maxChannelDelta)
        broken << " max delta " << d.maxChannelDelta << " > " << tolerance.maxChannelDelta << ";";
    if (d.failingFraction > tolerance.maxFailingFraction)
        broken << " failing " << d.failingFraction * 100.0 << " % > "
               << tolerance.maxFailingFraction * 100.0 << " % (pixel delta > "
               << tolerance.pixelDelta << ");";
    if (!(d.psnrDb >= tolerance.minPsnrDb))
        broken << " object PSNR " << d.psnrDb << " dB < " << tolerance.minPsnrDb << " dB;";
    if (broken.str().empty()) return ::testing::AssertionSuccess() << describe(d);
    return ::testing::AssertionFailure()
           << "out of tolerance:" << broken.str() << " (" << describe(d) << ")";
}

::testing::AssertionResult imagesClose(const std::string& name, const io::Image& actual,
                                       const io::Image& expected, const ImageTolerance& tolerance)
{
    const ImageDifference d =
        compareImages(actual, expected, tolerance.pixelDelta, tolerance.background);
    std::cout << "[ image    ] " << name << ": " << describe(d) << "\n";
    ::testing::AssertionResult result = imagesWithin(actual, expected, tolerance);
    if (!result) result << "; pictures in " << writeComparison(name, actual, expected);
    return result;
}

std::string writeComparison(const std::string& name, const io::Image& actual,
                            const io::Image& expected)
{
    const std::filesystem::path folder =
        std::filesystem::path(VOLCLIP_TEST_OUTPUT_DIR) / "failures";
    std::filesystem::create_directories(folder);
    io::writePng(actual, folder / (name + "-actual.png"));
    io::writePng(expected, folder / (name + "-expected.png"));
    if (actual.width == expected.width && actual.height == expected.height) {
        io::Image diff(actual.width, actual.height);
        for (std::size_t i = 0; i < diff.rgba.size(); ++i)
            diff.rgba[i] = (i % 4 == 3)
                               ? 255
                               : std::uint8_t(std::min(255, 8 * std::abs(int(actual.rgba[i]) -
                                                                         int(expected.rgba[i]))));
        io::writePng(diff, folder / (name + "-diff.png"));
    }
    return folder.string();
}

double meanBrightness(const io::Image& image)
{
    double sum = 0.0;
    const std::size_t pixels = std::size_t(image.width) * image.height;
    for (std::size_t p = 0; p < pixels; ++p)
        sum += (image.rgba[p * 4] + image.rgba[p * 4 + 1] + image.rgba[p * 4 + 2]) / 3.0;
    return pixels ? sum / double(pixels) : 0.0;
}

double coverage(const io::Image& image, int tolerance)
{
    if (image.rgba.empty()) return 0.0;
    const std::uint8_t* corner = image.pixel(0, 0);
    std::size_t covered = 0;
    const std::size_t pixels = std::size_t(image.width) * image.height;
    for (std::size_t p = 0; p < pixels; ++p)
        for (int c = 0; c < 3; ++c)
            if (std::abs(int(image.rgba[p * 4 + c]) - int(corner[c])) > tolerance) {
                ++covered;
                break;
            }
    return double(covered) / double(pixels);
}

double coverageOverlap(const io::Image& a, const io::Image& b, int tolerance)
{
    if (a.width != b.width || a.height != b.height || a.rgba.empty()) return 0.0;
    const auto covered = [tolerance](const io::Image& image, std::size_t p) {
        for (int c = 0; c < 3; ++c)
            if (std::abs(int(image.rgba[p * 4 + c]) - int(image.rgba[c])) > tolerance) return true;
        return false;
    };
    std::size_t both = 0, either = 0;
    const std::size_t pixels = std::size_t(a.width) * a.height;
    for (std::size_t p = 0; p < pixels; ++p) {
        const bool inA = covered(a, p), inB = covered(b, p);
        both += inA && inB;
        either += inA || inB;
    }
    return either ? double(both) / double(either) : 1.0;
}

io::Image flippedRows(const io::Image& image)
{
    io::Image flipped(image.width, image.height);
    for (int y = 0; y < image.height; ++y)
        std::copy_n(image.pixel(0, image.height - 1 - y), std::size_t(image.width) * 4,
                    flipped.pixel(0, y));
    return flipped;
}

io::Image mirroredColumns(const io::Image& image)
{
    io::Image mirrored(image.width, image.height);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            std::copy_n(image.pixel(image.width - 1 - x, y), 4, mirrored.pixel(x, y));
    return mirrored;
}

} // namespace volclip::test
