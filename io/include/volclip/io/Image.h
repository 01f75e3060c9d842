#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <vector>

namespace volclip::io {

/// An RGBA8 picture, rows top to bottom.
struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;

    Image() = default;
    Image(int w, int h) : width(w), height(h), rgba(std::size_t(w) * std::size_t(h) * 4, 0) {}
    std::uint8_t* pixel(int x, int y) { return &rgba[(std::size_t(y) * width + x) * 4]; }
    const std::uint8_t* pixel(int x, int y) const
    {
        return &rgba[(std::size_t(y) * width + x) * 4];
    }
};

/// Write a PNG atomically (temporary name, then rename). Throws Error when it cannot be written.
void writePng(const Image& image, const std::filesystem::path& path);
/// Read a PNG as RGBA8. Throws Error naming the file when it cannot be read.
Image readPng(const std::filesystem::path& path);

} // namespace volclip::io
