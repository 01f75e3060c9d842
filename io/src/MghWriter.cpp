// FreeSurfer MGH output: .mgh, or .mgz / .mgh.gz gzipped. Big-endian, one frame.

#include "volclip/io/ImageWriter.h"

#include "ReaderSupport.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

constexpr std::size_t kDataOffset = 284;
// After the voxels: TR, flip angle, TE, TI and FOV (float32 each), all zero here.
constexpr std::size_t kFooterBytes = 20;

template <typename T>
void putBigEndian(std::uint8_t* at, T value)
{
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    if constexpr (std::endian::native == std::endian::little) std::reverse(raw, raw + sizeof(T));
    std::memcpy(at, raw, sizeof(T));
}

/// The MGH type the image is stored as (code; size in bytes), widening the types MGH lacks.
struct MghType {
    std::int32_t code;
    std::size_t size;
};

MghType mghTypeFor(const RawImage& image, const fs::path& path)
{
    if (image.slope != 1.0 || image.intercept != 0.0) return {3, 4}; // scaled values as float
    switch (image.type) {
    case ScalarType::UInt8: return {0, 1};
    case ScalarType::Int8:
    case ScalarType::Int16: return {4, 2};
    case ScalarType::UInt16:
    case ScalarType::Int32: return {1, 4};
    case ScalarType::UInt32: {
        bool fits = true;
        detail::forEachStored(image, [&](std::size_t, double value) {
            if (value > double(std::numeric_limits<std::int32_t>::max())) fits = false;
        });
        if (!fits)
            throw Error(path.string() +
                        ": cannot write: uint32 values above 2^31-1 do not fit an MGH int volume");
        return {1, 4};
    }
    case ScalarType::Float32:
    case ScalarType::Float64: return {3, 4};
    }
    return {3, 4};
}

std::vector<std::uint8_t> mghHeader(const RawImage& image, const fs::path& path, MghType type)
{
    const glm::dmat4& m = image.grid.worldFromVoxel;
    const glm::dmat3 linear(m);
    glm::dvec3 delta;
    glm::dmat3 mdc;
    for (int axis = 0; axis < 3; ++axis) {
        delta[axis] = glm::length(linear[axis]);
        if (!std::isfinite(delta[axis]) || delta[axis] <= 0.0)
            throw Error(path.string() + ": cannot write: degenerate worldFromVoxel");
        mdc[axis] = linear[axis] / delta[axis];
    }
    // MGH stores unit direction cosines and one voxel size per axis: the axes must be
    // perpendicular (any rotation, reflection and anisotropic voxels are fine).
    for (int a = 0; a < 3; ++a)
        for (int b = a + 1; b < 3; ++b)
            if (std::abs(glm::dot(mdc[a], mdc[b])) > 1e-4)
                throw Error(path.string() +
                            ": cannot write: the grid is sheared (voxel axes not perpendicular), "
                            "which MGH cannot represent; write .nii.gz or .nrrd instead");
    const glm::dvec3 half = 0.5 * glm::dvec3(image.grid.dims);
    const glm::dvec3 cras = glm::dvec3(m[3]) + linear * half;

    std::vector<std::uint8_t> header(kDataOffset, 0);
    std::uint8_t* h = header.data();
    putBigEndian<std::int32_t>(h + 0, 1);
    putBigEndian<std::int32_t>(h + 4, image.grid.dims.x);
    putBigEndian<std::int32_t>(h + 8, image.grid.dims.y);
    putBigEndian<std::int32_t>(h + 12, image.grid.dims.z);
    putBigEndian<std::int32_t>(h + 16, 1);
    putBigEndian<std::int32_t>(h + 20, type.code);
    putBigEndian<std::int32_t>(h + 24, 0);
    putBigEndian<std::int16_t>(h + 28, 1);
    for (int i = 0; i < 3; ++i) putBigEndian<float>(h + 30 + 4 * i, float(delta[i]));
    for (int axis = 0; axis < 3; ++axis)
        for (int row = 0; row < 3; ++row)
            putBigEndian<float>(h + 42 + 4 * (3 * axis + row), float(mdc[axis][row]));
    for (int i = 0; i < 3; ++i) putBigEndian<float>(h + 78 + 4 * i, float(cras[i]));
    return header;
}

std::vector<std::uint8_t> mghData(const RawImage& image, MghType type)
{
    std::vector<std::uint8_t> data(image.grid.voxelCount() * type.size + kFooterBytes, 0);
    std::uint8_t* out = data.data();
    const bool scaled = image.slope != 1.0 || image.intercept != 0.0;
    detail::forEachStored(image, [&](std::size_t i, double stored) {
        std::uint8_t* at = out + i * type.size;
        switch (type.code) {
        case 0: *at = std::uint8_t(stored); break;
        case 4: putBigEndian<std::int16_t>(at, std::int16_t(stored)); break;
        case 1: putBigEndian<std::int32_t>(at, std::int32_t(stored)); break;
        default:
            putBigEndian<float>(at,
                                float(scaled ? image.slope * stored + image.intercept : stored));
            break;
        }
    });
    return data;
}

} // namespace

void writeMgh(const RawImage& image, const fs::path& path)
{
    VOLCLIP_CHECK(image.bytes.size() == image.grid.voxelCount() * scalarTypeSize(image.type));
    const glm::ivec3 dims = image.grid.dims;
    if (dims.x < 1 || dims.y < 1 || dims.z < 1)
        throw Error(path.string() + ": cannot write: empty grid");
    const MghType type = mghTypeFor(image, path);
    const std::vector<std::uint8_t> header = mghHeader(image, path, type);
    const std::vector<std::uint8_t> data = mghData(image, type);
    const std::string extension = detail::lowerExtension(path);
    const bool compressed = extension == ".mgz" || extension == ".mgh.gz";
    writeAtomically(path, [&](const fs::path& temporary) {
        detail::writeHeaderAndData(path, temporary, header, data, compressed);
    });
}

} // namespace volclip::io
