// DICOM through GDCM: single-frame greyscale images, one file or a folder holding one or more
// series. Geometry from ImagePositionPatient / ImageOrientationPatient / PixelSpacing, in LPS,
// converted to the project's RAS world.

#include "volclip/io/DicomSeries.h"

#include "ReaderSupport.h"

#include <gdcmAttribute.h>
#include <gdcmDataSet.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <gdcmTransferSyntax.h>

#include <glm/glm.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <new>
#include <optional>
#include <set>
#include <system_error>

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
    };

    bool readAt(std::uint64_t at, char* out, std::size_t count)
    {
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
                at = e.valueAt + e.length;
            }
            if (pixelData) return at;
        }
        if (untilDelimiter) truncated(at);
        return at;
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
    std::ifstream in_;
    std::uint64_t size_ = 0;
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

/// A DICOM name, or the DICM marker in a file whose name is not that of another image format (a
/// .nii, .nrrd or .mha file is read as what its name says, whatever its byte 128 holds).
bool mayBeDicomFile(const fs::path& path)
{
    if (hasDicomExtension(path)) return true;
    static const std::set<std::string> others = {".nii", ".nii.gz", ".hdr",  ".hdr.gz",
                                                 ".img", ".img.gz", ".nrrd", ".nhdr",
                                                 ".mha", ".mhd",    ".raw",  ".gz"};
    return !others.count(detail::lowerExtension(path)) && hasDicmMarker(path);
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
    if (!ds.FindDataElement(kPixelData)) {
        if (ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0008)) ||
            ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0009)))
            detail::fail(path, "float pixel data (7fe0,0008/0009) is not supported");
        return std::nullopt;
    }
    SliceHeader h;
    h.path = path;
    h.sopClass = stringValue(ds, gdcm::Tag(0x0008, 0x0016));
    // GDCM's image reader asserts (aborts) on pydicom's single-frame RT Dose files; a dose grid
    // is no MR or CT volume either.
    if (h.sopClass == "1.2.840.10008.5.1.4.1.1.481.2")
        detail::fail(path, "RT Dose (SOP class 1.2.840.10008.5.1.4.1.1.481.2) is not supported: "
                           "MR, CT and other greyscale images are");
    h.modality = stringValue(ds, gdcm::Tag(0x0008, 0x0060));
    h.seriesUid = stringValue(ds, gdcm::Tag(0x0020, 0x000e));
    h.seriesDescription = stringValue(ds, gdcm::Tag(0x0008, 0x103e));
    h.seriesNumber = integerValue(path, ds, gdcm::Tag(0x0020, 0x0011), "SeriesNumber").value_or(-1);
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

/// What volclip can load: single-frame greyscale integer images.
void requireSupported(const SliceHeader& h)
{
    if (isEnhancedStorage(h.sopClass))
        detail::fail(h.path, "enhanced multi-frame storage (SOP class " + h.sopClass +
                                 ") is not supported; single-frame files of a series are");
    if (h.frames > 1)
        detail::fail(
            h.path,
            "multi-frame image (" + std::to_string(h.frames) +
                " frames in one file) is not supported; single-frame files of a series are");
    if (h.samplesPerPixel != 1 ||
        (h.photometric != "MONOCHROME1" && h.photometric != "MONOCHROME2"))
        detail::fail(h.path,
                     "colour image (PhotometricInterpretation " +
                         (h.photometric.empty() ? std::string("absent") : h.photometric) + ", " +
                         std::to_string(h.samplesPerPixel) +
                         " samples per pixel): only greyscale (MONOCHROME1/2) is supported");
    if (h.rows <= 0 || h.columns <= 0)
        detail::fail(h.path, "invalid image size " + std::to_string(h.columns) + "x" +
                                 std::to_string(h.rows) + " (Columns x Rows)");
    if (h.bitsAllocated != 8 && h.bitsAllocated != 16 && h.bitsAllocated != 32)
        detail::fail(h.path, "unsupported BitsAllocated " + std::to_string(h.bitsAllocated) +
                                 " (8, 16 or 32 are)");
    if (h.bitsStored < 1 || h.bitsStored > h.bitsAllocated || h.highBit != h.bitsStored - 1)
        detail::fail(h.path, "unsupported bit layout: BitsStored " + std::to_string(h.bitsStored) +
                                 ", HighBit " + std::to_string(h.highBit) + " of BitsAllocated " +
                                 std::to_string(h.bitsAllocated));
    if (h.pixelRepresentation != 0 && h.pixelRepresentation != 1)
        detail::fail(h.path,
                     "invalid PixelRepresentation " + std::to_string(h.pixelRepresentation));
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

/// The files of `path` that may be DICOM: every regular file with the DICM marker or a DICOM
/// extension, by name. Of a file, the file itself.
std::vector<fs::path> candidateFiles(const fs::path& path, std::size_t& othersSeen)
{
    othersSeen = 0;
    std::error_code error;
    if (!fs::is_directory(path, error)) return {path};
    std::vector<fs::path> files;
    fs::directory_iterator it(path, error);
    if (error) detail::fail(path, "cannot list the folder: " + error.message());
    // increment(error), not a range-for: the iterator's operator++ throws on a failed read.
    for (; it != fs::directory_iterator(); it.increment(error)) {
        if (error) break;
        const fs::directory_entry& entry = *it;
        if (!entry.is_regular_file(error)) continue;
        if (mayBeDicomFile(entry.path()))
            files.push_back(entry.path());
        else
            ++othersSeen;
    }
    if (error) detail::fail(path, "cannot list the folder: " + error.message());
    std::sort(files.begin(), files.end());
    return files;
}

struct SeriesFiles {
    DicomSeries info;
    std::vector<SliceHeader> slices;
};

std::vector<SeriesFiles> scanSeries(const fs::path& path)
{
    silenceGdcm();
    std::size_t others = 0;
    const std::vector<fs::path> files = candidateFiles(path, others);
    std::map<std::string, SeriesFiles> byUid;
    std::size_t withoutPixels = 0;
    for (const fs::path& file : files) {
        std::optional<SliceHeader> header = guardGdcm(file, [&] { return readHeader(file); });
        if (!header) {
            ++withoutPixels;
            continue;
        }
        SeriesFiles& series = byUid[header->seriesUid];
        if (series.slices.empty()) {
            series.info.uid = header->seriesUid;
            series.info.description = header->seriesDescription;
            series.info.modality = header->modality;
            series.info.seriesNumber = header->seriesNumber;
        }
        series.slices.push_back(std::move(*header));
    }
    if (byUid.empty()) {
        std::error_code error;
        if (!fs::is_directory(path, error))
            detail::fail(path, "DICOM file without pixel data (not an image)");
        if (files.empty())
            detail::fail(path,
                         "a directory without DICOM files (" + std::to_string(others) +
                             " other files; DICOM files have the DICM marker or a .dcm name)");
        detail::fail(path, "a directory without DICOM images (" + std::to_string(withoutPixels) +
                               " DICOM files without pixel data)");
    }
    std::vector<SeriesFiles> list;
    for (auto& [uid, series] : byUid) {
        series.info.slices = int(series.slices.size());
        list.push_back(std::move(series));
    }
    // Absent series numbers last.
    std::stable_sort(list.begin(), list.end(), [](const SeriesFiles& a, const SeriesFiles& b) {
        const auto key = [](const SeriesFiles& s) {
            return s.info.seriesNumber < 0 ? INT32_MAX : s.info.seriesNumber;
        };
        return key(a) < key(b);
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

bool nearlyEqual(const glm::dvec3& a, const glm::dvec3& b, double tolerance)
{
    return glm::all(glm::lessThanEqual(glm::abs(a - b), glm::dvec3(tolerance)));
}

/// Every slice alike in what makes one volume of them; Error naming the first that differs.
void requireConsistent(const std::vector<SliceHeader>& slices)
{
    const SliceHeader& first = slices.front();
    for (const SliceHeader& h : slices) {
        requireSupported(h);
        const auto differs = [&](const std::string& what) {
            detail::fail(h.path, what + " differs from " + first.path.filename().string() +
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
                detail::fail(h.path,
                             "no ImagePositionPatient/ImageOrientationPatient: the slices of the "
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

std::string mmText(double value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.4g mm", value);
    return text;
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

std::vector<DicomSeries> listDicomSeries(const fs::path& path)
{
    std::vector<DicomSeries> list;
    for (const SeriesFiles& series : scanSeries(path)) list.push_back(series.info);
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

namespace detail {

RawImage readDicom(const fs::path& path, const std::string& seriesChoice)
{
    std::vector<SeriesFiles> list = scanSeries(path);
    SeriesFiles& chosen = chooseSeries(path, list, seriesChoice);
    std::vector<SliceHeader>& slices = chosen.slices;
    requireConsistent(slices);
    const SliceHeader& first = slices.front();

    const glm::dvec2 pixelSpacing = first.pixelSpacing.value_or(glm::dvec2(1.0));
    glm::dvec3 rowCosine(1.0, 0.0, 0.0), columnCosine(0.0, 1.0, 0.0);
    if (first.rowCosine) {
        rowCosine = *first.rowCosine;
        columnCosine = *first.columnCosine;
        if (std::abs(glm::length(rowCosine) - 1.0) > 1e-3 ||
            std::abs(glm::length(columnCosine) - 1.0) > 1e-3 ||
            std::abs(glm::dot(rowCosine, columnCosine)) > 1e-3)
            fail(first.path, "ImageOrientationPatient is not two perpendicular unit vectors");
        rowCosine = glm::normalize(rowCosine);
        columnCosine = glm::normalize(columnCosine);
    }
    const glm::dvec3 normal = glm::cross(rowCosine, columnCosine);

    // Slices in order along the normal, whatever the file names and instance numbers say.
    // (requireConsistent made sure that each slice of several has a position.)
    if (slices.size() > 1)
        std::stable_sort(slices.begin(), slices.end(),
                         [&](const SliceHeader& a, const SliceHeader& b) {
                             return glm::dot(*a.position, normal) < glm::dot(*b.position, normal);
                         });
    glm::dvec3 step = normal * (first.spacingBetweenSlices > 0.0 ? first.spacingBetweenSlices
                                : first.sliceThickness > 0.0     ? first.sliceThickness
                                                                 : 1.0);
    const std::size_t count = slices.size();
    if (count > 1) {
        std::vector<glm::dvec3> gaps;
        for (std::size_t k = 1; k < count; ++k) {
            gaps.push_back(*slices[k].position - *slices[k - 1].position);
            if (glm::dot(gaps.back(), normal) < 1e-3)
                fail(slices[k].path,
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
                fail(path, "slices are not evenly spaced: " + mmText(glm::length(gaps[k - 1])) +
                               " between " + slices[k - 1].path.filename().string() + " and " +
                               slices[k].path.filename().string() + ", " +
                               mmText(glm::length(typical)) +
                               " between most (missing slice?); not supported");
        }
        step = (*slices.back().position - *slices.front().position) / double(count - 1);
    }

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
