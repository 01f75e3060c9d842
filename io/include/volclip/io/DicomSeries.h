#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace volclip::io {

/// One DICOM series of a folder (or the one of a single DICOM file), as `--series` picks it.
struct DicomSeries {
    /// 1-based place in listDicomSeries' order: what `--series N` takes.
    int number = 1;
    std::string uid;         // SeriesInstanceUID (0020,000E); empty when a file lacks it
    std::string description; // SeriesDescription (0008,103E), may be empty
    std::string modality;    // Modality (0008,0060): "MR", "CT", ...
    int seriesNumber = -1;   // SeriesNumber (0020,0011); -1 when absent
    int slices = 0;          // image files of the series
};

/// Whether `path` is read as DICOM by readImage: a folder, a file named *.dcm / *.dicom / *.ima,
/// or a file with the "DICM" marker at byte 128. Opens the file read-only; false when unreadable.
bool isDicomPath(const std::filesystem::path& path);

/// The image series of a DICOM folder (files directly in it, not in subfolders; files without
/// pixel data such as DICOMDIR skipped), ordered by SeriesNumber then UID; of a single DICOM
/// file, its series. Reads headers only. Throws volclip::Error naming the folder or file on bad
/// input, a folder without any DICOM image included.
std::vector<DicomSeries> listDicomSeries(const std::filesystem::path& path);

/// "1: 1.2.3.4 \"t1 sag\" (MR, 176 slices)": a series as messages and `volclip info` list it.
std::string describeSeries(const DicomSeries& series);

} // namespace volclip::io
