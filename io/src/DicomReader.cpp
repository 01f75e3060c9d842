// DICOM: single-frame greyscale images, one file or a folder tree (with or without a DICOMDIR)
// holding one or more series of one or more patients and studies. Geometry from
// ImagePositionPatient / ImageOrientationPatient / PixelSpacing, in LPS, converted to the project's
// RAS world. Headers, DICOMDIRs and uncompressed, deflated and RLE pixel data are read by volclip
// itself (DicomParser.h); JPEG and JPEG-LS frames go to GDCM's codecs on a pixel data element
// built in memory from the fragments the parser found, so that GDCM's file parser never reads a
// file, and JPEG 2000 frames to OpenJPEG, which GDCM's JPEG 2000 codec wraps.

#include "volclip/io/DicomSeries.h"

#include "volclip/core/Message.h"
#include "volclip/core/ParallelFor.h"
#include "volclip/io/ReadLimits.h"

#include "DicomParser.h"
#include "ReaderSupport.h"

#include <gdcmDataElement.h>
#include <gdcmFragment.h>
#include <gdcmJPEGCodec.h>
#include <gdcmJPEGLSCodec.h>
#include <gdcmPhotometricInterpretation.h>
#include <gdcmPixelFormat.h>
#include <gdcmSequenceOfFragments.h>
#include <gdcmTrace.h>

#include <glm/glm.hpp>
#include <openjpeg.h>

#include <sys/vfs.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <map>
#include <new>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>
#include <tuple>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

using detail::dicom::makeTag;
using detail::dicom::Tag;
using detail::dicom::Values;

/// The header fields volclip uses, of one file.
struct SliceHeader {
    fs::path path;
    std::string sopClass;
    std::string modality;
    std::string seriesUid;
    std::string seriesDescription;
    int seriesNumber = -1;
    std::string seriesDate;
    std::string patientName;
    std::string patientId;
    std::string studyUid;
    std::string studyDescription;
    std::string studyDate;
    int rows = 0;
    int columns = 0;
    int samplesPerPixel = 1;
    std::string photometric;
    int frames = 1;
    int bitsAllocated = 0;
    int bitsStored = 0;
    int highBit = 0;
    int pixelRepresentation = 0;
    std::optional<glm::dvec3> position;  // ImagePositionPatient, LPS mm
    std::optional<glm::dvec3> rowCosine; // first half of ImageOrientationPatient
    std::optional<glm::dvec3> columnCosine;
    std::optional<glm::dvec2> pixelSpacing; // (between rows, between columns), mm
    double sliceThickness = 0.0;
    double spacingBetweenSlices = 0.0;
    double slope = 1.0;
    double intercept = 0.0;
    /// Why the file's pixels are not read at all (RT Dose, float pixel data); empty for images
    /// that requireSupported judges.
    std::string unsupported;
};

/// GDCM's codecs report problems on std::cerr by default; volclip reports its own, on one line.
void silenceGdcm()
{
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
}

std::string stringValue(const Values& values, Tag tag)
{
    const auto found = values.find(tag);
    if (found == values.end() || found->second.sequence) return {};
    std::string text = found->second.bytes;
    // Values are padded to even length with a space (text) or NUL (UIDs).
    while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
    return detail::trim(text);
}

std::string tagName(Tag tag)
{
    return detail::dicom::tagText(tag);
}

/// The numbers of a DS or IS value ("1.5\\-2\\3e1"); Error naming the field when one is not a
/// finite number or the count is not `count` (0: any).
std::vector<double> numbersValue(const fs::path& path, const Values& values, Tag tag,
                                 const char* name, std::size_t count)
{
    const std::string text = stringValue(values, tag);
    std::vector<double> numbers;
    if (text.empty()) return numbers;
    std::size_t start = 0;
    for (;;) {
        const std::size_t end = std::min(text.find('\\', start), text.size());
        const std::string part = detail::trim(text.substr(start, end - start));
        double value = 0.0;
        // from_chars takes no leading '+', which DS allows.
        const char* first = part.data() + (!part.empty() && part[0] == '+' ? 1 : 0);
        const auto result = std::from_chars(first, part.data() + part.size(), value);
        if (part.empty() || result.ec != std::errc() || result.ptr != part.data() + part.size() ||
            !std::isfinite(value))
            detail::fail(path,
                         std::string("invalid ") + name + " " + tagName(tag) + " '" + text + "'");
        numbers.push_back(value);
        if (end == text.size()) break;
        start = end + 1;
    }
    if (count != 0 && numbers.size() != count)
        detail::fail(path, std::string(name) + " " + tagName(tag) + " has " +
                               std::to_string(numbers.size()) + " values, expected " +
                               std::to_string(count));
    return numbers;
}

std::optional<double> numberValue(const fs::path& path, const Values& values, Tag tag,
                                  const char* name)
{
    const auto numbers = numbersValue(path, values, tag, name, 0);
    if (numbers.empty()) return std::nullopt;
    if (numbers.size() != 1)
        detail::fail(path, std::string(name) + " " + tagName(tag) + " has " +
                               std::to_string(numbers.size()) + " values, expected 1");
    return numbers[0];
}

/// An IS value as an int; Error when it does not fit.
std::optional<int> integerValue(const fs::path& path, const Values& values, Tag tag,
                                const char* name)
{
    const std::optional<double> value = numberValue(path, values, tag, name);
    if (!value) return std::nullopt;
    if (!(std::abs(*value) < 2e9) || *value != std::floor(*value))
        detail::fail(path, std::string("invalid ") + name + " " + tagName(tag) + " " +
                               detail::numberText(*value));
    return int(*value);
}

/// A US value (Rows, BitsAllocated, ...), or `fallback` when the element is absent or empty;
/// Error naming the field when its value is not one 2-byte number (a 1-byte value, a sequence).
int unsignedShort(const fs::path& path, const Values& values, Tag tag, const char* name,
                  int fallback)
{
    const auto found = values.find(tag);
    if (found == values.end()) return fallback;
    const detail::dicom::Value& value = found->second;
    if (!value.sequence && value.bytes.empty()) return fallback;
    if (value.sequence || value.bytes.size() != 2)
        detail::fail(path, std::string("has no valid ") + name + " " + tagName(tag) +
                               " (expected one 2-byte unsigned value)");
    const auto byte = [&](std::size_t i) { return int(std::uint8_t(value.bytes[i])); };
    return value.bigEndian ? byte(0) << 8 | byte(1) : byte(0) | byte(1) << 8;
}

bool hasDicmMarker(const fs::path& path)
{
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) return false;
    char marker[4] = {};
    const bool found = std::fseek(file, 128, SEEK_SET) == 0 &&
                       std::fread(marker, 1, 4, file) == 4 &&
                       std::equal(marker, marker + 4, "DICM");
    std::fclose(file);
    return found;
}

bool hasDicomExtension(const fs::path& path)
{
    const std::string extension = detail::toLower(path.extension().string());
    return extension == ".dcm" || extension == ".dicom" || extension == ".ima";
}

/// A name of another image format: such a file (.nii, .nrrd, .mha, ...) is read as what its name
/// says, whatever its byte 128 holds.
bool hasOtherFormatName(const fs::path& path)
{
    static const std::set<std::string> others = {".nii",    ".nii.gz", ".hdr",  ".hdr.gz", ".img",
                                                 ".img.gz", ".nrrd",   ".nhdr", ".mha",    ".mhd",
                                                 ".raw",    ".gz",     ".mgz",  ".mgh"};
    return others.count(detail::lowerExtension(path)) > 0;
}

/// A DICOM name, or the DICM marker in a file whose name is not that of another image format.
bool mayBeDicomFile(const fs::path& path)
{
    if (hasDicomExtension(path)) return true;
    return !hasOtherFormatName(path) && hasDicmMarker(path);
}

/// The tags readHeader keeps, in tag order.
const detail::dicom::ParseRequest& headerRequest()
{
    static const detail::dicom::ParseRequest request = [] {
        detail::dicom::ParseRequest r;
        r.keep = {makeTag(0x0008, 0x0016), makeTag(0x0008, 0x0020), makeTag(0x0008, 0x0021),
                  makeTag(0x0008, 0x0060), makeTag(0x0008, 0x1030), makeTag(0x0008, 0x103e),
                  makeTag(0x0010, 0x0010), makeTag(0x0010, 0x0020), makeTag(0x0018, 0x0050),
                  makeTag(0x0018, 0x0088), makeTag(0x0020, 0x000d), makeTag(0x0020, 0x000e),
                  makeTag(0x0020, 0x0011), makeTag(0x0020, 0x0032), makeTag(0x0020, 0x0037),
                  makeTag(0x0028, 0x0002), makeTag(0x0028, 0x0004), makeTag(0x0028, 0x0008),
                  makeTag(0x0028, 0x0010), makeTag(0x0028, 0x0011), makeTag(0x0028, 0x0030),
                  makeTag(0x0028, 0x0100), makeTag(0x0028, 0x0101), makeTag(0x0028, 0x0102),
                  makeTag(0x0028, 0x0103), makeTag(0x0028, 0x1052), makeTag(0x0028, 0x1053)};
        // A scan reads headers only (in several threads): no deflated pixel data is inflated.
        r.headerOnly = true;
        return r;
    }();
    return request;
}

/// The header of one file, read up to the pixel data; nullopt for a DICOM file without pixel
/// data (DICOMDIR, structured reports). Error when the file is not readable DICOM.
std::optional<SliceHeader> readHeader(const fs::path& path)
{
    detail::requireRegularFile(path);
    const detail::dicom::DicomFile file = detail::dicom::parseDicomFile(path, headerRequest());
    const Values& ds = file.values;
    SliceHeader h;
    h.path = path;
    if (!file.pixelData.found) {
        // An image's header without its pixel data: the file ends before it.
        if (!file.floatPixelData && ds.count(makeTag(0x0028, 0x0010)) &&
            ds.count(makeTag(0x0028, 0x0011)))
            detail::fail(path, "damaged DICOM: no pixel data (7fe0,0010), though it has Rows and "
                               "Columns (cut short?)");
        if (!file.floatPixelData) return std::nullopt;
        h.unsupported = "float pixel data (7fe0,0008/0009) is not supported";
    }
    h.sopClass = stringValue(ds, makeTag(0x0008, 0x0016));
    // GDCM's image reader asserts (aborts) on pydicom's single-frame RT Dose files; a dose grid
    // is no MR or CT volume either.
    if (h.sopClass == "1.2.840.10008.5.1.4.1.1.481.2")
        h.unsupported = "RT Dose (SOP class 1.2.840.10008.5.1.4.1.1.481.2) is not supported: "
                        "MR, CT and other greyscale images are";
    h.modality = stringValue(ds, makeTag(0x0008, 0x0060));
    h.seriesUid = stringValue(ds, makeTag(0x0020, 0x000e));
    h.seriesDescription = stringValue(ds, makeTag(0x0008, 0x103e));
    h.seriesNumber = integerValue(path, ds, makeTag(0x0020, 0x0011), "SeriesNumber").value_or(-1);
    h.seriesDate = stringValue(ds, makeTag(0x0008, 0x0021));
    h.patientName = stringValue(ds, makeTag(0x0010, 0x0010));
    h.patientId = stringValue(ds, makeTag(0x0010, 0x0020));
    h.studyUid = stringValue(ds, makeTag(0x0020, 0x000d));
    h.studyDescription = stringValue(ds, makeTag(0x0008, 0x1030));
    h.studyDate = stringValue(ds, makeTag(0x0008, 0x0020));
    h.rows = unsignedShort(path, ds, makeTag(0x0028, 0x0010), "Rows", 0);
    h.columns = unsignedShort(path, ds, makeTag(0x0028, 0x0011), "Columns", 0);
    h.samplesPerPixel = unsignedShort(path, ds, makeTag(0x0028, 0x0002), "SamplesPerPixel", 1);
    h.photometric = stringValue(ds, makeTag(0x0028, 0x0004));
    h.frames = integerValue(path, ds, makeTag(0x0028, 0x0008), "NumberOfFrames").value_or(1);
    if (h.frames < 1) detail::fail(path, "invalid NumberOfFrames " + std::to_string(h.frames));
    h.bitsAllocated = unsignedShort(path, ds, makeTag(0x0028, 0x0100), "BitsAllocated", 0);
    h.bitsStored = unsignedShort(path, ds, makeTag(0x0028, 0x0101), "BitsStored", h.bitsAllocated);
    h.highBit = unsignedShort(path, ds, makeTag(0x0028, 0x0102), "HighBit", h.bitsStored - 1);
    h.pixelRepresentation =
        unsignedShort(path, ds, makeTag(0x0028, 0x0103), "PixelRepresentation", 0);
    const auto position =
        numbersValue(path, ds, makeTag(0x0020, 0x0032), "ImagePositionPatient", 3);
    if (!position.empty()) h.position = glm::dvec3(position[0], position[1], position[2]);
    const auto orientation =
        numbersValue(path, ds, makeTag(0x0020, 0x0037), "ImageOrientationPatient", 6);
    if (!orientation.empty()) {
        h.rowCosine = glm::dvec3(orientation[0], orientation[1], orientation[2]);
        h.columnCosine = glm::dvec3(orientation[3], orientation[4], orientation[5]);
    }
    const auto spacing = numbersValue(path, ds, makeTag(0x0028, 0x0030), "PixelSpacing", 2);
    if (!spacing.empty()) {
        if (!(spacing[0] > 0.0 && spacing[1] > 0.0))
            detail::fail(path, "invalid PixelSpacing " + detail::numberText(spacing[0]) + "\\" +
                                   detail::numberText(spacing[1]) + " (each must be positive)");
        h.pixelSpacing = glm::dvec2(spacing[0], spacing[1]);
    }
    h.sliceThickness =
        numberValue(path, ds, makeTag(0x0018, 0x0050), "SliceThickness").value_or(0.0);
    h.spacingBetweenSlices =
        numberValue(path, ds, makeTag(0x0018, 0x0088), "SpacingBetweenSlices").value_or(0.0);
    h.slope = numberValue(path, ds, makeTag(0x0028, 0x1053), "RescaleSlope").value_or(1.0);
    h.intercept = numberValue(path, ds, makeTag(0x0028, 0x1052), "RescaleIntercept").value_or(0.0);
    if (h.slope == 0.0) detail::fail(path, "invalid RescaleSlope 0");
    return h;
}

/// Enhanced (multi-frame) MR and CT storage keeps the geometry in functional groups.
bool isEnhancedStorage(const std::string& sopClass)
{
    static const std::set<std::string> kEnhanced = {
        "1.2.840.10008.5.1.4.1.1.2.1", // Enhanced CT
        "1.2.840.10008.5.1.4.1.1.2.2", // Legacy Converted Enhanced CT
        "1.2.840.10008.5.1.4.1.1.4.1", // Enhanced MR
        "1.2.840.10008.5.1.4.1.1.4.3", // Enhanced MR Color
        "1.2.840.10008.5.1.4.1.1.4.4", // Legacy Converted Enhanced MR
    };
    return kEnhanced.count(sopClass) > 0;
}

/// Why the slices of a series do not make one volume: `file` the slice at fault (empty: the
/// series as a whole), `problem` what is wrong with it. Thrown by the checks below and caught
/// by the scan, which lists the series with it, and by readDicom, which refuses the series.
struct SeriesRefusal {
    fs::path file;
    std::string problem;
};

[[noreturn]] void refuse(const fs::path& file, const std::string& problem)
{
    throw SeriesRefusal{file, problem};
}

/// What volclip can load: single-frame greyscale integer images.
void requireSupported(const SliceHeader& h)
{
    if (!h.unsupported.empty()) refuse(h.path, h.unsupported);
    if (isEnhancedStorage(h.sopClass))
        refuse(h.path, "enhanced multi-frame storage (SOP class " + h.sopClass +
                           ") is not supported; single-frame files of a series are");
    if (h.frames > 1)
        refuse(h.path,
               "multi-frame image (" + std::to_string(h.frames) +
                   " frames in one file) is not supported; single-frame files of a series are");
    if (h.samplesPerPixel != 1 ||
        (h.photometric != "MONOCHROME1" && h.photometric != "MONOCHROME2"))
        refuse(h.path, "colour image (PhotometricInterpretation " +
                           (h.photometric.empty() ? std::string("absent") : h.photometric) + ", " +
                           std::to_string(h.samplesPerPixel) +
                           " samples per pixel): only greyscale (MONOCHROME1/2) is supported");
    if (h.rows <= 0 || h.columns <= 0)
        refuse(h.path, "invalid image size " + std::to_string(h.columns) + "x" +
                           std::to_string(h.rows) + " (Columns x Rows)");
    if (h.bitsAllocated != 8 && h.bitsAllocated != 16 && h.bitsAllocated != 32)
        refuse(h.path, "unsupported BitsAllocated " + std::to_string(h.bitsAllocated) +
                           " (8, 16 or 32 are)");
    if (h.bitsStored < 1 || h.bitsStored > h.bitsAllocated || h.highBit != h.bitsStored - 1)
        refuse(h.path, "unsupported bit layout: BitsStored " + std::to_string(h.bitsStored) +
                           ", HighBit " + std::to_string(h.highBit) + " of BitsAllocated " +
                           std::to_string(h.bitsAllocated));
    if (h.pixelRepresentation != 0 && h.pixelRepresentation != 1)
        refuse(h.path, "invalid PixelRepresentation " + std::to_string(h.pixelRepresentation));
}

ScalarType storedType(const SliceHeader& h)
{
    const bool isSigned = h.pixelRepresentation == 1;
    switch (h.bitsAllocated) {
    case 8: return isSigned ? ScalarType::Int8 : ScalarType::UInt8;
    case 16: return isSigned ? ScalarType::Int16 : ScalarType::UInt16;
    default: return isSigned ? ScalarType::Int32 : ScalarType::UInt32;
    }
}

bool nearlyEqual(const glm::dvec3& a, const glm::dvec3& b, double tolerance)
{
    return glm::all(glm::lessThanEqual(glm::abs(a - b), glm::dvec3(tolerance)));
}

std::string mmText(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.4g mm", value);
    return text;
}

/// The slice normal of a header's ImageOrientationPatient (not normalised: it orders alike).
glm::dvec3 sliceNormal(const SliceHeader& h)
{
    return glm::cross(*h.rowCosine, *h.columnCosine);
}

/// Slices in order along the normal of the first one's orientation, whatever the file names and
/// instance numbers say, when every slice has a position and an orientation; otherwise as they
/// are (by path).
void orderSlices(std::vector<SliceHeader>& slices)
{
    const bool placed = std::all_of(slices.begin(), slices.end(),
                                    [](const SliceHeader& h) { return h.position && h.rowCosine; });
    if (slices.size() < 2 || !placed) return;
    const glm::dvec3 normal = sliceNormal(slices.front());
    std::stable_sort(slices.begin(), slices.end(), [&](const SliceHeader& a, const SliceHeader& b) {
        return glm::dot(*a.position, normal) < glm::dot(*b.position, normal);
    });
}

/// Slices in orientations that differ by more than 45 degrees, as a localizer (scout) series
/// has them: its three orthogonal planes. A smaller difference is a mixed series, which
/// requireConsistent names.
void refuseLocalizer(const std::vector<SliceHeader>& slices)
{
    std::vector<glm::dvec3> normals; // one per distinct orientation
    std::vector<const SliceHeader*> firsts;
    for (const SliceHeader& h : slices) {
        if (!h.rowCosine) continue;
        const bool known = std::any_of(firsts.begin(), firsts.end(), [&](const SliceHeader* f) {
            return nearlyEqual(*h.rowCosine, *f->rowCosine, 1e-4) &&
                   nearlyEqual(*h.columnCosine, *f->columnCosine, 1e-4);
        });
        if (known) continue;
        firsts.push_back(&h);
        const glm::dvec3 normal = sliceNormal(h);
        if (glm::length(normal) > 1e-6) normals.push_back(glm::normalize(normal));
    }
    for (std::size_t a = 0; a < normals.size(); ++a)
        for (std::size_t b = a + 1; b < normals.size(); ++b)
            if (std::abs(glm::dot(normals[a], normals[b])) < std::cos(glm::radians(45.0)))
                refuse({},
                       "localizer (slices in " + std::to_string(firsts.size()) + " orientations)");
}

/// Every slice alike in what makes one volume of them; SeriesRefusal naming the first that
/// differs.
void requireConsistent(const std::vector<SliceHeader>& slices)
{
    const SliceHeader& first = slices.front();
    for (const SliceHeader& h : slices) {
        const auto differs = [&](const std::string& what) {
            refuse(h.path, what + " differs from " + first.path.filename().string() +
                               "'s in the same series (mixed series?)");
        };
        if (h.rows != first.rows || h.columns != first.columns)
            differs("image size " + std::to_string(h.columns) + "x" + std::to_string(h.rows));
        if (h.bitsAllocated != first.bitsAllocated || h.bitsStored != first.bitsStored ||
            h.pixelRepresentation != first.pixelRepresentation)
            differs(std::string("pixel type ") + scalarTypeName(storedType(h)) + " (" +
                    std::to_string(h.bitsStored) + " bits stored)");
        if (slices.size() > 1) {
            if (!h.position || !h.rowCosine)
                refuse(h.path, "no ImagePositionPatient/ImageOrientationPatient: the slices of the "
                               "series cannot be ordered");
            if (!nearlyEqual(*h.rowCosine, *first.rowCosine, 1e-4) ||
                !nearlyEqual(*h.columnCosine, *first.columnCosine, 1e-4))
                differs("ImageOrientationPatient");
            if (h.pixelSpacing.has_value() != first.pixelSpacing.has_value() ||
                (h.pixelSpacing &&
                 glm::any(glm::greaterThan(glm::abs(*h.pixelSpacing - *first.pixelSpacing),
                                           glm::dvec2(1e-4)))))
                differs("PixelSpacing");
        }
    }
}

/// Whether the slices of a series, in orderSlices' order, make one volume: each loadable,
/// alike, at distinct, evenly spaced positions. Reads nothing but the headers; SeriesRefusal
/// when they do not.
void checkVolume(const std::vector<SliceHeader>& slices)
{
    for (const SliceHeader& h : slices) requireSupported(h);
    refuseLocalizer(slices);
    requireConsistent(slices);
    const SliceHeader& first = slices.front();
    glm::dvec3 normal(0.0, 0.0, 1.0);
    if (first.rowCosine) {
        const glm::dvec3 row = *first.rowCosine, column = *first.columnCosine;
        if (std::abs(glm::length(row) - 1.0) > 1e-3 || std::abs(glm::length(column) - 1.0) > 1e-3 ||
            std::abs(glm::dot(row, column)) > 1e-3)
            refuse(first.path, "ImageOrientationPatient is not two perpendicular unit vectors");
        normal = glm::normalize(glm::cross(row, column));
    }
    const std::size_t count = slices.size();
    if (count < 2) return;
    // requireConsistent made sure that each slice of several has a position.
    std::vector<glm::dvec3> gaps;
    for (std::size_t k = 1; k < count; ++k) {
        gaps.push_back(*slices[k].position - *slices[k - 1].position);
        if (glm::dot(gaps.back(), normal) < 1e-3)
            refuse(slices[k].path,
                   "at the same position as " + slices[k - 1].path.filename().string() +
                       " along the slice normal (duplicate slice, or several acquisitions in "
                       "one series)");
    }
    // The gap most slices have: the median; a missing slice shows as one gap twice as long.
    std::vector<glm::dvec3> sorted = gaps;
    std::sort(sorted.begin(), sorted.end(), [](const glm::dvec3& a, const glm::dvec3& b) {
        return glm::length(a) < glm::length(b);
    });
    const glm::dvec3 typical = sorted[sorted.size() / 2];
    // Positions are decimal strings of at most 16 characters: allow for their rounding.
    const double tolerance = std::max(0.01, 0.01 * glm::length(typical));
    for (std::size_t k = 1; k < count; ++k) {
        if (glm::length(gaps[k - 1] - typical) > tolerance)
            refuse({}, "slices are not evenly spaced: " + mmText(glm::length(gaps[k - 1])) +
                           " between " + slices[k - 1].path.filename().string() + " and " +
                           slices[k].path.filename().string() + ", " +
                           mmText(glm::length(typical)) +
                           " between most (missing slice?); not supported");
    }
}

/// A file's name as a tree's listing shows it: its path below the scanned folder.
std::string shownName(const fs::path& root, const fs::path& file)
{
    const fs::path relative = file.lexically_relative(root);
    return relative.empty() || *relative.begin() == ".." ? file.filename().string()
                                                         : relative.generic_string();
}

void reportProgress(const DicomScanProgress& progress, std::size_t done, std::size_t total)
{
    if (progress.report) progress.report(done, total);
}

void stopWhenCancelled(const DicomScanProgress& progress)
{
    if (progress.cancelled && progress.cancelled()) throw DicomScanCancelled{};
}

/// The files to read of a folder, and where they come from.
struct Candidates {
    std::vector<fs::path> files;
    fs::path dicomdir;      // the DICOMDIR that named the files; empty when scanned
    std::size_t others = 0; // files of another format's name, seen by the scan
    /// Files refused before being read (a DICOMDIR's file outside its folder).
    std::vector<UnreadableDicomFile> unreadable;
    std::string stopped; // DicomScan::stopped
};

/// A file named DICOMDIR (any case, as CDs write it) at the top of `folder`.
std::optional<fs::path> findDicomdir(const fs::path& folder)
{
    // A DICOMDIR that is a symlink out of the folder is not followed (it is not opened, and
    // nothing tells of it): the folder is scanned as one without a DICOMDIR.
    const auto usable = [&](const fs::path& path) {
        std::error_code error;
        if (!fs::is_regular_file(path, error)) return false;
        return readLimits().allowOutsideData ||
               fs::symlink_status(path, error).type() != fs::file_type::symlink ||
               detail::isInsideFolder(folder, path);
    };
    const fs::path exact = folder / "DICOMDIR";
    std::error_code error;
    if (fs::symlink_status(exact, error).type() != fs::file_type::not_found)
        return usable(exact) ? std::optional<fs::path>(exact) : std::nullopt;
    fs::directory_iterator it(folder, error);
    for (; !error && it != fs::directory_iterator(); it.increment(error))
        if (detail::toLower(it->path().filename().string()) == "dicomdir")
            return usable(it->path()) ? std::optional<fs::path>(it->path()) : std::nullopt;
    return std::nullopt;
}

/// Paths of a DICOMDIR's ReferencedFileIDs: components below the DICOMDIR's folder, matched
/// case-insensitively where the exact name does not exist (ISO 9660 CDs have upper-case names,
/// copies of them often lower-case ones). Lists each folder it has to look into once. Each
/// component must resolve, after symlinks, inside the DICOMDIR's folder before anything below
/// it is looked at (unless readLimits().allowOutsideData), so that nothing outside is opened,
/// listed or told about.
class FileIdResolver {
public:
    explicit FileIdResolver(fs::path root)
        : root_(std::move(root)),
          allowOutside_(readLimits().allowOutsideData), insideFolders_{root_}
    {
    }

    enum class Found { File, Missing, Outside };

    Found resolve(const std::vector<std::string>& components, fs::path& file)
    {
        fs::path at = root_;
        std::error_code error;
        for (const std::string& component : components) {
            if (!inside(at / component)) return Found::Outside;
            if (fs::exists(at / component, error)) {
                at /= component;
                continue;
            }
            const auto& names = listing(at);
            const auto it = names.find(detail::toLower(component));
            if (it == names.end()) return Found::Missing;
            if (!inside(at / it->second)) return Found::Outside;
            at /= it->second;
        }
        if (!fs::is_regular_file(at, error)) return Found::Missing;
        file = at;
        return Found::File;
    }

private:
    /// Folders already found inside are not resolved again: a DICOMDIR names thousands of
    /// files in a few folders.
    bool inside(const fs::path& path)
    {
        if (allowOutside_ || insideFolders_.count(path)) return true;
        // What is not a symlink lies where its folder does: one lstat, not two realpaths.
        std::error_code linkError;
        if (insideFolders_.count(path.parent_path()) && !fs::is_symlink(path, linkError) &&
            !linkError) {
            if (fs::is_directory(path, linkError)) insideFolders_.insert(path);
            return true;
        }
        if (!detail::isInsideFolder(root_, path)) return false;
        std::error_code error;
        if (fs::is_directory(path, error)) insideFolders_.insert(path);
        return true;
    }

    const std::map<std::string, std::string>& listing(const fs::path& folder)
    {
        const auto found = listings_.find(folder);
        if (found != listings_.end()) return found->second;
        std::map<std::string, std::string>& names = listings_[folder];
        std::error_code error;
        fs::directory_iterator it(folder, error);
        for (; !error && it != fs::directory_iterator(); it.increment(error)) {
            const std::string name = it->path().filename().string();
            names.emplace(detail::toLower(name), name);
        }
        return names;
    }

    fs::path root_;
    bool allowOutside_;
    std::set<fs::path> insideFolders_;
    std::map<fs::path, std::map<std::string, std::string>> listings_;
};

constexpr Tag kDirectoryRecordSequence = makeTag(0x0004, 0x1220);
constexpr Tag kDirectoryRecordType = makeTag(0x0004, 0x1430);
constexpr Tag kReferencedFileId = makeTag(0x0004, 0x1500);

/// The image files a DICOMDIR names: the ReferencedFileID (0004,1500) of each IMAGE record of
/// its DirectoryRecordSequence (0004,1220), in the DICOMDIR's order, into `candidates`; one
/// outside the DICOMDIR's folder into candidates.unreadable. Error naming the DICOMDIR when it
/// cannot be read or a file it names does not exist.
void dicomdirFiles(const fs::path& dicomdir, Candidates& candidates)
{
    detail::requireRegularFile(dicomdir);
    detail::dicom::ParseRequest request;
    request.keep = {kDirectoryRecordSequence};
    request.itemsOf = kDirectoryRecordSequence;
    request.keepInItems = {kDirectoryRecordType, kReferencedFileId};
    const detail::dicom::DicomFile file = detail::dicom::parseDicomFile(dicomdir, request);
    const auto records = file.values.find(kDirectoryRecordSequence);
    if (records == file.values.end())
        detail::fail(dicomdir, "a DICOMDIR without DirectoryRecordSequence (0004,1220)");
    if (!records->second.sequence)
        detail::fail(dicomdir, "DirectoryRecordSequence (0004,1220) is not a sequence");
    // A bare "DICOMDIR" lies in the current folder.
    const fs::path folder = dicomdir.has_parent_path() ? dicomdir.parent_path() : fs::path(".");
    FileIdResolver resolver(folder);
    std::vector<fs::path>& files = candidates.files;
    std::set<fs::path> seen;
    std::size_t missing = 0;
    std::string firstMissing;
    for (const Values& record : file.items) {
        if (stringValue(record, kDirectoryRecordType) != "IMAGE") continue;
        const std::string id = stringValue(record, kReferencedFileId);
        if (id.empty()) continue;
        std::vector<std::string> components;
        for (std::size_t start = 0;;) {
            const std::size_t end = std::min(id.find('\\', start), id.size());
            components.push_back(detail::trim(id.substr(start, end - start)));
            if (end == id.size()) break;
            start = end + 1;
        }
        fs::path named = folder;
        for (const std::string& component : components) {
            if (component.empty() || component == "." || component == ".." ||
                component.find('/') != std::string::npos ||
                component.find('\0') != std::string::npos)
                detail::fail(dicomdir, "invalid ReferencedFileID (0004,1500) '" + id + "'");
            named /= component;
        }
        fs::path found;
        switch (resolver.resolve(components, found)) {
        case FileIdResolver::Found::File:
            if (seen.insert(found).second) files.push_back(found);
            break;
        case FileIdResolver::Found::Missing:
            if (missing++ == 0) firstMissing = id;
            break;
        case FileIdResolver::Found::Outside:
            // Said of the DICOMDIR and the ID as it gives it: nothing of what lies outside.
            candidates.unreadable.push_back(
                {named, detail::displayName(dicomdir) + ": ReferencedFileID '" + id +
                            "' lies outside the DICOMDIR's folder (refused without opening it; "
                            "--allow-outside-data or allow_outside_data=True permits it)"});
            break;
        }
    }
    if (missing > 0)
        detail::fail(dicomdir,
                     (missing == 1 ? std::string("names a file that does not exist: ")
                                   : "names " + std::to_string(missing) +
                                         " files that do not exist, the first ") +
                         firstMissing + " (" + std::to_string(missing) + " of " +
                         std::to_string(missing + files.size() + candidates.unreadable.size()) +
                         " image files it names)");
    if (files.empty() && candidates.unreadable.empty())
        detail::fail(dicomdir, "a DICOMDIR that names no image (IMAGE record)");
}

/// Pseudo file systems a scan does not enter: their files are the kernel's state, not data, and
/// reading some of them blocks (statfs(2) f_type magic numbers, linux/magic.h).
bool isPseudoFileSystem(const fs::path& folder)
{
    struct statfs info {};
    if (statfs(folder.c_str(), &info) != 0) return false;
    switch (static_cast<unsigned long>(info.f_type)) {
    case 0x9fa0ul:     // proc
    case 0x62656572ul: // sysfs
    case 0x64626720ul: // debugfs
    case 0x74726163ul: // tracefs
    case 0x73636673ul: // securityfs
    case 0x27e0ebul:   // cgroup
    case 0x63677270ul: // cgroup2
    case 0xcafe4a11ul: // bpf
    case 0x6165676cul: // pstore
    case 0x62656570ul: // configfs
    case 0x1cd1ul:     // devpts
    case 0x0187ul:     // autofs (entering mounts what it stands for)
    case 0x19800202ul: // mqueue
    case 0x42494e4dul: // binfmt_misc
    case 0xde5e81e4ul: // efivarfs
        return true;
    default: return false;
    }
}

/// Every regular file of `root` and its subfolders into `candidates` (those named as another
/// image format only counted), in path order: at most kMaxDicomScanFiles files, folders at
/// most kMaxDicomScanDepth levels below `root`. Symlinks are followed only where they resolve
/// inside `root` (unless readLimits().allowOutsideData); a file or folder reached twice (through
/// a symlink) is read once.
void scanFolder(const fs::path& root, const DicomScanProgress& progress, Candidates& candidates)
{
    const bool allowOutside = readLimits().allowOutsideData;
    std::error_code error;
    struct Folder {
        fs::path path;
        fs::path canonical;
        int depth = 0;
    };
    const fs::path rootCanonical = fs::weakly_canonical(root, error);
    std::vector<Folder> pending = {{root, error ? root : rootCanonical, 0}};
    std::set<fs::path> entered = {pending.front().canonical};
    std::vector<std::pair<fs::path, fs::path>> files; // path, canonical
    bool tooMany = false, tooDeep = false;
    std::size_t seen = 0;
    while (!pending.empty() && !tooMany) {
        const Folder folder = std::move(pending.back());
        pending.pop_back();
        fs::directory_iterator it(folder.path, fs::directory_options::skip_permission_denied,
                                  error);
        if (error) {
            if (folder.depth == 0) detail::fail(root, "cannot list the folder: " + error.message());
            error.clear();
            continue;
        }
        // increment(error), not a range-for: the iterator's operator++ throws on a failed read.
        for (; it != fs::directory_iterator(); it.increment(error)) {
            if (error) break;
            if (++seen % 1024 == 0) stopWhenCancelled(progress);
            const fs::directory_entry& entry = *it;
            const bool link = entry.is_symlink(error);
            fs::path canonical = folder.canonical / entry.path().filename();
            if (link) {
                // Not followed out of the folder: neither read nor looked at (no message says
                // whether what it points to exists).
                if (!allowOutside && !detail::isInsideFolder(root, entry.path())) continue;
                canonical = fs::weakly_canonical(entry.path(), error);
                if (error) {
                    error.clear();
                    continue;
                }
            }
            if (entry.is_directory(error)) {
                if (folder.depth + 1 > kMaxDicomScanDepth) {
                    tooDeep = true;
                    continue;
                }
                if (isPseudoFileSystem(entry.path()) || !entered.insert(canonical).second) continue;
                pending.push_back({entry.path(), canonical, folder.depth + 1});
                continue;
            }
            error.clear();
            if (!entry.is_regular_file(error)) continue;
            if (files.size() + candidates.others >= kMaxDicomScanFiles) {
                tooMany = true;
                break;
            }
            if (hasOtherFormatName(entry.path()))
                ++candidates.others;
            else
                files.emplace_back(entry.path(), canonical);
        }
        if (error && folder.depth == 0)
            detail::fail(root, "cannot list the folder: " + error.message());
        error.clear();
    }
    std::sort(files.begin(), files.end());
    std::set<fs::path> read;
    for (auto& [path, canonical] : files)
        if (read.insert(canonical).second) candidates.files.push_back(std::move(path));
    if (tooMany)
        candidates.stopped = "the scan stopped at " + std::to_string(kMaxDicomScanFiles) +
                             " files (its limit); the rest of the folder was not looked at";
    if (tooDeep)
        candidates.stopped += std::string(tooMany ? "; " : "") + "folders more than " +
                              std::to_string(kMaxDicomScanDepth) +
                              " levels below it were not scanned";
}

/// The files of `path` to read: of a folder with a DICOMDIR at its top, those it names; of any
/// other folder, every regular file in it and its subfolders but those named as another image
/// format (whether they are DICOM, the DICM marker decides as they are read); of a file, the
/// file itself (of a DICOMDIR, the files it names).
Candidates candidateFiles(const fs::path& path, const DicomScanProgress& progress)
{
    Candidates candidates;
    std::error_code error;
    if (!fs::is_directory(path, error)) {
        if (detail::toLower(path.filename().string()) == "dicomdir" &&
            fs::is_regular_file(path, error)) {
            candidates.dicomdir = path;
            dicomdirFiles(path, candidates);
        } else {
            candidates.files = {path};
        }
        return candidates;
    }
    if (const std::optional<fs::path> dicomdir = findDicomdir(path)) {
        candidates.dicomdir = *dicomdir;
        dicomdirFiles(*dicomdir, candidates);
        return candidates;
    }
    scanFolder(path, progress, candidates);
    return candidates;
}

struct SeriesFiles {
    DicomSeries info;
    std::vector<SliceHeader> slices;
    std::optional<SeriesRefusal> refusal; // why the slices are not one volume
};

/// What reading one candidate gave.
struct ScannedFile {
    enum class Kind { NotDicom, NoPixels, Image, Unreadable } kind = Kind::NotDicom;
    std::optional<SliceHeader> header;
    std::string refusal;      // Unreadable: the Error's message
    std::exception_ptr error; // anything else that went wrong (out of memory)
};

/// The headers of `files`, several at a time; progress reported and cancellation checked on
/// this thread between batches. A file that is not readable DICOM is Kind::Unreadable; any
/// other failure is rethrown (the first, in `files`' order).
std::vector<ScannedFile> readHeaders(const std::vector<fs::path>& files, bool markerDecides,
                                     const DicomScanProgress& progress)
{
    std::vector<ScannedFile> scanned(files.size());
    // The workers read under the limits of the thread that scans (a Python call's own).
    const ReadLimits limits = readLimits();
    // Batches keep the callbacks on the caller's thread and a cancel prompt (a batch of small
    // files takes some tens of milliseconds).
    constexpr std::size_t kBatch = 64;
    reportProgress(progress, 0, files.size());
    for (std::size_t begin = 0; begin < files.size(); begin += kBatch) {
        stopWhenCancelled(progress);
        const std::size_t end = std::min(files.size(), begin + kBatch);
        parallelForChunks(int(end - begin), 4, [&](int from, int to) {
            const ScopedReadLimits scoped(limits);
            for (int i = from; i < to; ++i) {
                const fs::path& file = files[begin + std::size_t(i)];
                ScannedFile& out = scanned[begin + std::size_t(i)];
                try {
                    if (markerDecides && !hasDicomExtension(file) && !hasDicmMarker(file)) continue;
                    out.header = readHeader(file);
                    out.kind = out.header ? ScannedFile::Kind::Image : ScannedFile::Kind::NoPixels;
                } catch (const Error& e) {
                    out.kind = ScannedFile::Kind::Unreadable;
                    out.refusal = e.what();
                } catch (...) {
                    out.error = std::current_exception();
                }
            }
        });
        for (std::size_t i = begin; i < end; ++i)
            if (scanned[i].error) std::rethrow_exception(scanned[i].error);
        reportProgress(progress, end, files.size());
    }
    return scanned;
}

/// What scanSeries found: DicomScan with the headers of each series.
struct SeriesScan {
    std::vector<SeriesFiles> list;
    std::vector<UnreadableDicomFile> unreadable;
    std::string stopped;
};

/// "3 files could not be read, the first: MESSAGE".
std::string unreadableText(const std::vector<UnreadableDicomFile>& unreadable)
{
    const std::size_t count = unreadable.size();
    return (count == 1 ? std::string("1 file could not be read: ")
                       : std::to_string(count) + " files could not be read, the first: ") +
           unreadable.front().message;
}

SeriesScan scanSeries(const fs::path& path, const DicomScanProgress& progress = {})
{
    Candidates candidates = candidateFiles(path, progress);
    std::error_code error;
    const bool isFolder = fs::is_directory(path, error);
    const bool oneFile = !isFolder && candidates.dicomdir.empty();
    // A folder's files are DICOM by their marker (or name); a file given, or named by a
    // DICOMDIR, is read as DICOM whatever its name.
    std::vector<ScannedFile> scanned =
        readHeaders(candidates.files, isFolder && candidates.dicomdir.empty(), progress);
    SeriesScan result;
    result.unreadable = std::move(candidates.unreadable);
    result.stopped = candidates.stopped;
    std::map<std::string, SeriesFiles> byUid;
    std::size_t withoutPixels = 0;
    std::size_t others = candidates.others;
    for (std::size_t i = 0; i < scanned.size(); ++i) {
        ScannedFile& file = scanned[i];
        if (file.kind == ScannedFile::Kind::NotDicom) ++others;
        if (file.kind == ScannedFile::Kind::NoPixels) ++withoutPixels;
        if (file.kind == ScannedFile::Kind::Unreadable) {
            // One file given: its own refusal, as it has always been.
            if (oneFile) throw Error(file.refusal);
            result.unreadable.push_back({candidates.files[i], file.refusal});
        }
        if (!file.header) continue;
        const SliceHeader& header = *file.header;
        SeriesFiles& series = byUid[header.seriesUid];
        if (series.slices.empty()) {
            DicomSeries& info = series.info;
            info.uid = header.seriesUid;
            info.description = header.seriesDescription;
            info.modality = header.modality;
            info.seriesNumber = header.seriesNumber;
            info.patientName = header.patientName;
            info.patientId = header.patientId;
            info.studyUid = header.studyUid;
            info.studyDescription = header.studyDescription;
            info.studyDate = header.studyDate;
            info.seriesDate = header.seriesDate;
        }
        series.slices.push_back(std::move(*file.header));
    }
    if (byUid.empty()) {
        const std::string stopped = result.stopped.empty() ? "" : "; " + result.stopped;
        if (oneFile) detail::fail(path, "DICOM file without pixel data (not an image)");
        if (!result.unreadable.empty())
            detail::fail(candidates.dicomdir.empty() ? path : candidates.dicomdir,
                         std::string(candidates.dicomdir.empty() ? "a directory" : "a DICOMDIR") +
                             " without readable DICOM images (" +
                             unreadableText(result.unreadable) + ")" + stopped);
        if (!candidates.dicomdir.empty())
            detail::fail(candidates.dicomdir, "the DICOMDIR names no DICOM image (" +
                                                  std::to_string(withoutPixels) +
                                                  " of its files have no pixel data)");
        if (withoutPixels == 0)
            detail::fail(path, "a directory without DICOM files (" + std::to_string(others) +
                                   " other files; DICOM files have the DICM marker or a .dcm "
                                   "name)" +
                                   stopped);
        detail::fail(path, "a directory without DICOM images (" + std::to_string(withoutPixels) +
                               " DICOM files without pixel data)" + stopped);
    }
    const fs::path root = isFolder ? path : path.parent_path();
    std::vector<SeriesFiles>& list = result.list;
    for (auto& [uid, series] : byUid) {
        orderSlices(series.slices);
        try {
            checkVolume(series.slices);
        } catch (const SeriesRefusal& refusal) {
            series.info.notVolume =
                (refusal.file.empty() ? std::string() : shownName(root, refusal.file) + ": ") +
                refusal.problem;
            series.refusal = refusal;
        }
        const SliceHeader& middle = series.slices[series.slices.size() / 2];
        series.info.slices = int(series.slices.size());
        series.info.middleFile = middle.path;
        series.info.columns = middle.columns;
        series.info.rows = middle.rows;
        list.push_back(std::move(series));
    }
    // byUid gave them in UID order; absent series numbers last.
    std::stable_sort(list.begin(), list.end(), [](const SeriesFiles& a, const SeriesFiles& b) {
        const auto key = [](const SeriesFiles& s) {
            const DicomSeries& i = s.info;
            return std::tie(i.patientName, i.patientId, i.studyDate, i.studyUid);
        };
        const auto number = [](const SeriesFiles& s) {
            return s.info.seriesNumber < 0 ? INT32_MAX : s.info.seriesNumber;
        };
        if (key(a) != key(b)) return key(a) < key(b);
        return number(a) < number(b);
    });
    for (std::size_t i = 0; i < list.size(); ++i) list[i].info.number = int(i) + 1;
    return result;
}

std::string seriesListText(const std::vector<SeriesFiles>& list)
{
    std::string text;
    for (const SeriesFiles& series : list)
        text += (text.empty() ? "" : "; ") + describeSeries(series.info);
    return text;
}

SeriesFiles& chooseSeries(const fs::path& path, std::vector<SeriesFiles>& list,
                          const std::string& choice)
{
    const std::size_t count = list.size();
    if (choice.empty()) {
        if (count == 1) return list.front();
        detail::fail(path, std::to_string(count) +
                               " DICOM series here, choose one with --series N or --series UID: " +
                               seriesListText(list));
    }
    const bool isNumber =
        std::all_of(choice.begin(), choice.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (isNumber) {
        const std::size_t n = choice.size() <= 9 ? std::size_t(std::stoul(choice)) : 0;
        if (n < 1 || n > count)
            detail::fail(path, "series " + choice + " asked for, there " +
                                   (count == 1 ? "is 1" : "are " + std::to_string(count)) +
                                   " (numbered from 1): " + seriesListText(list));
        return list[n - 1];
    }
    for (SeriesFiles& series : list)
        if (series.info.uid == choice) return series;
    detail::fail(path, "no series with UID " + choice + " here: " + seriesListText(list));
}

/// How a transfer syntax stores its pixel data (PS3.5 §8, Annex A; PS3.6 Annex A).
enum class PixelCoding { Native, Rle, Jpeg, JpegLs, Jpeg2000, Other };

PixelCoding pixelCoding(const std::string& syntax)
{
    namespace dicom = detail::dicom;
    if (syntax == dicom::kImplicitVrLittleEndian || syntax == dicom::kExplicitVrLittleEndian ||
        syntax == dicom::kExplicitVrBigEndian || syntax == dicom::kDeflatedExplicitVrLittleEndian)
        return PixelCoding::Native;
    if (syntax == "1.2.840.10008.1.2.5") return PixelCoding::Rle;
    // JPEG baseline, extended (and the retired processes GDCM's JPEG codec takes), lossless.
    static const std::set<std::string> kJpeg = {"1.2.840.10008.1.2.4.50", "1.2.840.10008.1.2.4.51",
                                                "1.2.840.10008.1.2.4.52", "1.2.840.10008.1.2.4.53",
                                                "1.2.840.10008.1.2.4.55", "1.2.840.10008.1.2.4.57",
                                                "1.2.840.10008.1.2.4.70"};
    if (kJpeg.count(syntax)) return PixelCoding::Jpeg;
    if (syntax == "1.2.840.10008.1.2.4.80" || syntax == "1.2.840.10008.1.2.4.81")
        return PixelCoding::JpegLs;
    if (syntax == "1.2.840.10008.1.2.4.90" || syntax == "1.2.840.10008.1.2.4.91")
        return PixelCoding::Jpeg2000;
    return PixelCoding::Other;
}

const char* codingName(PixelCoding coding)
{
    switch (coding) {
    case PixelCoding::Rle: return "RLE";
    case PixelCoding::Jpeg: return "JPEG";
    case PixelCoding::JpegLs: return "JPEG-LS";
    case PixelCoding::Jpeg2000: return "JPEG 2000";
    default: return "uncompressed";
    }
}

std::string geometryText(const SliceHeader& h)
{
    return std::to_string(h.columns) + "x" + std::to_string(h.rows) + ", " +
           std::to_string(h.bitsAllocated) + " bits";
}

/// Native pixel data cut short (the parser leaves it to this check): the file holds fewer
/// bytes of the value than the image needs.
void requireWholePixelData(const fs::path& path, const detail::dicom::PixelDataPlace& place,
                           std::uint64_t bytes)
{
    if (place.available < std::min(place.value.length, bytes))
        detail::fail(path, "truncated: expected " + std::to_string(bytes) +
                               " bytes of pixel data, got " + std::to_string(place.available));
}

/// Uncompressed pixel data (checked by openPixels): the value's first `bytes` bytes, little
/// endian in `destination`.
void readNativePixels(const SliceHeader& h, const detail::dicom::DicomFile& file,
                      std::uint8_t* destination, std::size_t bytes)
{
    const detail::dicom::PixelDataPlace& place = file.pixelData;
    const std::vector<std::uint8_t> data =
        detail::dicom::readRange(h.path, file, place.value, bytes);
    std::memcpy(destination, data.data(), bytes);
    if (!file.bigEndian) return;
    // Big endian (PS3.5 §A.3): each 16- or 32-bit value swapped; 8-bit values in OW words
    // swapped in pairs, in OB not at all.
    const std::size_t size =
        h.bitsAllocated == 8 ? (place.vr == "OW" ? 2 : 1) : std::size_t(h.bitsAllocated / 8);
    for (std::size_t i = 0; size > 1 && i + size <= bytes; i += size)
        std::reverse(destination + i, destination + i + size);
}

/// The compressed frames of encapsulated pixel data, each its fragments joined (PS3.5 §A.4: a
/// frame may span fragments; which fragments start a frame, one fragment per frame or the basic
/// offset table says).
std::vector<std::vector<std::uint8_t>> encapsulatedFrames(const SliceHeader& h,
                                                          const detail::dicom::DicomFile& file)
{
    const detail::dicom::PixelDataPlace& place = file.pixelData;
    const auto& fragments = place.fragments;
    const std::size_t frames = std::size_t(h.frames);
    if (fragments.empty()) detail::fail(h.path, "encapsulated pixel data without fragments");
    // Fragment f belongs to frame starts[k] <= f < starts[k + 1].
    std::vector<std::size_t> starts;
    if (frames == 1) {
        starts = {0};
    } else if (fragments.size() == frames) {
        for (std::size_t k = 0; k < frames; ++k) starts.push_back(k);
    } else if (place.offsetTable.length == 4 * frames) {
        // Offsets from the first fragment's item tag to each frame's first item tag.
        const std::vector<std::uint8_t> table =
            detail::dicom::readRange(h.path, file, place.offsetTable, place.offsetTable.length);
        const std::uint64_t base = fragments.front().offset - 8;
        std::size_t f = 0;
        for (std::size_t k = 0; k < frames; ++k) {
            const std::uint64_t offset = std::uint64_t(table[4 * k]) | table[4 * k + 1] << 8 |
                                         table[4 * k + 2] << 16 |
                                         std::uint64_t(table[4 * k + 3]) << 24;
            while (f < fragments.size() && fragments[f].offset - 8 - base < offset) ++f;
            if (f == fragments.size() || fragments[f].offset - 8 - base != offset ||
                (!starts.empty() && f <= starts.back()))
                detail::fail(h.path, "the basic offset table's entry " + std::to_string(k) +
                                         " is not where a fragment starts");
            starts.push_back(f);
        }
        if (starts.front() != 0)
            detail::fail(h.path, "the basic offset table does not start at the first fragment");
    } else {
        detail::fail(h.path, std::to_string(fragments.size()) + " fragments for " +
                                 std::to_string(frames) +
                                 " frames and no basic offset table to tell them apart");
    }
    // One read of the fragments' span: they lie one after another.
    const std::uint64_t first = fragments.front().offset;
    const std::uint64_t last = fragments.back().offset + fragments.back().length;
    const std::vector<std::uint8_t> span =
        detail::dicom::readRange(h.path, file, {first, last - first}, last - first);
    std::vector<std::vector<std::uint8_t>> out(frames);
    for (std::size_t k = 0; k < frames; ++k) {
        const std::size_t end = k + 1 < frames ? starts[k + 1] : fragments.size();
        for (std::size_t f = starts[k]; f < end; ++f) {
            const auto from = span.begin() + std::ptrdiff_t(fragments[f].offset - first);
            out[k].insert(out[k].end(), from, from + std::ptrdiff_t(fragments[f].length));
        }
    }
    return out;
}

std::uint32_t littleUint32(const std::vector<std::uint8_t>& bytes, std::size_t at)
{
    return std::uint32_t(bytes[at]) | std::uint32_t(bytes[at + 1]) << 8 |
           std::uint32_t(bytes[at + 2]) << 16 | std::uint32_t(bytes[at + 3]) << 24;
}

/// RLE Lossless (PS3.5 Annex G): per frame a 64-byte header (the number of segments and their
/// offsets, G.5), then one PackBits segment per byte of a sample, most significant first (G.2).
void decodeRle(const SliceHeader& h, const std::vector<std::vector<std::uint8_t>>& frames,
               std::uint8_t* destination, std::size_t bytes)
{
    const std::size_t pixels = std::size_t(h.columns) * std::size_t(h.rows);
    const std::size_t sampleBytes = std::size_t(h.bitsAllocated / 8);
    const std::size_t frameBytes = pixels * sampleBytes;
    for (std::size_t k = 0; k < frames.size() && (k + 1) * frameBytes <= bytes; ++k) {
        const std::vector<std::uint8_t>& data = frames[k];
        const std::string frame = frames.size() > 1 ? " of frame " + std::to_string(k) : "";
        if (data.size() < 64)
            detail::fail(h.path, "RLE data" + frame + " shorter than its 64-byte header");
        const std::uint32_t segments = littleUint32(data, 0);
        if (segments != sampleBytes)
            detail::fail(h.path, "RLE data" + frame + " in " + std::to_string(segments) +
                                     " segments, BitsAllocated " + std::to_string(h.bitsAllocated) +
                                     " needs " + std::to_string(sampleBytes));
        std::uint8_t* out = destination + k * frameBytes;
        for (std::size_t s = 0; s < segments; ++s) {
            const std::uint64_t start = littleUint32(data, 4 + 4 * s);
            const std::uint64_t end =
                s + 1 < segments ? littleUint32(data, 8 + 4 * s) : data.size();
            if (start < 64 || start > end || end > data.size())
                detail::fail(h.path, "RLE segment " + std::to_string(s + 1) + frame +
                                         " lies outside its data (offset " + std::to_string(start) +
                                         ")");
            // The most significant byte's segment comes first; volclip's samples are little
            // endian.
            const std::size_t byte = sampleBytes - 1 - s;
            std::size_t pixel = 0;
            std::uint64_t at = start;
            // PackBits (G.3.1): n in 0..127 copies the next n + 1 bytes, -127..-1 repeats the
            // next byte 1 - n times, -128 does nothing.
            while (pixel < pixels && at < end) {
                const int n = int(std::int8_t(data[at++]));
                if (n >= 0) {
                    const std::size_t count = std::size_t(n) + 1;
                    if (at + count > end)
                        detail::fail(h.path, "RLE segment " + std::to_string(s + 1) + frame +
                                                 " is cut short");
                    for (std::size_t i = 0; i < count && pixel < pixels; ++i)
                        out[sampleBytes * pixel++ + byte] = data[at + i];
                    at += count;
                } else if (n != -128) {
                    if (at >= end) break;
                    const std::uint8_t value = data[at++];
                    for (int i = 0; i < 1 - n && pixel < pixels; ++i)
                        out[sampleBytes * pixel++ + byte] = value;
                }
            }
            if (pixel < pixels)
                detail::fail(h.path, "RLE segment " + std::to_string(s + 1) + frame + " holds " +
                                         std::to_string(pixel) + " of the " +
                                         std::to_string(pixels) + " pixels of its frame");
        }
    }
}

std::uint32_t bigUint(const std::vector<std::uint8_t>& bytes, std::size_t at, std::size_t count)
{
    std::uint32_t value = 0;
    for (std::size_t i = 0; i < count; ++i) value = value << 8 | bytes[at + i];
    return value;
}

/// The frame header of a JPEG (ITU T.81 §B.2.2: SOFn) or JPEG-LS (T.87 §C.2.2: SOF55)
/// codestream: precision, lines, samples per line, components. Empty unless the markers from
/// the start to the first scan are well formed and hold exactly one frame header.
struct FrameHeader {
    int marker = 0;
    int precision = 0;
    std::uint32_t rows = 0;
    std::uint32_t columns = 0;
    int components = 0;
};

std::optional<FrameHeader> jpegFrameHeader(const std::vector<std::uint8_t>& data)
{
    if (data.size() < 4 || data[0] != 0xff || data[1] != 0xd8) return std::nullopt;
    std::optional<FrameHeader> found;
    std::size_t at = 2;
    while (at + 4 <= data.size()) {
        if (data[at] != 0xff) return std::nullopt;
        const std::uint8_t marker = data[at + 1];
        if (marker == 0xff) { // fill byte (T.81 §B.1.1.2)
            ++at;
            continue;
        }
        if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) { // no length
            at += 2;
            continue;
        }
        if (marker == 0xda || marker == 0xd9) break; // a scan or the end
        // 0x02-0xbf are reserved (T.81 Table B.1), and 0x00 only stuffs entropy-coded data:
        // no marker of a header. libjpeg skips such bytes, and GDCM's codec then asserts.
        if (marker < 0xc0) return std::nullopt;
        const std::size_t length = bigUint(data, at + 2, 2);
        if (length < 2 || at + 2 + length > data.size()) return std::nullopt;
        const bool frame = (marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 &&
                            marker != 0xcc) ||
                           marker == 0xf7;
        if (frame) {
            if (length < 8 || found) return std::nullopt;
            FrameHeader header;
            header.marker = marker;
            header.precision = data[at + 4];
            header.rows = bigUint(data, at + 5, 2);
            header.columns = bigUint(data, at + 7, 2);
            header.components = data[at + 9];
            found = header;
        }
        at += 2 + length;
    }
    // The frame header, then well-formed marker segments up to the first scan.
    if (!found || at + 4 > data.size() || data[at] != 0xff || data[at + 1] != 0xda)
        return std::nullopt;
    return found;
}

/// The image and tile size of a JPEG 2000 codestream (ISO 15444-1 §A.5.1: SIZ right after
/// SOC), inside a JP2 file's contiguous codestream box when it has one (§I.5.4).
struct Jpeg2000Header {
    std::uint32_t columns = 0, rows = 0;
    std::uint64_t tiles = 0;
    int components = 0; // 0: a JP2 file whose header is not one greyscale component
    int precision = 0;
    bool subsampled = false;
};

std::optional<Jpeg2000Header> jpeg2000Header(const std::vector<std::uint8_t>& data)
{
    std::size_t at = 0;
    bool jp2Greyscale = true;
    // A JP2 signature box (§I.5.1) first: boxes (length, type; §I.4) up to the codestream
    // 'jp2c'. Of its header 'jp2h', the image header 'ihdr' must say one component, and there
    // must be no palette ('pclr', 'cmap'): OpenJPEG would make components of it.
    if (data.size() >= 12 && bigUint(data, 0, 4) == 12 && bigUint(data, 4, 4) == 0x6a502020) {
        const auto boxEnd = [&](std::size_t box, std::size_t limit) -> std::size_t {
            const std::uint64_t length = bigUint(data, box, 4);
            if (length == 0) return limit; // to the end
            if (length < 8 || length > limit - box) return 0;
            return box + std::size_t(length);
        };
        while (at + 8 <= data.size() && bigUint(data, at + 4, 4) != 0x6a703263) {
            const std::size_t end = boxEnd(at, data.size());
            if (end == 0) return std::nullopt;
            if (bigUint(data, at + 4, 4) == 0x6a703268) { // 'jp2h'
                for (std::size_t sub = at + 8; sub + 8 <= end;) {
                    const std::size_t subEnd = boxEnd(sub, end);
                    if (subEnd == 0) return std::nullopt;
                    const std::uint32_t type = bigUint(data, sub + 4, 4);
                    if (type == 0x70636c72 || type == 0x636d6170) jp2Greyscale = false;
                    if (type == 0x69686472 &&
                        (sub + 18 > subEnd || bigUint(data, sub + 16, 2) != 1))
                        jp2Greyscale = false; // 'ihdr': HEIGHT, WIDTH, NC
                    sub = subEnd;
                }
            }
            at = end;
        }
        at += 8;
    }
    if (at + 42 > data.size() || bigUint(data, at, 2) != 0xff4f ||
        bigUint(data, at + 2, 2) != 0xff51)
        return std::nullopt;
    const std::size_t siz = at + 4;
    const std::uint32_t width = bigUint(data, siz + 4, 4), height = bigUint(data, siz + 8, 4);
    const std::uint32_t left = bigUint(data, siz + 12, 4), top = bigUint(data, siz + 16, 4);
    const std::uint32_t tileWidth = bigUint(data, siz + 20, 4);
    const std::uint32_t tileHeight = bigUint(data, siz + 24, 4);
    const std::uint32_t tileLeft = bigUint(data, siz + 28, 4);
    const std::uint32_t tileTop = bigUint(data, siz + 32, 4);
    Jpeg2000Header header;
    header.components = int(bigUint(data, siz + 36, 2));
    if (width <= left || height <= top || tileWidth == 0 || tileHeight == 0 || tileLeft > left ||
        tileTop > top || std::uint64_t(tileLeft) + tileWidth <= left ||
        std::uint64_t(tileTop) + tileHeight <= top || header.components < 1 ||
        siz + 38 + 3 * std::size_t(header.components) > data.size())
        return std::nullopt;
    header.columns = width - left;
    header.rows = height - top;
    header.tiles = ((std::uint64_t(width) - tileLeft + tileWidth - 1) / tileWidth) *
                   ((std::uint64_t(height) - tileTop + tileHeight - 1) / tileHeight);
    header.precision = (data[siz + 38] & 0x7f) + 1;
    header.subsampled = data[siz + 39] != 1 || data[siz + 40] != 1;
    if (!jp2Greyscale) header.components = 0;
    return header;
}

/// The BitsAllocated a codestream's precision decodes to.
int allocatedFor(int precision)
{
    return precision <= 8 ? 8 : precision <= 16 ? 16 : 32;
}

/// Before a codec (GDCM's, OpenJPEG) sees a frame, its codestream must say what the header says:
/// one component, Columns x Rows, samples of BitsAllocated. GDCM's codecs assert (abort) or write
/// past their output on some codestreams that disagree with the DICOM header.
void requireMatchingCodestream(const SliceHeader& h, PixelCoding coding,
                               const std::vector<std::uint8_t>& frame)
{
    const std::string name = codingName(coding);
    int components = 0, precision = 0;
    std::uint64_t columns = 0, rows = 0;
    if (coding == PixelCoding::Jpeg2000) {
        const std::optional<Jpeg2000Header> header = jpeg2000Header(frame);
        if (!header)
            detail::fail(h.path, "cannot decode the JPEG 2000 pixel data (no valid SIZ marker "
                                 "segment at its start)");
        // At most 65535 tiles (ISO 15444-1 §A.4.2: Isot is 16 bits).
        if (header->tiles > 65535 || header->subsampled)
            detail::fail(h.path, "cannot decode the JPEG 2000 pixel data (" +
                                     std::string(header->subsampled ? "subsampled component"
                                                                    : "more than 65535 tiles") +
                                     ")");
        components = header->components;
        precision = header->precision;
        columns = header->columns;
        rows = header->rows;
    } else {
        const std::optional<FrameHeader> header = jpegFrameHeader(frame);
        // JPEG-LS frames are SOF55, JPEG's SOF0-SOF15: the other codec's stream is no frame.
        if (!header || (coding == PixelCoding::JpegLs) != (header->marker == 0xf7))
            detail::fail(h.path, "cannot decode the " + name + " pixel data (no " + name +
                                     " frame header before its first scan)");
        components = header->components;
        precision = header->precision;
        columns = header->columns;
        rows = header->rows;
    }
    if (components != 1)
        detail::fail(h.path, "the " + name + " pixel data has " + std::to_string(components) +
                                 " components, the header says greyscale (one sample per pixel)");
    if (columns != std::uint64_t(h.columns) || rows != std::uint64_t(h.rows))
        detail::fail(h.path, "the " + name + " pixel data is " + std::to_string(columns) + "x" +
                                 std::to_string(rows) + ", the header says " +
                                 std::to_string(h.columns) + "x" + std::to_string(h.rows));
    if (precision < 2 || precision > 16 || allocatedFor(precision) != h.bitsAllocated)
        detail::fail(h.path, "the " + name + " pixel data has " + std::to_string(precision) +
                                 "-bit samples, the header says BitsAllocated " +
                                 std::to_string(h.bitsAllocated));
}

/// GDCM's JPEG-LS codec through its region decoder (DecodeExtent): its Decode leaks the
/// codestream's copy when CharLS refuses a stream, and asserts on a frame of a multi-frame file
/// without an end marker; the region decoder does neither, with the same CharLS decode.
class JpegLsFrames : public gdcm::JPEGLSCodec {
public:
    /// Decodes `frames` (encapsulated again, PS3.5 §A.4, as the region decoder reads them) into
    /// `destination`, `bytes` long.
    bool decode(const std::vector<std::vector<std::uint8_t>>& frames, std::uint8_t* destination,
                std::size_t bytes)
    {
        std::stringstream stream;
        const auto item = [&](std::uint16_t element, std::uint32_t length) {
            const std::uint8_t header[8] = {0xfe,
                                            0xff,
                                            std::uint8_t(element & 0xff),
                                            std::uint8_t(element >> 8),
                                            std::uint8_t(length),
                                            std::uint8_t(length >> 8),
                                            std::uint8_t(length >> 16),
                                            std::uint8_t(length >> 24)};
            stream.write(reinterpret_cast<const char*>(header), 8);
        };
        item(0xe000, 0); // an empty basic offset table
        for (const std::vector<std::uint8_t>& frame : frames) {
            item(0xe000, std::uint32_t(frame.size()));
            stream.write(reinterpret_cast<const char*>(frame.data()),
                         std::streamsize(frame.size()));
        }
        item(0xe0dd, 0);
        const unsigned int* dims = GetDimensions();
        const std::size_t size =
            std::size_t(dims[0]) * dims[1] * dims[2] * GetPixelFormat().GetPixelSize();
        std::vector<char> out(size);
        if (out.size() < bytes) return false;
        if (!DecodeExtent(out.data(), 0, dims[0] - 1, 0, dims[1] - 1, 0, dims[2] - 1, stream))
            return false;
        std::memcpy(destination, out.data(), bytes);
        return true;
    }
};

/// The bytes OpenJPEG reads a codestream from (its stream callbacks).
struct CodestreamSource {
    const std::uint8_t* data = nullptr;
    std::size_t size = 0;
    std::size_t at = 0;
};

OPJ_SIZE_T readCodestream(void* buffer, OPJ_SIZE_T count, void* user)
{
    auto& source = *static_cast<CodestreamSource*>(user);
    if (source.at >= source.size) return OPJ_SIZE_T(-1); // the end
    const std::size_t got = std::min<std::size_t>(count, source.size - source.at);
    std::memcpy(buffer, source.data + source.at, got);
    source.at += got;
    return got;
}

OPJ_OFF_T skipCodestream(OPJ_OFF_T count, void* user)
{
    auto& source = *static_cast<CodestreamSource*>(user);
    const OPJ_OFF_T step = count < 0
                               ? -std::min<OPJ_OFF_T>(-count, OPJ_OFF_T(source.at))
                               : std::min<OPJ_OFF_T>(count, OPJ_OFF_T(source.size - source.at));
    source.at = std::size_t(OPJ_OFF_T(source.at) + step);
    return step;
}

OPJ_BOOL seekCodestream(OPJ_OFF_T to, void* user)
{
    auto& source = *static_cast<CodestreamSource*>(user);
    if (to < 0 || std::uint64_t(to) > source.size) return OPJ_FALSE;
    source.at = std::size_t(to);
    return OPJ_TRUE;
}

/// JPEG 2000 frames (requireMatchingCodestream's: one component of Columns x Rows, samples of
/// BitsAllocated) through OpenJPEG, the library GDCM's JPEG 2000 codec wraps, called directly:
/// that wrapper asserts on a frame without an end marker, leaks OpenJPEG's image when a decode
/// fails, and takes some failed decodes for pixels. The samples are copied as the wrapper
/// copies them (each truncated to BitsAllocated), so the pictures are the same.
void decodeJpeg2000(const SliceHeader& h, const std::vector<std::vector<std::uint8_t>>& frames,
                    std::uint8_t* destination, std::size_t bytes)
{
    // opj_codec_t and opj_stream_t are both void: a deleter each.
    struct CodecDeleter {
        void operator()(opj_codec_t* codec) const { opj_destroy_codec(codec); }
    };
    struct StreamDeleter {
        void operator()(opj_stream_t* stream) const { opj_stream_destroy(stream); }
    };
    struct ImageDeleter {
        void operator()(opj_image_t* image) const { opj_image_destroy(image); }
    };
    const std::size_t pixels = std::size_t(h.columns) * std::size_t(h.rows);
    const std::size_t sampleBytes = std::size_t(h.bitsAllocated / 8);
    const std::size_t frameBytes = pixels * sampleBytes;
    for (std::size_t k = 0; k < frames.size() && (k + 1) * frameBytes <= bytes; ++k) {
        const std::vector<std::uint8_t>& frame = frames[k];
        // OpenJPEG refuses bytes after the end of codestream marker (FFD9), which some writers
        // pad frames with (GDCM trims them the same way).
        std::size_t length = frame.size();
        const auto last = std::find(frame.rbegin(), frame.rend(), std::uint8_t(0xd9));
        if (last != frame.rend()) length = std::size_t(frame.rend() - last);
        CodestreamSource source{frame.data(), length, 0};
        const bool jp2 = length >= 12 && bigUint(frame, 0, 4) == 12;
        std::unique_ptr<opj_codec_t, CodecDeleter> codec(
            opj_create_decompress(jp2 ? OPJ_CODEC_JP2 : OPJ_CODEC_J2K));
        std::string error;
        opj_set_error_handler(
            codec.get(),
            [](const char* message, void* user) {
                auto& first = *static_cast<std::string*>(user);
                if (first.empty()) first = detail::trim(message);
            },
            &error);
        opj_set_warning_handler(
            codec.get(), [](const char*, void*) {}, nullptr);
        opj_set_info_handler(
            codec.get(), [](const char*, void*) {}, nullptr);
        std::unique_ptr<opj_stream_t, StreamDeleter> stream(
            opj_stream_create(OPJ_J2K_STREAM_CHUNK_SIZE, OPJ_TRUE));
        opj_stream_set_read_function(stream.get(), readCodestream);
        opj_stream_set_skip_function(stream.get(), skipCodestream);
        opj_stream_set_seek_function(stream.get(), seekCodestream);
        opj_stream_set_user_data(stream.get(), &source, nullptr);
        opj_stream_set_user_data_length(stream.get(), length);
        opj_dparameters_t parameters;
        opj_set_default_decoder_parameters(&parameters);
        opj_image_t* read = nullptr;
        const bool header = opj_setup_decoder(codec.get(), &parameters) &&
                            opj_read_header(stream.get(), codec.get(), &read);
        std::unique_ptr<opj_image_t, ImageDeleter> image(read);
        const bool decoded = header && opj_decode(codec.get(), stream.get(), image.get()) &&
                             opj_end_decompress(codec.get(), stream.get());
        const std::string frameText = frames.size() > 1 ? " of frame " + std::to_string(k) : "";
        if (!decoded)
            detail::fail(h.path, "cannot decode the JPEG 2000 pixel data" + frameText + " (" +
                                     (error.empty() ? "damaged or truncated" : error) + ")");
        const opj_image_comp_t* comp = image->numcomps == 1 ? &image->comps[0] : nullptr;
        if (!comp || !comp->data || comp->w != unsigned(h.columns) || comp->h != unsigned(h.rows) ||
            comp->factor != 0 || allocatedFor(int(comp->prec)) != h.bitsAllocated)
            detail::fail(h.path, "cannot decode the JPEG 2000 pixel data" + frameText +
                                     " (it decodes to another image than its header says)");
        std::uint8_t* out = destination + k * frameBytes;
        for (std::size_t i = 0; i < pixels; ++i) {
            const std::uint32_t v = std::uint32_t(comp->data[i]);
            for (std::size_t b = 0; b < sampleBytes; ++b)
                out[i * sampleBytes + b] = std::uint8_t(v >> (8 * b));
        }
    }
}

/// JPEG and JPEG-LS frames (requireMatchingCodestream's) through GDCM's codecs, set up as
/// GDCM's own image reader sets them up, on a pixel data element built in memory from the
/// frames. What the codec
/// writes to stderr is captured and goes into the one-line error.
void decodeWithGdcm(const SliceHeader& h, PixelCoding coding,
                    const std::vector<std::vector<std::uint8_t>>& frames, std::uint8_t* destination,
                    std::size_t bytes)
{
    silenceGdcm();
    gdcm::SmartPointer<gdcm::SequenceOfFragments> fragments = new gdcm::SequenceOfFragments;
    for (const std::vector<std::uint8_t>& frame : frames) {
        gdcm::Fragment fragment;
        fragment.SetByteValue(reinterpret_cast<const char*>(frame.data()),
                              std::uint32_t(frame.size()));
        fragments->AddFragment(fragment);
    }
    gdcm::DataElement in(gdcm::Tag(0x7fe0, 0x0010));
    in.SetVR(gdcm::VR::OB);
    in.SetValue(*fragments);
    const unsigned int dimensions[3] = {unsigned(h.columns), unsigned(h.rows),
                                        unsigned(frames.size())};
    const gdcm::PixelFormat format(1, std::uint16_t(h.bitsAllocated), std::uint16_t(h.bitsStored),
                                   std::uint16_t(h.highBit), std::uint16_t(h.pixelRepresentation));
    const gdcm::PhotometricInterpretation photometric(
        h.photometric == "MONOCHROME1" ? gdcm::PhotometricInterpretation::MONOCHROME1
                                       : gdcm::PhotometricInterpretation::MONOCHROME2);
    // In gdcm::Bitmap's order (the JPEG codec takes the others into its bit-depth decoder when
    // it is given the pixel format). Unused bits are cleaned by decodePixels, not by GDCM, whose
    // cleaning asserts on 8-bit samples.
    const auto setUp = [&](gdcm::ImageCodec& codec) {
        codec.SetNumberOfDimensions(frames.size() > 1 ? 3 : 2);
        codec.SetDimensions(dimensions);
        codec.SetPlanarConfiguration(0);
        codec.SetPhotometricInterpretation(photometric);
        codec.SetPixelFormat(format);
        codec.SetNeedOverlayCleanup(false);
    };
    gdcm::DataElement out;
    bool decoded = false;
    bool written = false; // the codec wrote `destination` itself
    std::string thrown;
    detail::CapturedStderr capture("volclip-dicom-codec");
    try {
        if (coding == PixelCoding::Jpeg) {
            gdcm::JPEGCodec codec;
            setUp(codec);
            decoded = codec.Decode(in, out);
        } else {
            JpegLsFrames codec;
            setUp(codec);
            decoded = written = codec.decode(frames, destination, bytes);
        }
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        thrown = e.what();
    }
    const std::string said = capture.finish();
    if (written) return;
    const gdcm::ByteValue* value = decoded ? out.GetByteValue() : nullptr;
    if (!value || !value->GetPointer() || value->GetLength() < bytes) {
        const std::string why = !said.empty()     ? said
                                : !thrown.empty() ? thrown
                                : value ? "it decodes to " + std::to_string(value->GetLength()) +
                                              " of the " + std::to_string(bytes) + " bytes"
                                        : "damaged or truncated";
        detail::fail(h.path, "cannot decode the " + std::string(codingName(coding)) +
                                 " pixel data (" + why + ")");
    }
    std::memcpy(destination, value->GetPointer(), bytes);
}

/// A file's pixel data, checked and ready to decode: where it lies, and of compressed data
/// the frames' codestreams (read from the file; checked against the header).
struct PixelSource {
    detail::dicom::DicomFile file;
    PixelCoding coding = PixelCoding::Native;
    std::vector<std::vector<std::uint8_t>> frames;
};

/// The pixel data of `h`'s file, parsed again (its place now, not at the scan), for `bytes`
/// bytes of decoded pixels; Error naming the file when it cannot give them (cut short, an
/// unsupported transfer syntax, a codestream unlike the header). Allocates no more than the
/// file holds, so that it can be called before the decoded pixels are.
PixelSource openPixels(const SliceHeader& h, std::uint64_t bytes)
{
    PixelSource source;
    source.file = detail::dicom::parseDicomFile(h.path);
    const detail::dicom::DicomFile& file = source.file;
    if (!file.pixelData.found) detail::fail(h.path, "DICOM file without pixel data (7fe0,0010)");
    source.coding = pixelCoding(file.transferSyntax);
    if (source.coding == PixelCoding::Other)
        detail::fail(h.path, "transfer syntax " + file.transferSyntax +
                                 " is not supported (uncompressed, deflated, RLE, JPEG, JPEG-LS "
                                 "and JPEG 2000 pixel data are)");
    if (source.coding == PixelCoding::Native) {
        const detail::dicom::PixelDataPlace& place = file.pixelData;
        if (place.encapsulated)
            detail::fail(h.path, "encapsulated pixel data in the uncompressed transfer syntax " +
                                     file.transferSyntax);
        requireWholePixelData(h.path, place, bytes);
        if (place.value.length < bytes)
            detail::fail(h.path, "pixel data of " + std::to_string(place.value.length) +
                                     " bytes, expected " + std::to_string(bytes) + " (" +
                                     geometryText(h) + ")");
        return source;
    }
    if (!file.pixelData.encapsulated)
        detail::fail(h.path, std::string("the pixel data is not encapsulated, though the ") +
                                 codingName(source.coding) + " transfer syntax " +
                                 file.transferSyntax + " compresses it");
    source.frames = encapsulatedFrames(h, file);
    if (source.coding != PixelCoding::Rle)
        for (const std::vector<std::uint8_t>& frame : source.frames)
            requireMatchingCodestream(h, source.coding, frame);
    return source;
}

/// Decode `source` (openPixels of the same `bytes`) into `destination`; integers with
/// BitsStored below BitsAllocated masked and sign-extended.
void decodePixels(const SliceHeader& h, const PixelSource& source, std::uint8_t* destination,
                  std::size_t bytes)
{
    switch (source.coding) {
    case PixelCoding::Native: readNativePixels(h, source.file, destination, bytes); break;
    case PixelCoding::Rle: decodeRle(h, source.frames, destination, bytes); break;
    case PixelCoding::Jpeg2000: decodeJpeg2000(h, source.frames, destination, bytes); break;
    default: decodeWithGdcm(h, source.coding, source.frames, destination, bytes); break;
    }
    // MONOCHROME1 shows its minimum white: inverted within the BitsStored range, so that a
    // larger value means brighter as in MONOCHROME2 (unsigned: (2^BitsStored - 1) - stored;
    // signed: -1 - stored, i.e. min + max - stored). The rescale then applies to these values.
    const bool invert = h.photometric == "MONOCHROME1";
    if (h.bitsStored == h.bitsAllocated && !invert) return;
    const auto clean = [&](auto tag) {
        using T = decltype(tag);
        using U = std::make_unsigned_t<T>;
        const U mask = U((std::uint64_t(1) << h.bitsStored) - 1);
        const U signBit = U(std::uint64_t(1) << (h.bitsStored - 1));
        for (std::size_t i = 0; i < bytes / sizeof(T); ++i) {
            U value = detail::loadScalar<U>(destination + i * sizeof(T));
            value &= mask;
            // Within the BitsStored bits both are the bitwise complement.
            if (invert) value = U(~value) & mask;
            if (std::is_signed_v<T> && (value & signBit)) value |= U(~mask);
            std::memcpy(destination + i * sizeof(T), &value, sizeof(T));
        }
    };
    switch (storedType(h)) {
    case ScalarType::UInt8: clean(std::uint8_t{}); break;
    case ScalarType::Int8: clean(std::int8_t{}); break;
    case ScalarType::UInt16: clean(std::uint16_t{}); break;
    case ScalarType::Int16: clean(std::int16_t{}); break;
    case ScalarType::UInt32: clean(std::uint32_t{}); break;
    case ScalarType::Int32: clean(std::int32_t{}); break;
    default: break;
    }
}

} // namespace

bool isDicomPath(const fs::path& path)
{
    std::error_code error;
    const auto status = fs::status(path, error);
    if (error) return false;
    if (status.type() == fs::file_type::directory) return true;
    return status.type() == fs::file_type::regular && mayBeDicomFile(path);
}

DicomScan scanDicomSeries(const fs::path& path, const DicomScanProgress& progress)
{
    SeriesScan scan = scanSeries(path, progress);
    DicomScan out;
    for (const SeriesFiles& series : scan.list) out.series.push_back(series.info);
    out.unreadable = std::move(scan.unreadable);
    out.stopped = std::move(scan.stopped);
    return out;
}

std::vector<DicomSeries> listDicomSeries(const fs::path& path, const DicomScanProgress& progress)
{
    return scanDicomSeries(path, progress).series;
}

std::string describeSeries(const DicomSeries& series)
{
    std::string text =
        std::to_string(series.number) + ": " + (series.uid.empty() ? "(no UID)" : series.uid);
    if (!series.description.empty()) text += " \"" + series.description + "\"";
    text += " (" + (series.modality.empty() ? std::string("no modality") : series.modality) + ", " +
            std::to_string(series.slices) + (series.slices == 1 ? " slice)" : " slices)");
    return text;
}

namespace {

/// "2024-03-01" of a DICOM date "20240301"; any other text as it is.
std::string dateText(const std::string& date)
{
    const bool digits = date.size() == 8 && std::all_of(date.begin(), date.end(), [](char c) {
                            return c >= '0' && c <= '9';
                        });
    return digits ? date.substr(0, 4) + "-" + date.substr(4, 2) + "-" + date.substr(6, 2) : date;
}

} // namespace

std::string describeSeriesTree(const std::vector<DicomSeries>& list)
{
    std::string text;
    for (std::size_t i = 0; i < list.size(); ++i) {
        const DicomSeries& series = list[i];
        const bool newPatient = i == 0 || series.patientName != list[i - 1].patientName ||
                                series.patientId != list[i - 1].patientId;
        if (newPatient)
            text += "Patient " +
                    (series.patientName.empty() ? std::string("(no name)") : series.patientName) +
                    " (ID " + (series.patientId.empty() ? std::string("none") : series.patientId) +
                    ")\n";
        if (newPatient || series.studyUid != list[i - 1].studyUid) {
            std::size_t count = 0;
            for (std::size_t j = i;
                 j < list.size() && list[j].studyUid == series.studyUid &&
                 list[j].patientName == series.patientName && list[j].patientId == series.patientId;
                 ++j)
                ++count;
            text +=
                "  Study " +
                (series.studyDate.empty() ? std::string("(no date)") : dateText(series.studyDate)) +
                (series.studyDescription.empty() ? "" : " \"" + series.studyDescription + "\"") +
                " (" + std::to_string(count) + (count == 1 ? " series)" : " series)") + "\n";
        }
        text += "    " + std::to_string(series.number) + ": " +
                (series.modality.empty() ? std::string("(no modality)") : series.modality);
        if (!series.description.empty()) text += " \"" + series.description + "\"";
        text += " " + std::to_string(series.slices) + (series.slices == 1 ? " slice" : " slices") +
                ", " + std::to_string(series.columns) + "x" + std::to_string(series.rows);
        if (!series.seriesDate.empty()) text += ", " + dateText(series.seriesDate);
        text += ", UID " + (series.uid.empty() ? std::string("none") : series.uid);
        if (!series.notVolume.empty()) text += " - not one volume: " + series.notVolume;
        text += "\n";
    }
    return text;
}

Image dicomThumbnail(const DicomSeries& series, int maxSide)
{
    const fs::path& file = series.middleFile;
    const std::optional<SliceHeader> header = readHeader(file);
    if (!header) detail::fail(file, "DICOM file without pixel data (not an image)");
    const SliceHeader& h = *header;
    // A multi-frame or enhanced file shows its middle frame; the other checks of what volclip
    // loads hold for a thumbnail too.
    SliceHeader oneFrame = h;
    oneFrame.frames = 1;
    oneFrame.sopClass.clear();
    try {
        requireSupported(oneFrame);
    } catch (const SeriesRefusal& refusal) {
        detail::fail(file, refusal.problem);
    }
    const ScalarType type = storedType(h);
    const std::size_t frameVoxels = std::size_t(h.columns) * std::size_t(h.rows);
    const std::size_t frameBytes = frameVoxels * scalarTypeSize(type);
    // At most 2^34 bytes a frame and 2^31 frames: more than 64 bits hold. Compared before
    // multiplying, the product never wraps into a small size that the checks below would pass.
    const std::uint64_t maxBytes = std::uint64_t(1) << 62;
    if (frameBytes > 0 && std::uint64_t(h.frames) > maxBytes / frameBytes)
        detail::fail(file, "no thumbnail of " + std::to_string(h.frames) + " frames of " +
                               std::to_string(frameBytes) + " bytes each");
    const std::uint64_t bytes = std::uint64_t(frameBytes) * std::uint64_t(h.frames);
    // A thumbnail reads the whole file (the codecs decode all frames at once): a multi-frame
    // file of more than this gets none, rather than holding up the listing and the memory.
    constexpr std::uint64_t kThumbnailBytes = std::uint64_t(64) << 20;
    if (h.frames > 1 && bytes > kThumbnailBytes)
        detail::fail(file, "no thumbnail of " + std::to_string(h.frames) + " frames (" +
                               std::to_string(bytes) + " bytes of pixel data)");
    detail::requireDecodedSize(file, bytes, "pixel data");
    // Before allocating: a damaged header may claim more than the file holds.
    const PixelSource source = openPixels(h, bytes);
    std::vector<std::uint8_t> pixels(bytes);
    decodePixels(h, source, pixels.data(), pixels.size());
    RawImage frame;
    frame.type = type;
    frame.bytes.assign(pixels.begin() + std::ptrdiff_t(frameBytes * std::size_t(h.frames / 2)),
                       pixels.begin() + std::ptrdiff_t(frameBytes * std::size_t(h.frames / 2 + 1)));
    std::vector<double> values(frameVoxels);
    detail::forEachStored(frame,
                          [&](std::size_t i, double v) { values[i] = h.slope * v + h.intercept; });
    const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
    const double low = *lo, range = *hi - *lo;

    // Physical width and height; the longer side gets min(maxSide, its pixels) pixels.
    const glm::dvec2 spacing = h.pixelSpacing.value_or(glm::dvec2(1.0));
    const double width = h.columns * spacing[1], height = h.rows * spacing[0];
    const int longer = std::max(1, std::min(maxSide, std::max(h.columns, h.rows)));
    const int outWidth = std::max(1, int(std::lround(longer * width / std::max(width, height))));
    const int outHeight = std::max(1, int(std::lround(longer * height / std::max(width, height))));
    // Each picture pixel averages the image pixels it covers (at least the nearest one).
    Image picture(outWidth, outHeight);
    for (int y = 0; y < outHeight; ++y) {
        const int y0 = std::min(h.rows - 1, int(std::floor(double(y) * h.rows / outHeight)));
        const int y1 = std::max(y0 + 1, int(std::floor(double(y + 1) * h.rows / outHeight)));
        for (int x = 0; x < outWidth; ++x) {
            const int x0 =
                std::min(h.columns - 1, int(std::floor(double(x) * h.columns / outWidth)));
            const int x1 = std::max(x0 + 1, int(std::floor(double(x + 1) * h.columns / outWidth)));
            double sum = 0.0;
            int count = 0;
            for (int j = y0; j < std::min(y1, h.rows); ++j)
                for (int i = x0; i < std::min(x1, h.columns); ++i, ++count)
                    sum += values[std::size_t(j) * std::size_t(h.columns) + std::size_t(i)];
            const double level = range > 0.0 ? (sum / count - low) / range : 0.0;
            const auto grey = std::uint8_t(std::lround(std::clamp(level, 0.0, 1.0) * 255.0));
            std::uint8_t* out = picture.pixel(x, y);
            out[0] = out[1] = out[2] = grey;
            out[3] = 255;
        }
    }
    return picture;
}

namespace detail {

RawImage readDicom(const fs::path& path, const std::string& seriesChoice)
{
    SeriesScan scan = scanSeries(path);
    std::vector<SeriesFiles>& list = scan.list;
    const std::vector<UnreadableDicomFile>& unreadable = scan.unreadable;
    const std::string& stopped = scan.stopped;
    SeriesFiles& chosen = chooseSeries(path, list, seriesChoice);
    if (chosen.refusal) {
        const SeriesRefusal& refusal = *chosen.refusal;
        std::error_code error;
        // One file: the file and its problem, as it has always been refused.
        if (!fs::is_directory(path, error) && list.size() == 1 && list.front().slices.size() == 1)
            fail(refusal.file.empty() ? path : refusal.file, refusal.problem);
        const DicomSeries& info = chosen.info;
        fail(path, "series " + std::to_string(info.number) + " (" +
                       (info.description.empty() ? "" : "\"" + info.description + "\", ") +
                       (info.modality.empty() ? "no modality" : info.modality) + ", " +
                       std::to_string(info.slices) + (info.slices == 1 ? " slice" : " slices") +
                       ") is not one volume: " + info.notVolume);
    }
    // The scan put the slices in order along the normal, and checkVolume made sure that they
    // are alike, at distinct positions, evenly spaced, and their orientation two perpendicular
    // unit vectors.
    std::vector<SliceHeader>& slices = chosen.slices;
    const SliceHeader& first = slices.front();

    const glm::dvec2 pixelSpacing = first.pixelSpacing.value_or(glm::dvec2(1.0));
    glm::dvec3 rowCosine(1.0, 0.0, 0.0), columnCosine(0.0, 1.0, 0.0);
    if (first.rowCosine) {
        rowCosine = glm::normalize(*first.rowCosine);
        columnCosine = glm::normalize(*first.columnCosine);
    }
    const glm::dvec3 normal = glm::cross(rowCosine, columnCosine);
    glm::dvec3 step = normal * (first.spacingBetweenSlices > 0.0 ? first.spacingBetweenSlices
                                : first.sliceThickness > 0.0     ? first.sliceThickness
                                                                 : 1.0);
    const std::size_t count = slices.size();
    if (count > 1) step = (*slices.back().position - *slices.front().position) / double(count - 1);

    RawImage raw;
    raw.format = ImageFormat::Dicom;
    raw.grid.dims = glm::ivec3(first.columns, first.rows, int(count));
    const std::uint64_t voxels =
        checkedVoxelCount(path, {first.columns, first.rows, std::int64_t(count)});
    const ScalarType stored = storedType(first);
    const std::size_t sliceBytes =
        std::size_t(first.columns) * std::size_t(first.rows) * scalarTypeSize(stored);
    const std::uint64_t totalBytes = voxels * scalarTypeSize(stored);
    requireDecodedSize(path, totalBytes, "voxel data of the series");
    const bool sameRescale = std::all_of(slices.begin(), slices.end(), [&](const SliceHeader& h) {
        return h.slope == first.slope && h.intercept == first.intercept;
    });
    // One slope and intercept per slice: values in scanner units, as float32, beside the stored
    // values until they are converted.
    if (!sameRescale)
        requireDecodedSize(path, totalBytes + voxels * sizeof(float),
                           "voxel data of the series (stored, and as float32 for the per-slice "
                           "rescale)");
    std::vector<std::uint8_t> bytes(std::size_t(voxels) * scalarTypeSize(stored));
    for (std::size_t k = 0; k < count; ++k) {
        const PixelSource source = openPixels(slices[k], sliceBytes);
        decodePixels(slices[k], source, bytes.data() + k * sliceBytes, sliceBytes);
    }
    if (!unreadable.empty())
        warn(displayName(path) + ": " + unreadableText(unreadable) +
             (unreadable.size() == 1 ? " (it is in no series)" : " (they are in no series)"));
    if (!stopped.empty()) warn(displayName(path) + ": " + stopped);
    if (sameRescale) {
        raw.type = stored;
        raw.bytes = std::move(bytes);
        raw.slope = first.slope;
        raw.intercept = first.intercept;
    } else {
        RawImage storedImage;
        storedImage.type = stored;
        storedImage.bytes = std::move(bytes);
        const std::size_t sliceVoxels = std::size_t(first.columns) * std::size_t(first.rows);
        raw.type = ScalarType::Float32;
        raw.bytes.resize(std::size_t(voxels) * sizeof(float));
        forEachStored(storedImage, [&](std::size_t i, double s) {
            const SliceHeader& h = slices[i / sliceVoxels];
            const float value = float(h.slope * s + h.intercept);
            std::memcpy(raw.bytes.data() + i * sizeof(float), &value, sizeof(float));
        });
    }

    // Voxel (i, j, k) = column i, row j of slice k; DICOM patient coordinates are LPS.
    glm::dmat4 lpsFromVoxel(1.0);
    lpsFromVoxel[0] = glm::dvec4(rowCosine * pixelSpacing[1], 0.0);
    lpsFromVoxel[1] = glm::dvec4(columnCosine * pixelSpacing[0], 0.0);
    lpsFromVoxel[2] = glm::dvec4(step, 0.0);
    lpsFromVoxel[3] = glm::dvec4(slices.front().position.value_or(glm::dvec3(0.0)), 1.0);
    const glm::dmat4 rasFromLps(glm::dvec4(-1.0, 0.0, 0.0, 0.0), glm::dvec4(0.0, -1.0, 0.0, 0.0),
                                glm::dvec4(0.0, 0.0, 1.0, 0.0), glm::dvec4(0.0, 0.0, 0.0, 1.0));
    raw.grid.worldFromVoxel = rasFromLps * lpsFromVoxel;
    if (first.position && first.rowCosine)
        raw.geometrySource = "ImagePositionPatient/ImageOrientationPatient";
    else
        raw.geometrySource =
            first.pixelSpacing
                ? "PixelSpacing (no ImagePositionPatient/ImageOrientationPatient)"
                : "none (no ImagePositionPatient/ImageOrientationPatient/PixelSpacing)";
    raw.series = chosen.info;
    return raw;
}

} // namespace detail

} // namespace volclip::io
