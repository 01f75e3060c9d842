#pragma once

// Test data: DICOM series written with GDCM (independent of volclip's reader), from a volume
// the test chooses, with the geometry given in volclip's RAS world.

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace volclip::test {

struct DicomSeriesSpec {
    std::string seriesUid = "1.2.826.0.1.3680043.9.7433.1.1";
    std::string description = "test series";
    std::string modality = "MR";
    int seriesNumber = 1;
    glm::ivec3 dims{0};
    /// RAS mm: columns 0 and 1 become ImageOrientationPatient and PixelSpacing, column 2 the
    /// step between slices, column 3 the first slice's ImagePositionPatient (all turned to LPS).
    glm::dmat4 worldFromVoxel{1.0};
    /// Stored values, x fastest, dims.x * dims.y * dims.z of them.
    std::vector<std::int16_t> stored;
    /// RescaleSlope and RescaleIntercept of each slice; one value: the same for all.
    std::vector<double> slopes{1.0};
    std::vector<double> intercepts{0.0};
    /// Slice k is written as file fileOfSlice[k] ("<prefix>NNN.dcm") with InstanceNumber
    /// fileOfSlice[k] + 1; empty: in order.
    std::vector<int> fileOfSlice;
};

/// Write the series into `folder` as one Explicit VR Little Endian file per slice; returns the
/// files, in slice order.
std::vector<std::filesystem::path> writeDicomSeries(const std::filesystem::path& folder,
                                                    const DicomSeriesSpec& spec,
                                                    const std::string& prefix = "slice");

/// A DS value that fits DICOM's 16 characters, with as many digits as fit.
std::string decimalString(double value);

} // namespace volclip::test
