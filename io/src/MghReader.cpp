// FreeSurfer MGH volumes: .mgh, and .mgz / .mgh.gz (the same, gzipped). Big-endian.

#include "ReaderSupport.h"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

/// Bytes before the voxel data: the fields below, then unused space.
constexpr std::size_t kMghDataOffset = 284;

template <typename T>
T bigEndianAt(const std::vector<std::uint8_t>& bytes, std::size_t offset)
{
    std::uint8_t raw[sizeof(T)];
    std::memcpy(raw, bytes.data() + offset, sizeof(T));
    if constexpr (std::endian::native == std::endian::little) std::reverse(raw, raw + sizeof(T));
    return loadScalar<T>(raw);
}

std::optional<ScalarType> mghScalarType(std::int32_t type)
{
    switch (type) {
    case 0: return ScalarType::UInt8;
    case 1: return ScalarType::Int32;
    case 3: return ScalarType::Float32;
    case 4: return ScalarType::Int16;
    default: return std::nullopt;
    }
}

const char* mghTypeName(std::int32_t type)
{
    switch (type) {
    case 2: return "long";
    case 5: return "bitmap";
    case 6: return "tensor";
    default: return "not an MGH type";
    }
}

bool allFinite(const float* values, std::size_t count)
{
    return std::all_of(values, values + count, [](float v) { return std::isfinite(v); });
}

} // namespace

RawImage readMgh(const fs::path& path, int frame)
{
    const Compression compression = hasGzipMagic(path) ? Compression::Deflate : Compression::None;
    FileInput input(path, 0, compression);
    std::vector<std::uint8_t> header(kMghDataOffset);
    const std::size_t got = input.read(header.data(), header.size());
    if (got < 4) fail(path, "not an MGH file (too short)");
    const std::int32_t version = bigEndianAt<std::int32_t>(header, 0);
    if (version != 1)
        fail(path, "not an MGH file (version " + std::to_string(version) + ", expected 1)");
    if (got < header.size())
        fail(path, "truncated: expected " + std::to_string(header.size()) +
                       " bytes of MGH header, got " + std::to_string(got));

    std::array<std::int64_t, 3> dims{};
    for (std::size_t i = 0; i < 3; ++i) dims[i] = bigEndianAt<std::int32_t>(header, 4 + 4 * i);
    const std::int64_t frames = bigEndianAt<std::int32_t>(header, 16);
    const std::uint64_t voxels = checkedVoxelCount(path, dims);
    if (frames < 1) fail(path, "invalid number of frames " + std::to_string(frames));
    if (frame >= frames)
        fail(path,
             "frame " + std::to_string(frame) + " asked for, the file has " +
                 std::to_string(frames) +
                 (frames == 1 ? " frame" : " frames (0 to " + std::to_string(frames - 1) + ")"));
    const std::int32_t typeCode = bigEndianAt<std::int32_t>(header, 20);
    const auto type = mghScalarType(typeCode);
    if (!type)
        fail(path, "unsupported MGH data type " + std::to_string(typeCode) + " (" +
                       mghTypeName(typeCode) + "; volclip reads 0 uchar, 1 int, 3 float, 4 short)");

    // Geometry: voxel (i, j, k) of a dims-sized grid lies at
    //   Mdc * diag(delta) * ((i, j, k) - dims / 2) + c_ras
    // (FreeSurfer's vox2ras; dims / 2, not (dims - 1) / 2, as FreeSurfer and nibabel use).
    const std::int16_t goodRas = bigEndianAt<std::int16_t>(header, 28);
    float delta[3] = {1.0f, 1.0f, 1.0f};
    // Column direction cosines x_(r,a,s), y_(r,a,s), z_(r,a,s); without goodRASflag,
    // FreeSurfer's default: coronal slices, LIA.
    float mdc[9] = {-1.0f, 0.0f, 0.0f, 0.0f, 0.0f, -1.0f, 0.0f, 1.0f, 0.0f};
    float cras[3] = {0.0f, 0.0f, 0.0f};
    if (goodRas > 0) {
        for (std::size_t i = 0; i < 3; ++i) delta[i] = bigEndianAt<float>(header, 30 + 4 * i);
        for (std::size_t i = 0; i < 9; ++i) mdc[i] = bigEndianAt<float>(header, 42 + 4 * i);
        for (std::size_t i = 0; i < 3; ++i) cras[i] = bigEndianAt<float>(header, 78 + 4 * i);
        if (!allFinite(delta, 3) || !allFinite(mdc, 9) || !allFinite(cras, 3))
            fail(path, "non-finite geometry (voxel size, direction cosines or c_ras)");
        if (delta[0] <= 0.0f || delta[1] <= 0.0f || delta[2] <= 0.0f)
            fail(path, "invalid voxel size " + numberText(delta[0]) + " " + numberText(delta[1]) +
                           " " + numberText(delta[2]) + " (each must be positive)");
    }
    glm::dmat4 m(1.0);
    for (int axis = 0; axis < 3; ++axis)
        for (int row = 0; row < 3; ++row)
            m[axis][row] = double(mdc[3 * axis + row]) * double(delta[axis]);
    const glm::dmat3 linear(m);
    if (!(std::abs(glm::determinant(linear)) > 1e-12))
        fail(path, "singular direction cosines (Mdc): the voxel axes do not span 3D space");
    const glm::dvec3 half = 0.5 * glm::dvec3(double(dims[0]), double(dims[1]), double(dims[2]));
    const glm::dvec3 origin = glm::dvec3(cras[0], cras[1], cras[2]) - linear * half;
    m[3] = glm::dvec4(origin, 1.0);

    RawImage raw;
    raw.format = ImageFormat::Mgh;
    raw.type = *type;
    raw.frames = int(std::min<std::int64_t>(frames, std::numeric_limits<int>::max()));
    raw.frame = frame;
    raw.grid.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));
    raw.grid.worldFromVoxel = m;
    raw.geometrySource = goodRas > 0 ? "Mdc, delta, c_ras" : "default (no goodRASflag): LIA, 1 mm";

    const std::uint64_t dataBytes = voxels * scalarTypeSize(raw.type);
    // frame < 2^31 and dataBytes < 2^33: no overflow.
    const std::uint64_t frameOffset = std::uint64_t(frame) * dataBytes;
    if (frameOffset > 0) {
        if (frameOffset + dataBytes > input.maxRemaining())
            fail(path, "truncated: frame " + std::to_string(frame) +
                           " lies beyond the end of the voxel data");
        input.skip(frameOffset, "frames before frame " + std::to_string(frame));
    }
    raw.bytes = readVoxelBytes(input, dataBytes, path);
    if constexpr (std::endian::native == std::endian::little)
        swapBytes(raw.bytes, scalarTypeSize(raw.type));
    // Trailing tags (TR, flip angle, TE, TI, FOV, command lines, ...) are not needed.
    return raw;
}

} // namespace volclip::io::detail
