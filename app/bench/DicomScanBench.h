#pragma once

#include <filesystem>
#include <string>

namespace volclip::app {

/// `volclip bench --dicom-scan FOLDER`: times io::listDicomSeries on a DICOM folder tree (with
/// or without a DICOMDIR) over a few runs, prints files, series, the first and the median run's
/// seconds and files per second and, when `jsonPath` is given, writes them as JSON.
int runDicomScanBench(const std::filesystem::path& folder, const std::string& jsonPath);

} // namespace volclip::app
