#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/RawImage.h"

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace volclip::io {

/// A scalar MR/CT volume. Voxels are kept as 16-bit normalized values (what the GPU samples);
/// intensity in scanner units = offset + scale * stored, stored in [0, 65535].
struct Volume {
    Grid grid;
    std::vector<std::uint16_t> stored;
    double scale = 1.0;
    double offset = 0.0;
    /// Minimum and maximum intensity in scanner units.
    double minValue = 0.0;
    double maxValue = 0.0;
    ScalarType sourceType = ScalarType::UInt16;
    /// FreeSurfer's c_ras of the volume read from an MGH/MGZ file (io::freeSurferCentreRas of
    /// its own grid), which places FreeSurfer surfaces without a volume-info footer; empty for
    /// other volumes.
    std::optional<glm::dvec3> surfaceCentreRas;
    /// Of a DICOM volume: its series, patient and study (names, IDs, dates, descriptions), for
    /// window titles and annotations.
    std::optional<DicomSeries> series;

    double intensity(std::uint16_t storedValue) const { return offset + scale * storedValue; }
    /// Intensity at a texture value t in [0, 1] (stored / 65535), as the GPU samples it.
    double intensityFromNormalized(double t) const { return offset + scale * 65535.0 * t; }
    /// Intensity below which `fraction` of the voxels lie (a histogram estimate).
    double percentile(double fraction) const;
};

/// Convert a raw image to a volume. Integer types with a range of at most 65 536 values are kept
/// exactly; wider ranges and floats are quantized linearly over their range. NaN/Inf -> Error.
Volume volumeFromRaw(const RawImage& raw, const std::string& nameForErrors);

/// readImage + volumeFromRaw.
Volume readVolume(const std::filesystem::path& path, int frame = 0);

} // namespace volclip::io
