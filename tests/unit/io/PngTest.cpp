#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/io/Image.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace volclip::test {
namespace {

namespace fs = std::filesystem;

std::size_t fileCount(const fs::path& dir)
{
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
    return n;
}

TEST(PngTest, RoundTripKeepsRgbaExactly)
{
    const auto dir = scratchDir("PngRoundTrip");
    io::Image image(7, 5);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            std::uint8_t* p = image.pixel(x, y);
            p[0] = std::uint8_t(x * 30);
            p[1] = std::uint8_t(y * 50);
            p[2] = std::uint8_t(255 - x * y);
            p[3] = std::uint8_t(x * 40 + 10);
        }
    io::writePng(image, dir / "a.png");
    EXPECT_EQ(fileCount(dir), 1u); // no temporary left behind
    const io::Image read = io::readPng(dir / "a.png");
    EXPECT_EQ(read.width, 7);
    EXPECT_EQ(read.height, 5);
    EXPECT_EQ(read.rgba, image.rgba);
}

TEST(PngTest, WritingIntoMissingFolderThrowsAndLeavesNothing)
{
    const auto dir = scratchDir("PngMissingFolder");
    const auto path = dir / "no" / "such" / "out.png";
    expectError([&] { io::writePng(io::Image(2, 2), path); }, path.string(), "cannot write");
    EXPECT_FALSE(fs::exists(dir / "no"));
    EXPECT_EQ(fileCount(dir), 0u);
}

TEST(PngTest, FailedWriteRemovesTemporaryAndKeepsOldFile)
{
    const auto dir = scratchDir("AtomicFailure");
    const auto path = dir / "keep.txt";
    writeText(path, "old");
    EXPECT_THROW(io::writeAtomically(path,
                                     [](const fs::path& temporary) {
                                         writeText(temporary, "partial");
                                         throw std::runtime_error("encoder failed");
                                     }),
                 std::runtime_error);
    EXPECT_EQ(fileCount(dir), 1u);
    EXPECT_EQ(readBytes(path), textBytes("old"));
    io::writeAtomically(path, [&](const fs::path& temporary) {
        EXPECT_EQ(temporary.parent_path(), path.parent_path());
        writeText(temporary, "new");
    });
    EXPECT_EQ(readBytes(path), textBytes("new"));
    EXPECT_EQ(fileCount(dir), 1u);
}

TEST(PngTest, TextIsWrittenWholeAndAtomically)
{
    const auto dir = scratchDir("AtomicText");
    const auto path = dir / "preset.json";
    writeText(path, "old and longer");
    io::writeTextAtomically(path, "{\n}\n");
    EXPECT_EQ(readBytes(path), textBytes("{\n}\n"));
    EXPECT_EQ(fileCount(dir), 1u);
    expectError([&] { io::writeTextAtomically(dir / "no" / "such.json", "{}"); }, "such.json",
                "cannot write");
    EXPECT_EQ(fileCount(dir), 1u);
}

TEST(PngTest, UnreadableFilesAreNamed)
{
    const auto dir = scratchDir("PngUnreadable");
    expectError([&] { io::readPng(dir / "missing.png"); }, "missing.png", "no such file");
    writeText(dir / "garbage.png", "this is not a png");
    expectError([&] { io::readPng(dir / "garbage.png"); }, "garbage.png", "cannot read");
}

} // namespace
} // namespace volclip::test
