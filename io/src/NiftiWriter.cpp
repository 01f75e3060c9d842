#include "volclip/io/NiftiWriter.h"

#include "ReaderSupport.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

constexpr std::size_t kHeaderSize = 348;
// The header, then the 4-byte extension flag (all zero: no extensions).
constexpr std::size_t kVoxOffset = 352;

std::int16_t niftiDatatype(ScalarType type)
{
    switch (type) {
    case ScalarType::UInt8: return 2;
    case ScalarType::Int16: return 4;
    case ScalarType::Int32: return 8;
    case ScalarType::Float32: return 16;
    case ScalarType::Float64: return 64;
    case ScalarType::Int8: return 256;
    case ScalarType::UInt16: return 512;
    case ScalarType::UInt32: return 768;
    }
    return 0;
}

template <typename T>
void put(std::vector<std::uint8_t>& header, std::size_t offset, T value)
{
    std::memcpy(header.data() + offset, &value, sizeof(T));
}

struct Qform {
    double b = 0.0, c = 0.0, d = 0.0;
    double qfac = 1.0;
};

/// The rotation closest to the direction part of `worldFromVoxel` as a NIfTI quaternion.
Qform qformFrom(const glm::dmat3& linear)
{
    glm::dmat3 r;
    for (int i = 0; i < 3; ++i) r[i] = glm::normalize(linear[i]);
    Qform q;
    if (glm::determinant(r) < 0.0) {
        // NIfTI stores a reflection as qfac = -1 applied to the third axis.
        q.qfac = -1.0;
        r[2] = -r[2];
    }
    // Polar decomposition by averaging with the inverse transpose: converges to the nearest
    // rotation within a few steps for the near-orthogonal matrices files hold.
    for (int iteration = 0; iteration < 20; ++iteration) {
        const glm::dmat3 next = 0.5 * (r + glm::transpose(glm::inverse(r)));
        double change = 0.0;
        for (int c = 0; c < 3; ++c)
            for (int row = 0; row < 3; ++row) change += std::abs(next[c][row] - r[c][row]);
        r = next;
        if (change < 1e-14) break;
    }
    // Quaternion from rotation (Shepperd's method); r[col][row].
    const double m00 = r[0][0], m11 = r[1][1], m22 = r[2][2];
    const double trace = m00 + m11 + m22;
    double a, b, c, d;
    if (trace > 0.0) {
        const double s = 2.0 * std::sqrt(1.0 + trace);
        a = 0.25 * s;
        b = (r[1][2] - r[2][1]) / s;
        c = (r[2][0] - r[0][2]) / s;
        d = (r[0][1] - r[1][0]) / s;
    } else if (m00 > m11 && m00 > m22) {
        const double s = 2.0 * std::sqrt(1.0 + m00 - m11 - m22);
        a = (r[1][2] - r[2][1]) / s;
        b = 0.25 * s;
        c = (r[1][0] + r[0][1]) / s;
        d = (r[2][0] + r[0][2]) / s;
    } else if (m11 > m22) {
        const double s = 2.0 * std::sqrt(1.0 + m11 - m00 - m22);
        a = (r[2][0] - r[0][2]) / s;
        b = (r[1][0] + r[0][1]) / s;
        c = 0.25 * s;
        d = (r[2][1] + r[1][2]) / s;
    } else {
        const double s = 2.0 * std::sqrt(1.0 + m22 - m00 - m11);
        a = (r[0][1] - r[1][0]) / s;
        b = (r[2][0] + r[0][2]) / s;
        c = (r[2][1] + r[1][2]) / s;
        d = 0.25 * s;
    }
    // NIfTI keeps a >= 0 implicit; (a, b, c, d) and its negation are the same rotation.
    if (a < 0.0) {
        b = -b;
        c = -c;
        d = -d;
    }
    q.b = b;
    q.c = c;
    q.d = d;
    return q;
}

std::vector<std::uint8_t> niftiHeader(const RawImage& image)
{
    std::vector<std::uint8_t> header(kVoxOffset, 0);
    const glm::dmat4& m = image.grid.worldFromVoxel;
    const glm::dmat3 linear(m);
    const Qform q = qformFrom(linear);

    put<std::int32_t>(header, 0, std::int32_t(kHeaderSize));
    const glm::ivec3 dims = image.grid.dims;
    const std::int16_t dim[8] = {
        3, std::int16_t(dims.x), std::int16_t(dims.y), std::int16_t(dims.z), 1, 1, 1, 1};
    for (int i = 0; i < 8; ++i) put<std::int16_t>(header, 40 + 2 * std::size_t(i), dim[i]);
    put<std::int16_t>(header, 70, niftiDatatype(image.type));
    put<std::int16_t>(header, 72, std::int16_t(8 * scalarTypeSize(image.type)));
    const glm::dvec3 spacing = image.grid.spacingMm();
    const float pixdim[8] = {
        float(q.qfac), float(spacing.x), float(spacing.y), float(spacing.z), 1.0f, 1.0f, 1.0f,
        1.0f};
    for (int i = 0; i < 8; ++i) put<float>(header, 76 + 4 * std::size_t(i), pixdim[i]);
    put<float>(header, 108, float(kVoxOffset));
    put<float>(header, 112, float(image.slope));
    put<float>(header, 116, float(image.intercept));
    put<std::uint8_t>(header, 123, 2); // NIFTI_UNITS_MM
    const char description[] = "volclip";
    std::memcpy(header.data() + 148, description, sizeof description);
    put<std::int16_t>(header, 252, 1); // NIFTI_XFORM_SCANNER_ANAT
    put<std::int16_t>(header, 254, 1);
    put<float>(header, 256, float(q.b));
    put<float>(header, 260, float(q.c));
    put<float>(header, 264, float(q.d));
    for (int i = 0; i < 3; ++i) put<float>(header, 268 + 4 * std::size_t(i), float(m[3][i]));
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c)
            put<float>(header, 280 + 16 * std::size_t(r) + 4 * std::size_t(c), float(m[c][r]));
    std::memcpy(header.data() + 344, "n+1\0", 4);
    return header;
}

} // namespace

void writeNifti(const RawImage& image, const fs::path& path)
{
    VOLCLIP_CHECK(image.bytes.size() == image.grid.voxelCount() * scalarTypeSize(image.type));
    const glm::ivec3 dims = image.grid.dims;
    if (dims.x < 1 || dims.y < 1 || dims.z < 1 || dims.x > 32767 || dims.y > 32767 ||
        dims.z > 32767)
        throw Error(path.string() + ": cannot write: dimensions do not fit a NIfTI-1 header");
    if (std::abs(glm::determinant(glm::dmat3(image.grid.worldFromVoxel))) < 1e-12)
        throw Error(path.string() + ": cannot write: degenerate worldFromVoxel");
    const std::vector<std::uint8_t> header = niftiHeader(image);
    const bool compressed = path.extension() == ".gz" || path.extension() == ".GZ";
    writeAtomically(path, [&](const fs::path& temporary) {
        detail::writeHeaderAndData(path, temporary, header, image.bytes, compressed);
    });
}

} // namespace volclip::io
