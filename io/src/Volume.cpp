#include "volclip/io/Volume.h"

#include "ReaderSupport.h"

#include "volclip/io/Error.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace volclip::io {

namespace {

constexpr double kStoredMax = 65535.0;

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
    const std::size_t count = raw.grid.voxelCount();
    if (count == 0) return volume;

    double storedMin = std::numeric_limits<double>::infinity();
    double storedMax = -std::numeric_limits<double>::infinity();
    bool finite = true;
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
        detail::forEachStored(raw, [&](std::size_t i, double s) {
            volume.stored[i] = std::uint16_t(negative ? base - s : s - base);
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
