#include "ImageCompare.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

namespace volclip::test {

ImageDifference compareImages(const io::Image& actual, const io::Image& expected,
                              int pixelTolerance)
{
    ImageDifference difference;
    if (actual.width != expected.width || actual.height != expected.height) {
        difference.maxChannelDelta = 255;
        difference.failingFraction = 1.0;
        difference.psnrDb = 0.0;
        return difference;
    }
    double squaredSum = 0.0;
    std::size_t failing = 0;
    const std::size_t pixels = std::size_t(actual.width) * actual.height;
    for (std::size_t p = 0; p < pixels; ++p) {
        int pixelDelta = 0;
        for (int c = 0; c < 3; ++c) {
            const int delta = std::abs(int(actual.rgba[p * 4 + c]) - int(expected.rgba[p * 4 + c]));
            pixelDelta = std::max(pixelDelta, delta);
            squaredSum += double(delta) * delta;
        }
        difference.maxChannelDelta = std::max(difference.maxChannelDelta, pixelDelta);
        if (pixelDelta > pixelTolerance) ++failing;
    }
    difference.failingFraction = pixels ? double(failing) / double(pixels) : 0.0;
    const double meanSquared = pixels ? squaredSum / double(pixels * 3) : 0.0;
    difference.psnrDb = meanSquared > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / meanSquared)
                                          : std::numeric_limits<double>::infinity();
    return difference;
}

std::string writeComparison(const std::string& name, const io::Image& actual,
                            const io::Image& expected)
{
    const std::filesystem::path folder = std::filesystem::path(VOLCLIP_TEST_OUTPUT_DIR) / "failures";
    std::filesystem::create_directories(folder);
    io::writePng(actual, folder / (name + "-actual.png"));
    io::writePng(expected, folder / (name + "-expected.png"));
    if (actual.width == expected.width && actual.height == expected.height) {
        io::Image diff(actual.width, actual.height);
        for (std::size_t i = 0; i < diff.rgba.size(); ++i)
            diff.rgba[i] = (i % 4 == 3) ? 255
                                        : std::uint8_t(std::min(
                                              255, 8 * std::abs(int(actual.rgba[i]) -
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

} // namespace volclip::test
