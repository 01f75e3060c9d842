#pragma once

// Helpers of the io tests: bytes to and from files, zlib wrappers, hand-made headers.

#include "volclip/core/Error.h"

#include <glm/glm.hpp>
#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace volclip::test {

using Bytes = std::vector<std::uint8_t>;

inline void writeBytes(const std::filesystem::path& path, const Bytes& bytes)
{
    std::ofstream file(path, std::ios::binary);
    file.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    ASSERT_TRUE(file.good()) << path;
}

inline void writeText(const std::filesystem::path& path, const std::string& text)
{
    writeBytes(path, Bytes(text.begin(), text.end()));
}

inline Bytes readBytes(const std::filesystem::path& path)
{
    std::ifstream file(path, std::ios::binary);
    return Bytes(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
}

inline Bytes concat(Bytes a, const Bytes& b)
{
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

inline Bytes textBytes(const std::string& text)
{
    return Bytes(text.begin(), text.end());
}

/// gzip (windowBits 31) or zlib (15) stream of `data`.
inline Bytes deflateBytes(const Bytes& data, bool gzip)
{
    z_stream stream{};
    EXPECT_EQ(deflateInit2(&stream, 6, Z_DEFLATED, gzip ? 31 : 15, 8, Z_DEFAULT_STRATEGY), Z_OK);
    Bytes out(deflateBound(&stream, uLong(data.size())) + 64);
    stream.next_in = const_cast<Bytef*>(data.data());
    stream.avail_in = uInt(data.size());
    stream.next_out = out.data();
    stream.avail_out = uInt(out.size());
    EXPECT_EQ(deflate(&stream, Z_FINISH), Z_STREAM_END);
    out.resize(stream.total_out);
    deflateEnd(&stream);
    return out;
}

inline Bytes gunzipFile(const std::filesystem::path& path)
{
    gzFile file = gzopen(path.c_str(), "rb");
    Bytes out;
    if (!file) return out;
    std::uint8_t buffer[1 << 16];
    for (int got; (got = gzread(file, buffer, sizeof buffer)) > 0;)
        out.insert(out.end(), buffer, buffer + got);
    gzclose(file);
    return out;
}

/// Native-endian bytes of a list of values.
template <typename T>
Bytes bytesOf(const std::vector<T>& values)
{
    Bytes bytes(values.size() * sizeof(T));
    std::memcpy(bytes.data(), values.data(), bytes.size());
    return bytes;
}

/// The same values with each element's bytes reversed (big-endian on this little-endian host).
template <typename T>
Bytes swappedBytesOf(const std::vector<T>& values)
{
    Bytes bytes = bytesOf(values);
    for (std::size_t i = 0; i < bytes.size(); i += sizeof(T))
        std::reverse(bytes.begin() + std::ptrdiff_t(i),
                     bytes.begin() + std::ptrdiff_t(i + sizeof(T)));
    return bytes;
}

/// A binary header filled field by field at the offsets of a file format, in either byte order.
class HeaderWriter {
public:
    HeaderWriter(std::size_t size, bool bigEndian) : mBytes(size, 0), mBigEndian(bigEndian) {}

    template <typename T>
    HeaderWriter& put(std::size_t offset, T value)
    {
        std::uint8_t raw[sizeof(T)];
        std::memcpy(raw, &value, sizeof(T));
        if (mBigEndian) std::reverse(raw, raw + sizeof(T));
        std::memcpy(mBytes.data() + offset, raw, sizeof(T));
        return *this;
    }
    HeaderWriter& text(std::size_t offset, const std::string& value)
    {
        std::memcpy(mBytes.data() + offset, value.data(), value.size());
        return *this;
    }
    const Bytes& bytes() const { return mBytes; }

private:
    Bytes mBytes;
    bool mBigEndian;
};

/// A NIfTI-1 single-file header with 3D dims, a datatype and vox_offset 352; transforms zero.
inline HeaderWriter nifti1Header(int nx, int ny, int nz, std::int16_t datatype, bool bigEndian)
{
    HeaderWriter h(352, bigEndian);
    h.put<std::int32_t>(0, 348);
    const std::int16_t dim[8] = {3, std::int16_t(nx), std::int16_t(ny), std::int16_t(nz), 1, 1, 1,
                                 1};
    for (std::size_t i = 0; i < 8; ++i) h.put<std::int16_t>(40 + 2 * i, dim[i]);
    h.put<std::int16_t>(70, datatype);
    for (std::size_t i = 0; i < 8; ++i) h.put<float>(76 + 4 * i, 1.0f);
    h.put<float>(108, 352.0f);
    h.put<float>(112, 1.0f);
    h.text(344, std::string("n+1\0", 4));
    return h;
}

/// Expect `run` to throw volclip::Error whose message contains both `first` and `second`.
template <typename Run>
void expectError(Run&& run, const std::string& first, const std::string& second)
{
    try {
        run();
        ADD_FAILURE() << "expected volclip::Error mentioning '" << first << "' and '" << second
                      << "'";
    } catch (const volclip::Error& error) {
        const std::string message = error.what();
        EXPECT_NE(message.find(first), std::string::npos) << message;
        EXPECT_NE(message.find(second), std::string::npos) << message;
    }
}

/// Element-wise comparison of two transforms, naming the element that differs.
inline void expectMatrixNear(const glm::dmat4& actual, const glm::dmat4& expected, double tolerance)
{
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            EXPECT_NEAR(actual[c][r], expected[c][r], tolerance) << "column " << c << " row " << r;
}

/// A matrix given by rows, as a file lists it, in glm's column-major storage.
inline glm::dmat4 rowsToMatrix(const double (&rows)[3][4])
{
    glm::dmat4 m(1.0);
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = rows[r][c];
    return m;
}

} // namespace volclip::test
