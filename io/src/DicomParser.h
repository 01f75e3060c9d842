#pragma once

// volclip's own reader of a DICOM file's structure: the preamble, the "DICM" marker and the file
// meta information (PS3.10 §7.1), then the data set's elements, sequences and items (PS3.5 §7)
// in any of the encodings volclip reads. The DICOM reader takes headers, DICOMDIR records and
// the pixel data's position from it; GDCM's parser, which Debian builds with its assertions on
// and which allocates whatever a damaged length says, never sees a file. Not public API.

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace volclip::io::detail::dicom {

/// A data element tag, the group in the high 16 bits: makeTag(0x0028, 0x0010) is Rows.
using Tag = std::uint32_t;

constexpr Tag makeTag(std::uint16_t group, std::uint16_t element)
{
    return Tag(group) << 16 | Tag(element);
}

/// "(0028,0010)".
std::string tagText(Tag tag);

inline constexpr Tag kPixelData = makeTag(0x7fe0, 0x0010);
inline constexpr Tag kFloatPixelData = makeTag(0x7fe0, 0x0008);
inline constexpr Tag kDoubleFloatPixelData = makeTag(0x7fe0, 0x0009);

/// Transfer syntax UIDs of the native encodings (PS3.5 §10, Annex A).
inline constexpr const char* kImplicitVrLittleEndian = "1.2.840.10008.1.2";
inline constexpr const char* kExplicitVrLittleEndian = "1.2.840.10008.1.2.1";
inline constexpr const char* kDeflatedExplicitVrLittleEndian = "1.2.840.10008.1.2.1.99";
inline constexpr const char* kExplicitVrBigEndian = "1.2.840.10008.1.2.2";

/// The value of one element the parser was asked to keep.
struct Value {
    /// As stored, binary numbers in the byte order of the data set (`bigEndian`). Empty for a
    /// sequence.
    std::string bytes;
    bool bigEndian = false;
    /// A sequence (SQ, or an undefined length): no bytes are kept.
    bool sequence = false;
};

/// Kept values by tag.
using Values = std::map<Tag, Value>;

/// Bytes of the file, or of the inflated data set of a deflated file (DicomFile::inflated).
struct ByteRange {
    std::uint64_t offset = 0;
    std::uint64_t length = 0;
};

/// Where the top-level Pixel Data (7fe0,0010) lies.
struct PixelDataPlace {
    bool found = false;
    /// An undefined length: a basic offset table and fragments (PS3.5 §A.4).
    bool encapsulated = false;
    /// The element's VR in an explicit VR data set ("OB", "OW"); empty in an implicit one.
    std::string vr;
    /// Native pixel data: the value as its length says, and how many of those bytes the file
    /// holds (fewer when it is cut short; the parser leaves refusing that to the pixel reader).
    ByteRange value;
    std::uint64_t available = 0;
    /// Encapsulated pixel data: the basic offset table item's value, and each fragment's.
    ByteRange offsetTable;
    std::vector<ByteRange> fragments;
};

/// What to keep of a file: values of `keep` at the top level; of the top-level sequence
/// `itemsOf` (when not 0), the values of `keepInItems` of each item. Everything else is checked
/// and skipped without being read.
struct ParseRequest {
    std::vector<Tag> keep;
    Tag itemsOf = 0;
    std::vector<Tag> keepInItems;
    /// Only the header is wanted (a scan): of a deflated data set at most kHeaderInflateBytes
    /// are inflated, so that pixel data (and whatever follows it) is not, in each of the scan's
    /// threads; the pixel data may then be cut short there, as the parser allows.
    bool headerOnly = false;
};

/// What a header read inflates of a deflated data set at most (a scan reads several at once):
/// no header of a real file comes near it, private blobs before the pixel data included.
inline constexpr std::uint64_t kHeaderInflateBytes = std::uint64_t(64) << 20;

/// A file's structure as the parser found it.
struct DicomFile {
    /// (0002,0010) of the meta information, or that of the encoding guessed for a file without.
    std::string transferSyntax;
    bool hasMeta = false;
    bool explicitVr = true;
    bool bigEndian = false;
    bool deflated = false;
    Values values;
    std::vector<Values> items;
    PixelDataPlace pixelData;
    /// Float or Double Float Pixel Data (7fe0,0008/0009) at the top level.
    bool floatPixelData = false;
    /// Of a deflated file, the inflated data set, where pixelData's positions are.
    std::shared_ptr<const std::vector<std::uint8_t>> inflated;
};

/// Values volclip keeps of an element are at most this long; a longer one is refused.
inline constexpr std::size_t kMaxKeptValueBytes = 4096;
/// Sequences nested deeper than this are refused.
inline constexpr int kMaxSequenceDepth = 32;

/// Parse `path` (a regular file) up to and including the top-level pixel data; what follows it
/// is not read. Throws Error naming the file ("damaged DICOM: ...") when a tag, VR or length is
/// invalid, a length runs past the end of the file or of the item or sequence holding it, tags
/// of a data set do not ascend, or sequences are not closed. Only the top-level pixel data may
/// be cut short. A deflated data set is inflated into memory, at most
/// readLimits().maxDecodedBytes plus 16 MiB for the header.
DicomFile parseDicomFile(const std::filesystem::path& path, const ParseRequest& request = {});

/// The bytes of `range` (of the file, or of file.inflated), at most `count` of them from its
/// start; Error naming the file when they cannot be read.
std::vector<std::uint8_t> readRange(const std::filesystem::path& path, const DicomFile& file,
                                    const ByteRange& range, std::uint64_t count);

} // namespace volclip::io::detail::dicom
