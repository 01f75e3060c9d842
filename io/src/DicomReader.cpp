// DICOM through GDCM: single-frame greyscale images, one file or a folder tree (with or without
// a DICOMDIR) holding one or more series of one or more patients and studies. Geometry from
// ImagePositionPatient / ImageOrientationPatient / PixelSpacing, in LPS, converted to the project's
// RAS world.

#include "volclip/io/DicomSeries.h"

#include "volclip/io/ParallelFor.h"

#include "ReaderSupport.h"

#include <gdcmAttribute.h>
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <new>
#include <optional>
#include <set>
#include <system_error>
#include <tuple>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

const gdcm::Tag kPixelData(0x7fe0, 0x0010);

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

/// GDCM reports problems on std::cerr by default; volclip reports its own, on one line.
void silenceGdcm()
{
    gdcm::Trace::SetDebug(false);
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
}

std::string stringValue(const gdcm::DataSet& dataSet, const gdcm::Tag& tag)
{
    if (!dataSet.FindDataElement(tag)) return {};
    const gdcm::ByteValue* value = dataSet.GetDataElement(tag).GetByteValue();
    if (!value || value->GetLength() == 0) return {};
    std::string text(value->GetPointer(), value->GetLength());
    // Values are padded to even length with a space (text) or NUL (UIDs).
    while (!text.empty() && (text.back() == ' ' || text.back() == '\0')) text.pop_back();
    return detail::trim(text);
}

std::string tagName(const gdcm::Tag& tag)
{
    char text[16];
    std::snprintf(text, sizeof text, "(%04x,%04x)", unsigned(tag.GetGroup()),
                  unsigned(tag.GetElement()));
    return text;
}

/// The numbers of a DS or IS value ("1.5\\-2\\3e1"); Error naming the field when one is not a
/// finite number or the count is not `count` (0: any).
std::vector<double> numbersValue(const fs::path& path, const gdcm::DataSet& dataSet,
                                 const gdcm::Tag& tag, const char* name, std::size_t count)
{
    const std::string text = stringValue(dataSet, tag);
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

std::optional<double> numberValue(const fs::path& path, const gdcm::DataSet& dataSet,
                                  const gdcm::Tag& tag, const char* name)
{
    const auto numbers = numbersValue(path, dataSet, tag, name, 0);
    if (numbers.empty()) return std::nullopt;
    if (numbers.size() != 1)
        detail::fail(path, std::string(name) + " " + tagName(tag) + " has " +
                               std::to_string(numbers.size()) + " values, expected 1");
    return numbers[0];
}

/// An IS value as an int; Error when it does not fit.
std::optional<int> integerValue(const fs::path& path, const gdcm::DataSet& dataSet,
                                const gdcm::Tag& tag, const char* name)
{
    const std::optional<double> value = numberValue(path, dataSet, tag, name);
    if (!value) return std::nullopt;
    if (!(std::abs(*value) < 2e9) || *value != std::floor(*value))
        detail::fail(path, std::string("invalid ") + name + " " + tagName(tag) + " " +
                               detail::numberText(*value));
    return int(*value);
}

/// A US value (Rows, BitsAllocated, ...), or `fallback` when the element is absent or empty;
/// Error naming the field when its value is not one 2-byte number (a 1-byte value, a sequence).
/// Read from the bytes rather than through gdcm::Attribute, which leaves its value
/// uninitialised, or asserts, on such input.
int unsignedShort(const fs::path& path, const gdcm::DataSet& dataSet, const gdcm::Tag& tag,
                  const char* name, int fallback)
{
    if (!dataSet.FindDataElement(tag)) return fallback;
    const gdcm::DataElement& element = dataSet.GetDataElement(tag);
    if (element.IsEmpty()) return fallback;
    const gdcm::ByteValue* value = element.GetByteValue();
    if (!value || value->GetLength() != 2 || !value->GetPointer())
        detail::fail(path, std::string("has no valid ") + name + " " + tagName(tag) +
                               " (expected one 2-byte unsigned value)");
    // GDCM's reader swaps binary values of a big-endian file: the bytes are in native order.
    std::uint16_t number = 0;
    std::memcpy(&number, value->GetPointer(), 2);
    return int(number);
}

/// What GDCM throws (std::exception, from its parsers and decoders) as Error naming the file.
template <class Read>
auto guardGdcm(const fs::path& path, Read&& read) -> decltype(read())
{
    try {
        return read();
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw;
    } catch (const std::exception& e) {
        detail::fail(path, std::string("not a readable DICOM file (") + e.what() + ")");
    }
}

/// Walks a DICOM file's element structure without GDCM: every length must stay inside the file.
/// GDCM as Debian builds it keeps its assertions, which abort the process on some damaged files,
/// and it allocates whatever a damaged length field says; so volclip refuses such a file itself
/// before GDCM reads it. The walk reads tags and lengths only (PS3.5 §7: explicit VR elements
/// with 2- or 4-byte lengths, implicit VR with 4-byte lengths, undefined lengths closed by
/// delimitation items) and stops after the pixel data.
class StructureWalk {
public:
    explicit StructureWalk(const fs::path& path) : path_(path), in_(path, std::ios::binary)
    {
        std::error_code error;
        size_ = fs::file_size(path, error);
        if (error || !in_) detail::fail(path, "cannot be read");
    }

    void run()
    {
        std::uint64_t at = 0;
        bool explicitVr = true;
        bool bigEndian = false;
        char marker[4] = {};
        if (size_ >= 132 && readAt(128, marker, 4) && std::equal(marker, marker + 4, "DICM")) {
            at = 132;
            std::string syntax;
            // File meta information: group 0002, always explicit VR little endian.
            while (at + 8 <= size_ && number(at, 2, false) == 0x0002) {
                const Element e = element(at, true, false);
                if (e.undefinedLength)
                    damaged(e, "has an undefined length in the file meta information");
                if (e.group == 0x0002 && e.element == 0x0010) syntax = text(e.valueAt, e.length);
                at = e.valueAt + e.length;
            }
            if (syntax == "1.2.840.10008.1.2.1.99") return; // deflated: the rest is a zlib stream
            explicitVr = syntax != "1.2.840.10008.1.2";
            bigEndian = syntax == "1.2.840.10008.1.2.2";
            walkDataSet(at, size_, explicitVr, bigEndian, 0, false);
        }
        // A file without the preamble and meta information (a legacy file named .dcm) says
        // nothing of its encoding: GDCM guesses it, and it is not walked here.
    }

private:
    struct Element {
        std::uint16_t group = 0;
        std::uint16_t element = 0;
        std::uint64_t valueAt = 0;
        std::uint64_t length = 0;
        bool undefinedLength = false;
        bool sequenceLike = false; // SQ, UN or an item: an undefined length holds items
        bool unknownVr = false;    // UN
        bool sequence = false;     // SQ in explicit VR: a defined length holds items too
    };

    /// Reads through a window of kWindowBytes: element by element, a seek and a read each,
    /// the walk cost more system calls than the rest of a folder's scan.
    bool readAt(std::uint64_t at, char* out, std::size_t count)
    {
        const auto inWindow = [&] {
            return at >= windowAt_ && at + count <= windowAt_ + window_.size();
        };
        if (!inWindow() && count <= kWindowBytes) {
            window_.resize(kWindowBytes);
            in_.clear();
            in_.seekg(std::streamoff(at));
            in_.read(window_.data(), std::streamsize(window_.size()));
            window_.resize(std::size_t(in_.gcount()));
            windowAt_ = at;
        }
        if (inWindow()) {
            std::memcpy(out, window_.data() + (at - windowAt_), count);
            return true;
        }
        in_.clear();
        in_.seekg(std::streamoff(at));
        in_.read(out, std::streamsize(count));
        return std::size_t(in_.gcount()) == count;
    }

    std::uint32_t number(std::uint64_t at, std::size_t bytes, bool bigEndian)
    {
        unsigned char raw[4] = {};
        if (!readAt(at, reinterpret_cast<char*>(raw), bytes)) truncated(at);
        std::uint32_t value = 0;
        for (std::size_t i = 0; i < bytes; ++i)
            value |= std::uint32_t(raw[bigEndian ? bytes - 1 - i : i]) << (8 * i);
        return value;
    }

    std::string text(std::uint64_t at, std::uint64_t length)
    {
        std::string value(std::size_t(std::min<std::uint64_t>(length, 64)), '\0');
        if (!value.empty() && !readAt(at, value.data(), value.size())) truncated(at);
        while (!value.empty() && (value.back() == '\0' || value.back() == ' ')) value.pop_back();
        return value;
    }

    static bool isVr(const char* vr)
    {
        return vr[0] >= 'A' && vr[0] <= 'Z' && vr[1] >= 'A' && vr[1] <= 'Z';
    }

    Element element(std::uint64_t at, bool explicitVr, bool bigEndian)
    {
        Element e;
        if (at + 8 > size_) truncated(at);
        e.group = std::uint16_t(number(at, 2, bigEndian));
        e.element = std::uint16_t(number(at + 2, 2, bigEndian));
        std::uint64_t length = 0;
        if (e.group == 0xfffe) { // items and delimiters: always a 4-byte length, no VR
            length = number(at + 4, 4, bigEndian);
            e.valueAt = at + 8;
            e.sequenceLike = true;
        } else if (explicitVr) {
            char vr[2] = {};
            readAt(at + 4, vr, 2);
            if (!isVr(vr)) damaged(e, "has no value representation");
            const std::string code(vr, 2);
            static const std::set<std::string> longForm = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                                           "SV", "UC", "UN", "UR", "UT", "UV"};
            if (longForm.count(code)) {
                if (at + 12 > size_) truncated(at);
                length = number(at + 8, 4, bigEndian);
                e.valueAt = at + 12;
            } else {
                length = number(at + 6, 2, bigEndian);
                e.valueAt = at + 8;
            }
            e.sequenceLike = code == "SQ" || code == "UN";
            e.unknownVr = code == "UN";
            e.sequence = code == "SQ";
        } else {
            length = number(at + 4, 4, bigEndian);
            e.valueAt = at + 8;
            e.sequenceLike = true; // implicit VR: an undefined length is a sequence
        }
        e.undefinedLength = length == 0xffffffffu;
        e.length = e.undefinedLength ? 0 : length;
        if (!e.undefinedLength && e.valueAt + e.length > size_)
            damaged(e, "says " + std::to_string(e.length) + " bytes, the file (truncated?) has " +
                           std::to_string(size_ > e.valueAt ? size_ - e.valueAt : 0) + " left");
        return e;
    }

    /// Elements from `at` until `end`, or with `untilDelimiter` until an item delimitation
    /// item; returns the position after the last. Stops after the top-level pixel data.
    std::uint64_t walkDataSet(std::uint64_t at, std::uint64_t end, bool explicitVr, bool bigEndian,
                              int depth, bool untilDelimiter)
    {
        if (depth > 32) detail::fail(path_, "damaged DICOM: sequences nested more than 32 deep");
        while (at < end) {
            const Element e = element(at, explicitVr, bigEndian);
            if (e.group == 0xfffe) {
                if (untilDelimiter && e.element == 0xe00d) return e.valueAt;
                damaged(e, "is an item outside a sequence");
            }
            const bool pixelData = depth == 0 && e.group == 0x7fe0 && e.element == 0x0010;
            if (e.undefinedLength) {
                if (!e.sequenceLike && !pixelData) damaged(e, "has an undefined length");
                // An undefined-length UN holds implicit VR little endian (PS3.5 §6.2.2).
                at = walkItems(e.valueAt, explicitVr && !e.unknownVr, bigEndian && !e.unknownVr,
                               depth + 1, pixelData);
            } else {
                // Inside a defined-length item or sequence the element must end where it does
                // (GDCM asserts on one that runs past it).
                if (e.valueAt + e.length > end) damaged(e, "runs past the end of its item");
                if (e.sequence)
                    walkDefinedItems(e.valueAt, e.valueAt + e.length, explicitVr, bigEndian,
                                     depth + 1);
                at = e.valueAt + e.length;
            }
            if (pixelData) return at;
        }
        if (untilDelimiter) truncated(at);
        return at;
    }

    /// The items of an explicit VR sequence of defined length, each inside it, from `at` to
    /// `end`.
    void walkDefinedItems(std::uint64_t at, std::uint64_t end, bool explicitVr, bool bigEndian,
                          int depth)
    {
        if (depth > 32) detail::fail(path_, "damaged DICOM: sequences nested more than 32 deep");
        while (at < end) {
            const Element item = element(at, explicitVr, bigEndian);
            if (item.group != 0xfffe || item.element != 0xe000)
                damaged(item, "stands where a sequence item belongs");
            if (item.undefinedLength) {
                at = walkDataSet(item.valueAt, end, explicitVr, bigEndian, depth + 1, true);
            } else {
                if (item.valueAt + item.length > end)
                    damaged(item, "runs past the end of its sequence");
                walkDataSet(item.valueAt, item.valueAt + item.length, explicitVr, bigEndian,
                            depth + 1, false);
                at = item.valueAt + item.length;
            }
        }
    }

    /// The items of an undefined-length sequence (or encapsulated pixel data's fragments) up to
    /// the sequence delimitation item; returns the position after it.
    std::uint64_t walkItems(std::uint64_t at, bool explicitVr, bool bigEndian, int depth,
                            bool fragments)
    {
        if (depth > 32) detail::fail(path_, "damaged DICOM: sequences nested more than 32 deep");
        while (true) {
            const Element item = element(at, explicitVr, bigEndian);
            if (item.group != 0xfffe) damaged(item, "stands where a sequence item belongs");
            if (item.element == 0xe0dd) return item.valueAt;
            if (item.element != 0xe000) damaged(item, "stands where a sequence item belongs");
            if (item.undefinedLength) {
                if (fragments) damaged(item, "is a pixel data fragment of undefined length");
                at = walkDataSet(item.valueAt, size_, explicitVr, bigEndian, depth + 1, true);
            } else {
                at = item.valueAt + item.length;
            }
        }
    }

    [[noreturn]] void truncated(std::uint64_t at)
    {
        detail::fail(path_, "damaged DICOM: the file ends inside an element header (byte " +
                                std::to_string(at) + ")");
    }

    [[noreturn]] void damaged(const Element& e, const std::string& problem)
    {
        char tag[16];
        std::snprintf(tag, sizeof tag, "(%04x,%04x)", e.group, e.element);
        detail::fail(path_, std::string("damaged DICOM: element ") + tag + " " + problem);
    }

    const fs::path& path_;
    static constexpr std::size_t kWindowBytes = 16384;

    std::ifstream in_;
    std::uint64_t size_ = 0;
    std::vector<char> window_; // the file's bytes from windowAt_ on
    std::uint64_t windowAt_ = 0;
};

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

/// The header of one file, read up to the pixel data; nullopt for a DICOM file without pixel
/// data (DICOMDIR, structured reports). Error when the file is not readable DICOM.
std::optional<SliceHeader> readHeader(const fs::path& path)
{
    detail::requireRegularFile(path);
    StructureWalk(path).run();
    gdcm::Reader reader;
    reader.SetFileName(path.c_str());
    if (!reader.ReadUpToTag(kPixelData))
        detail::fail(path, "not a readable DICOM file (damaged or truncated header)");
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    SliceHeader h;
    h.path = path;
    if (!ds.FindDataElement(kPixelData)) {
        if (!ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0008)) &&
            !ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0009)))
            return std::nullopt;
        h.unsupported = "float pixel data (7fe0,0008/0009) is not supported";
    }
    h.sopClass = stringValue(ds, gdcm::Tag(0x0008, 0x0016));
    // GDCM's image reader asserts (aborts) on pydicom's single-frame RT Dose files; a dose grid
    // is no MR or CT volume either.
    if (h.sopClass == "1.2.840.10008.5.1.4.1.1.481.2")
        h.unsupported = "RT Dose (SOP class 1.2.840.10008.5.1.4.1.1.481.2) is not supported: "
                        "MR, CT and other greyscale images are";
    h.modality = stringValue(ds, gdcm::Tag(0x0008, 0x0060));
    h.seriesUid = stringValue(ds, gdcm::Tag(0x0020, 0x000e));
    h.seriesDescription = stringValue(ds, gdcm::Tag(0x0008, 0x103e));
    h.seriesNumber = integerValue(path, ds, gdcm::Tag(0x0020, 0x0011), "SeriesNumber").value_or(-1);
    h.seriesDate = stringValue(ds, gdcm::Tag(0x0008, 0x0021));
    h.patientName = stringValue(ds, gdcm::Tag(0x0010, 0x0010));
    h.patientId = stringValue(ds, gdcm::Tag(0x0010, 0x0020));
    h.studyUid = stringValue(ds, gdcm::Tag(0x0020, 0x000d));
    h.studyDescription = stringValue(ds, gdcm::Tag(0x0008, 0x1030));
    h.studyDate = stringValue(ds, gdcm::Tag(0x0008, 0x0020));
    h.rows = unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0010), "Rows", 0);
    h.columns = unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0011), "Columns", 0);
    h.samplesPerPixel = unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0002), "SamplesPerPixel", 1);
    h.photometric = stringValue(ds, gdcm::Tag(0x0028, 0x0004));
    h.frames = integerValue(path, ds, gdcm::Tag(0x0028, 0x0008), "NumberOfFrames").value_or(1);
    if (h.frames < 1) detail::fail(path, "invalid NumberOfFrames " + std::to_string(h.frames));
    h.bitsAllocated = unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0100), "BitsAllocated", 0);
    h.bitsStored =
        unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0101), "BitsStored", h.bitsAllocated);
    h.highBit = unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0102), "HighBit", h.bitsStored - 1);
    h.pixelRepresentation =
        unsignedShort(path, ds, gdcm::Tag(0x0028, 0x0103), "PixelRepresentation", 0);
    const auto position =
        numbersValue(path, ds, gdcm::Tag(0x0020, 0x0032), "ImagePositionPatient", 3);
    if (!position.empty()) h.position = glm::dvec3(position[0], position[1], position[2]);
    const auto orientation =
        numbersValue(path, ds, gdcm::Tag(0x0020, 0x0037), "ImageOrientationPatient", 6);
    if (!orientation.empty()) {
        h.rowCosine = glm::dvec3(orientation[0], orientation[1], orientation[2]);
        h.columnCosine = glm::dvec3(orientation[3], orientation[4], orientation[5]);
    }
    const auto spacing = numbersValue(path, ds, gdcm::Tag(0x0028, 0x0030), "PixelSpacing", 2);
    if (!spacing.empty()) {
        if (!(spacing[0] > 0.0 && spacing[1] > 0.0))
            detail::fail(path, "invalid PixelSpacing " + detail::numberText(spacing[0]) + "\\" +
                                   detail::numberText(spacing[1]) + " (each must be positive)");
        h.pixelSpacing = glm::dvec2(spacing[0], spacing[1]);
    }
    h.sliceThickness =
        numberValue(path, ds, gdcm::Tag(0x0018, 0x0050), "SliceThickness").value_or(0.0);
    h.spacingBetweenSlices =
        numberValue(path, ds, gdcm::Tag(0x0018, 0x0088), "SpacingBetweenSlices").value_or(0.0);
    h.slope = numberValue(path, ds, gdcm::Tag(0x0028, 0x1053), "RescaleSlope").value_or(1.0);
    h.intercept =
        numberValue(path, ds, gdcm::Tag(0x0028, 0x1052), "RescaleIntercept").value_or(0.0);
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
};

/// A file named DICOMDIR (any case, as CDs write it) at the top of `folder`.
std::optional<fs::path> findDicomdir(const fs::path& folder)
{
    std::error_code error;
    const fs::path exact = folder / "DICOMDIR";
    if (fs::is_regular_file(exact, error)) return exact;
    fs::directory_iterator it(folder, error);
    for (; !error && it != fs::directory_iterator(); it.increment(error))
        if (detail::toLower(it->path().filename().string()) == "dicomdir" &&
            it->is_regular_file(error))
            return it->path();
    return std::nullopt;
}

/// Paths of a DICOMDIR's ReferencedFileIDs: components below the DICOMDIR's folder, matched
/// case-insensitively where the exact name does not exist (ISO 9660 CDs have upper-case names,
/// copies of them often lower-case ones). Lists each folder it has to look into once.
class FileIdResolver {
public:
    explicit FileIdResolver(fs::path root) : root_(std::move(root)) {}

    std::optional<fs::path> resolve(const std::vector<std::string>& components)
    {
        fs::path at = root_;
        std::error_code error;
        for (const std::string& component : components) {
            if (fs::exists(at / component, error)) {
                at /= component;
                continue;
            }
            const auto& names = listing(at);
            const auto it = names.find(detail::toLower(component));
            if (it == names.end()) return std::nullopt;
            at /= it->second;
        }
        if (!fs::is_regular_file(at, error)) return std::nullopt;
        return at;
    }

private:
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
    std::map<fs::path, std::map<std::string, std::string>> listings_;
};

/// The image files a DICOMDIR names: the ReferencedFileID (0004,1500) of each IMAGE record of
/// its DirectoryRecordSequence (0004,1220), in the DICOMDIR's order. Error naming the DICOMDIR
/// when it cannot be read or a file it names does not exist.
std::vector<fs::path> dicomdirFiles(const fs::path& dicomdir)
{
    return guardGdcm(dicomdir, [&] {
        StructureWalk(dicomdir).run();
        gdcm::Reader reader;
        reader.SetFileName(dicomdir.c_str());
        if (!reader.Read())
            detail::fail(dicomdir, "not a readable DICOMDIR (damaged or truncated file)");
        const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
        const gdcm::Tag recordsTag(0x0004, 0x1220);
        if (!ds.FindDataElement(recordsTag))
            detail::fail(dicomdir, "a DICOMDIR without DirectoryRecordSequence (0004,1220)");
        const gdcm::SmartPointer<gdcm::SequenceOfItems> records =
            ds.GetDataElement(recordsTag).GetValueAsSQ();
        if (!records)
            detail::fail(dicomdir, "DirectoryRecordSequence (0004,1220) is not a sequence");
        // A bare "DICOMDIR" lies in the current folder.
        FileIdResolver resolver(dicomdir.has_parent_path() ? dicomdir.parent_path()
                                                           : fs::path("."));
        std::vector<fs::path> files;
        std::set<fs::path> seen;
        std::size_t missing = 0;
        std::string firstMissing;
        for (gdcm::SequenceOfItems::SizeType i = 1; i <= records->GetNumberOfItems(); ++i) {
            const gdcm::DataSet& record = records->GetItem(i).GetNestedDataSet();
            if (stringValue(record, gdcm::Tag(0x0004, 0x1430)) != "IMAGE") continue;
            const std::string id = stringValue(record, gdcm::Tag(0x0004, 0x1500));
            if (id.empty()) continue;
            std::vector<std::string> components;
            for (std::size_t start = 0;;) {
                const std::size_t end = std::min(id.find('\\', start), id.size());
                components.push_back(detail::trim(id.substr(start, end - start)));
                if (end == id.size()) break;
                start = end + 1;
            }
            for (const std::string& component : components)
                if (component.empty() || component == "." || component == ".." ||
                    component.find('/') != std::string::npos)
                    detail::fail(dicomdir, "invalid ReferencedFileID (0004,1500) '" + id + "'");
            const std::optional<fs::path> file = resolver.resolve(components);
            if (!file) {
                if (missing++ == 0) firstMissing = id;
                continue;
            }
            if (seen.insert(*file).second) files.push_back(*file);
        }
        if (missing > 0)
            detail::fail(dicomdir, (missing == 1 ? std::string("names a file that does not exist: ")
                                                 : "names " + std::to_string(missing) +
                                                       " files that do not exist, the first ") +
                                       firstMissing + " (" + std::to_string(missing) + " of " +
                                       std::to_string(missing + files.size()) +
                                       " image files it names)");
        if (files.empty()) detail::fail(dicomdir, "a DICOMDIR that names no image (IMAGE record)");
        return files;
    });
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
            candidates.files = dicomdirFiles(path);
        } else {
            candidates.files = {path};
        }
        return candidates;
    }
    if (const std::optional<fs::path> dicomdir = findDicomdir(path)) {
        candidates.dicomdir = *dicomdir;
        candidates.files = dicomdirFiles(*dicomdir);
        return candidates;
    }
    fs::recursive_directory_iterator it(path, fs::directory_options::skip_permission_denied, error);
    if (error) detail::fail(path, "cannot list the folder: " + error.message());
    // increment(error), not a range-for: the iterator's operator++ throws on a failed read.
    std::size_t seen = 0;
    for (; it != fs::recursive_directory_iterator(); it.increment(error)) {
        if (error) break;
        if (++seen % 1024 == 0) stopWhenCancelled(progress);
        const fs::directory_entry& entry = *it;
        if (!entry.is_regular_file(error)) continue;
        if (hasOtherFormatName(entry.path()))
            ++candidates.others;
        else
            candidates.files.push_back(entry.path());
    }
    if (error) detail::fail(path, "cannot list the folder: " + error.message());
    std::sort(candidates.files.begin(), candidates.files.end());
    return candidates;
}

struct SeriesFiles {
    DicomSeries info;
    std::vector<SliceHeader> slices;
    std::optional<SeriesRefusal> refusal; // why the slices are not one volume
};

/// What reading one candidate gave.
struct ScannedFile {
    enum class Kind { NotDicom, NoPixels, Image } kind = Kind::NotDicom;
    std::optional<SliceHeader> header;
    std::exception_ptr error;
};

/// The headers of `files`, several at a time; progress reported and cancellation checked on
/// this thread between batches. Error: the first file (in `files`' order) that failed.
std::vector<ScannedFile> readHeaders(const std::vector<fs::path>& files, bool markerDecides,
                                     const DicomScanProgress& progress)
{
    std::vector<ScannedFile> scanned(files.size());
    // Batches keep the callbacks on the caller's thread and a cancel prompt (a batch of small
    // files takes some tens of milliseconds).
    constexpr std::size_t kBatch = 64;
    reportProgress(progress, 0, files.size());
    for (std::size_t begin = 0; begin < files.size(); begin += kBatch) {
        stopWhenCancelled(progress);
        const std::size_t end = std::min(files.size(), begin + kBatch);
        parallelForChunks(int(end - begin), 4, [&](int from, int to) {
            for (int i = from; i < to; ++i) {
                const fs::path& file = files[begin + std::size_t(i)];
                ScannedFile& out = scanned[begin + std::size_t(i)];
                try {
                    if (markerDecides && !hasDicomExtension(file) && !hasDicmMarker(file)) continue;
                    out.header = guardGdcm(file, [&] { return readHeader(file); });
                    out.kind = out.header ? ScannedFile::Kind::Image : ScannedFile::Kind::NoPixels;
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

std::vector<SeriesFiles> scanSeries(const fs::path& path, const DicomScanProgress& progress = {})
{
    silenceGdcm();
    Candidates candidates = candidateFiles(path, progress);
    std::error_code error;
    const bool isFolder = fs::is_directory(path, error);
    // A folder's files are DICOM by their marker (or name); a file given, or named by a
    // DICOMDIR, is read as DICOM whatever its name.
    std::vector<ScannedFile> scanned =
        readHeaders(candidates.files, isFolder && candidates.dicomdir.empty(), progress);
    std::map<std::string, SeriesFiles> byUid;
    std::size_t withoutPixels = 0;
    std::size_t others = candidates.others;
    for (ScannedFile& file : scanned) {
        if (file.kind == ScannedFile::Kind::NotDicom) ++others;
        if (file.kind == ScannedFile::Kind::NoPixels) ++withoutPixels;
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
        if (!isFolder && candidates.dicomdir.empty())
            detail::fail(path, "DICOM file without pixel data (not an image)");
        if (!candidates.dicomdir.empty())
            detail::fail(candidates.dicomdir, "the DICOMDIR names no DICOM image (" +
                                                  std::to_string(withoutPixels) +
                                                  " of its files have no pixel data)");
        if (withoutPixels == 0)
            detail::fail(path,
                         "a directory without DICOM files (" + std::to_string(others) +
                             " other files; DICOM files have the DICM marker or a .dcm name)");
        detail::fail(path, "a directory without DICOM images (" + std::to_string(withoutPixels) +
                               " DICOM files without pixel data)");
    }
    const fs::path root = isFolder ? path : path.parent_path();
    std::vector<SeriesFiles> list;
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
    return list;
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

/// GDCM reads a file cut short in its uncompressed pixel data without complaint (padding the
/// rest); the file's size says whether the data is all there.
void requireWholePixelData(const fs::path& path, std::size_t bytes)
{
    gdcm::Reader probe;
    probe.SetFileName(path.c_str());
    // Stops where the pixel data's value starts.
    if (!probe.ReadUpToTag(kPixelData, {kPixelData}))
        detail::fail(path, "not a readable DICOM file (damaged header)");
    const gdcm::TransferSyntax& syntax = probe.GetFile().GetHeader().GetDataSetTransferSyntax();
    // Compressed data: the decoder finds a truncation; deflated: positions are in the inflated
    // stream.
    if (syntax.IsEncapsulated() || syntax == gdcm::TransferSyntax::DeflatedExplicitVRLittleEndian)
        return;
    std::error_code error;
    const std::uint64_t size = fs::file_size(path, error);
    const std::uint64_t start = probe.GetStreamCurrentPosition();
    if (error || start > size) detail::fail(path, "cannot read the file's size");
    if (size - start < bytes)
        detail::fail(path, "truncated: expected " + std::to_string(bytes) +
                               " bytes of pixel data, got " + std::to_string(size - start));
}

/// Read one file's pixels (decoded) into `destination`, `bytes` long; integers with BitsStored
/// below BitsAllocated masked and sign-extended.
void readPixels(const SliceHeader& h, std::uint8_t* destination, std::size_t bytes)
{
    requireWholePixelData(h.path, bytes);
    gdcm::ImageReader reader;
    reader.SetFileName(h.path.c_str());
    if (!reader.Read())
        detail::fail(h.path, "cannot read the DICOM image (damaged or truncated file)");
    const gdcm::Image& image = reader.GetImage();
    const gdcm::TransferSyntax& syntax = image.GetTransferSyntax();
    const std::string syntaxName =
        std::string(syntax.GetString() ? syntax.GetString() : "unknown transfer syntax");
    if (image.GetBufferLength() != bytes)
        detail::fail(h.path, "pixel data of " + std::to_string(image.GetBufferLength()) +
                                 " bytes, expected " + std::to_string(bytes) + " (" +
                                 std::to_string(h.columns) + "x" + std::to_string(h.rows) + ", " +
                                 std::to_string(h.bitsAllocated) + " bits)");
    if (!image.GetBuffer(reinterpret_cast<char*>(destination)))
        detail::fail(h.path,
                     "cannot decode the pixel data (" + syntaxName + "; truncated or damaged?)");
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

std::vector<DicomSeries> listDicomSeries(const fs::path& path, const DicomScanProgress& progress)
{
    std::vector<DicomSeries> list;
    for (const SeriesFiles& series : scanSeries(path, progress)) list.push_back(series.info);
    return list;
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
    silenceGdcm();
    const std::optional<SliceHeader> header = guardGdcm(file, [&] { return readHeader(file); });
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
    const std::uint64_t bytes = std::uint64_t(frameBytes) * std::uint64_t(h.frames);
    if (bytes > detail::memoryLimitBytes())
        detail::fail(file, "the pixel data needs " + std::to_string(bytes) +
                               " bytes, more than this process may use");
    // A thumbnail reads the whole file (GDCM decodes all frames at once): a multi-frame file of
    // more than this gets none, rather than holding up the listing and the memory.
    constexpr std::uint64_t kThumbnailBytes = std::uint64_t(64) << 20;
    if (h.frames > 1 && bytes > kThumbnailBytes)
        detail::fail(file, "no thumbnail of " + std::to_string(h.frames) + " frames (" +
                               std::to_string(bytes) + " bytes of pixel data)");
    // Before allocating: a damaged header may claim more than the file holds.
    requireWholePixelData(file, std::size_t(bytes));
    std::vector<std::uint8_t> pixels(bytes);
    guardGdcm(file, [&] { readPixels(h, pixels.data(), pixels.size()); });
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
    std::vector<SeriesFiles> list = scanSeries(path);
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
    if (totalBytes > memoryLimitBytes())
        fail(path, "the voxel data needs " + std::to_string(totalBytes) +
                       " bytes, more than this process may use");
    std::vector<std::uint8_t> bytes(std::size_t(voxels) * scalarTypeSize(stored));
    for (std::size_t k = 0; k < count; ++k)
        guardGdcm(slices[k].path,
                  [&] { readPixels(slices[k], bytes.data() + k * sliceBytes, sliceBytes); });

    const bool sameRescale = std::all_of(slices.begin(), slices.end(), [&](const SliceHeader& h) {
        return h.slope == first.slope && h.intercept == first.intercept;
    });
    if (sameRescale) {
        raw.type = stored;
        raw.bytes = std::move(bytes);
        raw.slope = first.slope;
        raw.intercept = first.intercept;
    } else {
        // One slope and intercept per slice: values in scanner units, as float32, beside the
        // stored values until they are converted.
        const std::uint64_t floatBytes = voxels * sizeof(float);
        if (totalBytes + floatBytes > memoryLimitBytes())
            fail(path,
                 "the voxel data needs " + std::to_string(totalBytes + floatBytes) +
                     " bytes (stored, and as float32 for the per-slice rescale), more than this "
                     "process may use");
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
