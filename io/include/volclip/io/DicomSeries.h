#pragma once

#include "volclip/io/Image.h"

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace volclip::io {

/// One DICOM series of a folder tree (or the one of a single DICOM file), as `--series` picks
/// it. The patient and study are those of the series' first file.
struct DicomSeries {
    /// 1-based place in listDicomSeries' order, over the whole tree: what `--series N` takes.
    int number = 1;
    std::string uid;              // SeriesInstanceUID (0020,000E); empty when a file lacks it
    std::string description;      // SeriesDescription (0008,103E), may be empty
    std::string modality;         // Modality (0008,0060): "MR", "CT", ...
    int seriesNumber = -1;        // SeriesNumber (0020,0011); -1 when absent
    int slices = 0;               // image files of the series
    std::string patientName;      // PatientName (0010,0010), as in the file: "DOE^JANE"
    std::string patientId;        // PatientID (0010,0020)
    std::string studyUid;         // StudyInstanceUID (0020,000D)
    std::string studyDescription; // StudyDescription (0008,1030)
    std::string studyDate;        // StudyDate (0008,0020), as in the file: YYYYMMDD
    std::string seriesDate;       // SeriesDate (0008,0021), YYYYMMDD
    int columns = 0;              // Columns and Rows of the middle slice
    int rows = 0;
    /// Empty when the series loads as one volume; otherwise why it does not ("localizer
    /// (slices in 3 orientations)", "IM0004: image size 32x24 differs from IM0001's ...").
    std::string notVolume;
    /// The file of the middle slice, after ordering along the slice normal when every slice has
    /// a position: what dicomThumbnail shows.
    std::filesystem::path middleFile;
};

/// Whether `path` is read as DICOM by readImage: a folder, a file named *.dcm / *.dicom / *.ima,
/// or a file with the "DICM" marker at byte 128. Opens the file read-only; false when unreadable.
bool isDicomPath(const std::filesystem::path& path);

/// How far listDicomSeries has got, and whether to stop. Both are called on the thread that
/// called listDicomSeries, between batches of files.
struct DicomScanProgress {
    std::function<void(std::size_t done, std::size_t total)> report; // may be empty
    std::function<bool()> cancelled;                                 // may be empty
};

/// Thrown by listDicomSeries when progress.cancelled() turns true.
struct DicomScanCancelled {};

/// A file a scan looked at and could not read: damaged, cut short in its header, not DICOM
/// though named .dcm, or named by a DICOMDIR outside the DICOMDIR's folder.
struct UnreadableDicomFile {
    std::filesystem::path file; // as the scan reached it (below the folder, or as named)
    std::string message;        // why, on one line naming the file first, as an Error says it
};

/// Most files a folder scan looks at, and most folder levels below the scanned folder it
/// enters: `volclip info /` lists what the first 100 000 files hold rather than the machine.
inline constexpr std::size_t kMaxDicomScanFiles = 100000;
inline constexpr int kMaxDicomScanDepth = 10;

/// What scanDicomSeries found.
struct DicomScan {
    std::vector<DicomSeries> series;
    /// In the order the scan read them (sorted by path; a DICOMDIR's order).
    std::vector<UnreadableDicomFile> unreadable;
    /// Empty when the scan looked at everything; otherwise what it left out ("the scan stopped
    /// at 100000 files, its limit; ..."), one line.
    std::string stopped;
};

/// The image series of a DICOM folder tree, DICOMDIR or single file, and the files that could
/// not be read. A folder with a DICOMDIR at its top (or a DICOMDIR file given) is read as the
/// DICOMDIR says (the files of its IMAGE records only; Error naming the DICOMDIR when one of
/// them is missing; a file that resolves, after symlinks, outside the DICOMDIR's folder is not
/// opened and is listed as unreadable unless readLimits().allowOutsideData). Any other folder
/// is scanned with its subfolders, at most kMaxDicomScanFiles files and kMaxDicomScanDepth
/// levels, every file with a DICOM extension or the DICM marker read; symlinks that lead out of
/// the folder are not followed unless readLimits().allowOutsideData, nor are pseudo file systems
/// (/proc, /sys) entered. Files without pixel data are skipped; a damaged file is listed in
/// `unreadable` and the scan goes on. Ordered and numbered as listDicomSeries says. Reads
/// headers only, several files at a time. Throws volclip::Error naming the folder or file when
/// no series at all is found (with the first unreadable file's reason when there is one), or
/// when a single file given cannot be read; DicomScanCancelled when cancelled.
DicomScan scanDicomSeries(const std::filesystem::path& path,
                          const DicomScanProgress& progress = {});

/// The image series of a DICOM folder tree, or of a single DICOM file its series: those of
/// scanDicomSeries, without the files it could not read.
/// Ordered patient by patient (PatientName, then PatientID), study by study (StudyDate, then
/// StudyInstanceUID), then by SeriesNumber (absent last) and SeriesInstanceUID; numbered from 1
/// in that order. Series that are not one volume are listed with their reason (notVolume).
/// Throws as scanDicomSeries does.
std::vector<DicomSeries> listDicomSeries(const std::filesystem::path& path,
                                         const DicomScanProgress& progress = {});

/// "1: 1.2.3.4 \"t1 sag\" (MR, 176 slices)": a series as messages list it.
std::string describeSeries(const DicomSeries& series);

/// The series as `volclip info FOLDER` lists them, one line each, under their patient and
/// study:
///
///     Patient DOE^JANE (ID 12345)
///       Study 2024-03-01 "Brain MRI" (2 series)
///         1: MR "T1 sag" 176 slices, 256x256, 2024-03-01, UID 1.2.3
///         2: MR "localizer" 3 slices, 256x256, 2024-03-01, UID 1.2.4 - not one volume: localizer
///         (slices in 3 orientations)
///
/// Every line ends with '\n'. Patients and studies are grouped as they follow each other in
/// `list` (listDicomSeries' order keeps each together).
std::string describeSeriesTree(const std::vector<DicomSeries>& list);

/// The middle slice of a series as a grey RGBA picture windowed over its own min..max, at most
/// maxSide pixels on its longer side (aspect from PixelSpacing). Reads one file's pixels (of a
/// multi-frame file, its middle frame). Throws Error naming the file.
Image dicomThumbnail(const DicomSeries& series, int maxSide = 96);

} // namespace volclip::io
