#include "volclip/io/Image.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io {

void writePng(const Image& image, const fs::path& path)
{
    VOLCLIP_CHECK(image.width > 0 && image.height > 0);
    VOLCLIP_CHECK(image.rgba.size() == std::size_t(image.width) * std::size_t(image.height) * 4);
    cv::Mat bgra(image.height, image.width, CV_8UC4);
    for (int y = 0; y < image.height; ++y) {
        std::uint8_t* row = bgra.ptr<std::uint8_t>(y);
        for (int x = 0; x < image.width; ++x) {
            const std::uint8_t* p = image.pixel(x, y);
            row[4 * x + 0] = p[2];
            row[4 * x + 1] = p[1];
            row[4 * x + 2] = p[0];
            row[4 * x + 3] = p[3];
        }
    }
    writeAtomically(path, [&](const fs::path& temporary) {
        bool written = false;
        try {
            written = cv::imwrite(temporary.string(), bgra);
        } catch (const cv::Exception& e) {
            throw Error(path.string() + ": cannot write PNG: " + e.what());
        }
        if (!written) throw Error(path.string() + ": cannot write PNG");
    });
}

Image readPng(const fs::path& path)
{
    std::error_code error;
    if (!fs::exists(path, error)) throw Error(path.string() + ": no such file");
    if (fs::is_directory(path, error)) throw Error(path.string() + ": is a directory");
    cv::Mat mat;
    try {
        mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
    } catch (const cv::Exception& e) {
        throw Error(path.string() + ": cannot read image: " + e.what());
    }
    if (mat.empty()) throw Error(path.string() + ": cannot read image (not a PNG or corrupt)");
    if (mat.depth() == CV_16U) {
        cv::Mat eight;
        mat.convertTo(eight, CV_8U, 1.0 / 257.0);
        mat = eight;
    }
    if (mat.depth() != CV_8U) throw Error(path.string() + ": unsupported PNG sample type");
    const int channels = mat.channels();
    if (channels < 1 || channels > 4) throw Error(path.string() + ": unsupported channel count");
    Image image(mat.cols, mat.rows);
    for (int y = 0; y < mat.rows; ++y) {
        const std::uint8_t* row = mat.ptr<std::uint8_t>(y);
        for (int x = 0; x < mat.cols; ++x) {
            const std::uint8_t* s = row + std::size_t(x) * std::size_t(channels);
            std::uint8_t* p = image.pixel(x, y);
            switch (channels) {
            case 1:
                p[0] = p[1] = p[2] = s[0];
                p[3] = 255;
                break;
            case 2:
                p[0] = p[1] = p[2] = s[0];
                p[3] = s[1];
                break;
            case 3:
                p[0] = s[2];
                p[1] = s[1];
                p[2] = s[0];
                p[3] = 255;
                break;
            default:
                p[0] = s[2];
                p[1] = s[1];
                p[2] = s[0];
                p[3] = s[3];
                break;
            }
        }
    }
    return image;
}

} // namespace volclip::io
