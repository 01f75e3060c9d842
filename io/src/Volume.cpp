#include "volclip/io/Volume.h"

#include "ReaderSupport.h"

#include "volclip/core/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace volclip::io {

namespace {

constexpr double kStoredMax = 65535.0;

/// Call `run(T{})` with the C++ type of an integer scalar type; false for a float type.
template <typename Run>
bool withIntegerType(ScalarType type, Run&& run)
{
    switch (type) {
    case ScalarType::UInt8: run(std::uint8_t{}); return true;
    case ScalarType::Int8: run(std::int8_t{}); return true;
    case ScalarType::UInt16: run(std::uint16_t{}); return true;
    case ScalarType::Int16: run(std::int16_t{}); return true;
    case ScalarType::UInt32: run(std::uint32_t{}); return true;
    case ScalarType::Int32: run(std::int32_t{}); return true;
    case ScalarType::Float32:
    case ScalarType::Float64: return false;
    }
    return false;
}

} // namespace

double Volume::percentile(double fraction) const
{
    if (stored.empty()) return offset;
    std::vector<std::uint64_t> histogram(65536, 0);
    for (std::uint16_t s : stored) ++histogram[s];
    const double target = std::clamp(fraction, 0.0, 1.0) * double(stored.size());
    std::uint64_t below = 0;
    for (std::size_t s = 0; s < histogram.size(); ++s) {
        below += histogram[s];
        if (double(below) >= target && below > 0) return intensity(std::uint16_t(s));
    }
    return intensity(65535);
}

Volume volumeFromRaw(const RawImage& raw, const std::string& nameForErrors)
{
    VOLCLIP_CHECK(raw.bytes.size() == raw.grid.voxelCount() * scalarTypeSize(raw.type));
    Volume volume;
    volume.grid = raw.grid;
    volume.sourceType = raw.type;
    volume.series = raw.series;
    const std::size_t count = raw.grid.voxelCount();
    if (count == 0) return volume;

    double storedMin = std::numeric_limits<double>::infinity();
    double storedMax = -std::numeric_limits<double>::infinity();
    bool finite = true;
    // Integers in their own type (several times faster than through doubles), floats checked.
    const bool integer = withIntegerType(raw.type, [&](auto tag) {
        using T = decltype(tag);
        T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
        const std::uint8_t* data = raw.bytes.data();
        for (std::size_t i = 0; i < count; ++i) {
            const T v = detail::loadScalar<T>(data + i * sizeof(T));
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        storedMin = double(lo);
        storedMax = double(hi);
    });
    if (!integer)
        detail::forEachStored(raw, [&](std::size_t, double s) {
            if (!std::isfinite(s)) finite = false;
            storedMin = std::min(storedMin, s);
            storedMax = std::max(storedMax, s);
        });
    const double slope = raw.slope;
    const double intercept = raw.intercept;
    const double valueA = slope * storedMin + intercept;
    const double valueB = slope * storedMax + intercept;
    if (!finite || !std::isfinite(slope) || !std::isfinite(intercept) || !std::isfinite(valueA) ||
        !std::isfinite(valueB))
        throw Error(nameForErrors + ": contains NaN or Inf intensities");
    volume.minValue = std::min(valueA, valueB);
    volume.maxValue = std::max(valueA, valueB);
    volume.stored.resize(count);

    if (isIntegerType(raw.type) && storedMax - storedMin <= kStoredMax && slope != 0.0) {
        // Exact: stored values shift into [0, 65535]; a negative slope is folded in so that
        // `stored` still grows with intensity and scale stays positive.
        const bool negative = slope < 0.0;
        const double base = negative ? storedMax : storedMin;
        volume.scale = std::abs(slope);
        volume.offset = slope * base + intercept;
        withIntegerType(raw.type, [&](auto tag) {
            using T = decltype(tag);
            // |s - base| <= 65535: exact in 64-bit integers whatever T.
            const std::int64_t b = std::int64_t(base);
            const std::uint8_t* data = raw.bytes.data();
            std::uint16_t* out = volume.stored.data();
            for (std::size_t i = 0; i < count; ++i) {
                const std::int64_t v = std::int64_t(detail::loadScalar<T>(data + i * sizeof(T)));
                out[i] = std::uint16_t(negative ? b - v : v - b);
            }
        });
        return volume;
    }
    const double range = volume.maxValue - volume.minValue;
    if (!std::isfinite(range))
        throw Error(nameForErrors + ": intensities from " + detail::numberText(volume.minValue) +
                    " to " + detail::numberText(volume.maxValue) +
                    " span more than a double can hold");
    volume.offset = volume.minValue;
    const double toStored = kStoredMax / range;
    if (!std::isfinite(toStored)) {
        // Constant image, or a range too small to divide by (below 65535 / DBL_MAX): any
        // positive scale maps every voxel to stored 0.
        volume.scale = 1.0;
        std::fill(volume.stored.begin(), volume.stored.end(), std::uint16_t(0));
        return volume;
    }
    volume.scale = range / kStoredMax;
    detail::forEachStored(raw, [&](std::size_t i, double s) {
        const double t = std::round((slope * s + intercept - volume.minValue) * toStored);
        volume.stored[i] = std::uint16_t(std::clamp(t, 0.0, kStoredMax));
    });
    return volume;
}

Volume readVolume(const std::filesystem::path& path, int frame)
{
    return volumeFromRaw(readImage(path, frame), path.string());
}

} // namespace volclip::io
