#include "DicomParser.h"

#include "ReaderSupport.h"

#include "volclip/io/ReadLimits.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <string_view>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io::detail::dicom {

namespace {

constexpr std::uint32_t kUndefinedLength = 0xffffffffu;
constexpr Tag kItem = makeTag(0xfffe, 0xe000);
constexpr Tag kItemDelimitation = makeTag(0xfffe, 0xe00d);
constexpr Tag kSequenceDelimitation = makeTag(0xfffe, 0xe0dd);
constexpr Tag kTransferSyntaxUid = makeTag(0x0002, 0x0010);
/// Items of one sequence kept at most (DICOMDIR records): far more than any DICOMDIR holds.
constexpr std::size_t kMaxKeptItems = std::size_t(1) << 20;
/// An inflated data set may exceed the decoded-size limit by this much: its header.
constexpr std::uint64_t kInflatedHeaderBytes = std::uint64_t(16) << 20;

std::uint16_t groupOf(Tag tag)
{
    return std::uint16_t(tag >> 16);
}

/// The value representations of PS3.5 §6.2 (Table 6.2-1).
bool isKnownVr(const char* vr)
{
    static constexpr std::array<std::string_view, 34> kVrs = {
        "AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
        "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
        "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
    const std::string_view code(vr, 2);
    return std::find(kVrs.begin(), kVrs.end(), code) != kVrs.end();
}

bool looksLikeVr(const char* vr)
{
    return vr[0] >= 'A' && vr[0] <= 'Z' && vr[1] >= 'A' && vr[1] <= 'Z';
}

/// VRs whose explicit element has 2 reserved bytes and a 4-byte length (PS3.5 §7.1.2).
bool hasLongLength(const char* vr)
{
    static constexpr std::array<std::string_view, 13> kLong = {
        "OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
    return std::find(kLong.begin(), kLong.end(), std::string_view(vr, 2)) != kLong.end();
}

struct Encoding {
    bool explicitVr = true;
    bool bigEndian = false;
};

/// The bytes the parser reads: a file through a window (element by element, a seek and a read
/// each would cost more system calls than the rest of a folder's scan), or bytes in memory.
class Source {
public:
    Source(std::FILE* file, std::uint64_t size) : file_(file), size_(size) {}
    explicit Source(const std::vector<std::uint8_t>& bytes)
        : memory_(bytes.data()), size_(bytes.size())
    {
    }

    std::uint64_t size() const { return size_; }

    /// False when [at, at + count) is not all inside the source.
    bool read(std::uint64_t at, void* out, std::size_t count)
    {
        if (at > size_ || count > size_ - at) return false;
        if (memory_) {
            std::memcpy(out, memory_ + at, count);
            return true;
        }
        const auto inWindow = [&] {
            return at >= windowAt_ && at - windowAt_ + count <= window_.size();
        };
        if (!inWindow() && count <= kWindowBytes) {
            window_.resize(kWindowBytes);
            const bool sought = fseeko(file_, off_t(at), SEEK_SET) == 0;
            window_.resize(sought ? std::fread(window_.data(), 1, window_.size(), file_) : 0);
            windowAt_ = at;
        }
        if (inWindow()) {
            std::memcpy(out, window_.data() + (at - windowAt_), count);
            return true;
        }
        return fseeko(file_, off_t(at), SEEK_SET) == 0 && std::fread(out, 1, count, file_) == count;
    }

private:
    static constexpr std::size_t kWindowBytes = 16384;
    std::FILE* file_ = nullptr;
    const std::uint8_t* memory_ = nullptr;
    std::uint64_t size_ = 0;
    std::vector<std::uint8_t> window_;
    std::uint64_t windowAt_ = 0;
};

/// One element's header (PS3.5 §7.1.1-7.1.3, items and delimiters §7.5).
struct Header {
    Tag tag = 0;
    char vr[2] = {0, 0}; // explicit VR elements only
    std::uint64_t at = 0;
    std::uint64_t valueAt = 0;
    std::uint32_t length = 0;

    bool undefinedLength() const { return length == kUndefinedLength; }
    bool hasVr(const char* code) const { return vr[0] == code[0] && vr[1] == code[1]; }
};

class Parser {
public:
    Parser(const fs::path& path, Source& source, const ParseRequest& request, DicomFile& out)
        : path_(path), source_(source), request_(request), out_(out)
    {
    }

    /// The file meta information from `at` (group 0002, explicit VR little endian whatever the
    /// data set's encoding, PS3.10 §7.1); returns where the data set starts.
    std::uint64_t meta(std::uint64_t at)
    {
        Tag previous = 0;
        while (at + 8 <= source_.size() && number(at, 2, false) == 0x0002) {
            const Header e = header(at, source_.size(), {true, false});
            requireAscending(e, previous);
            previous = e.tag;
            if (e.undefinedLength())
                damaged(e, "has an undefined length in the file meta information");
            requireInside(e, source_.size(), false);
            if (e.tag == kTransferSyntaxUid) out_.transferSyntax = text(e.valueAt, e.length);
            at = e.valueAt + e.length;
        }
        return at;
    }

    /// The data set from `at` to the end of the source, up to the pixel data.
    void dataSet(std::uint64_t at, Encoding encoding)
    {
        elements(at, source_.size(), encoding, 0, Scope::TopLevel, &out_.values, &request_.keep);
    }

    std::uint32_t number(std::uint64_t at, std::size_t bytes, bool bigEndian)
    {
        unsigned char raw[4] = {};
        if (!source_.read(at, raw, bytes)) truncated(at);
        std::uint32_t value = 0;
        for (std::size_t i = 0; i < bytes; ++i)
            value |= std::uint32_t(raw[bigEndian ? bytes - 1 - i : i]) << (8 * i);
        return value;
    }

private:
    enum class Scope {
        TopLevel,        // to the end of the source; stops after the pixel data
        Item,            // an item of defined length: to its end
        ItemToDelimiter, // an item of undefined length: to its item delimitation item
    };

    /// A value as text without its padding (PS3.5 §6.2: spaces, or a NUL after a UID).
    std::string text(std::uint64_t at, std::uint64_t length)
    {
        std::string value(std::size_t(std::min<std::uint64_t>(length, kMaxKeptValueBytes)), '\0');
        if (!value.empty() && !source_.read(at, value.data(), value.size())) truncated(at);
        while (!value.empty() && (value.back() == '\0' || value.back() == ' ')) value.pop_back();
        return value;
    }

    /// The header at `at`, inside [.., end): `end` is the end of the source or of the
    /// defined-length item or sequence that holds the element.
    Header header(std::uint64_t at, std::uint64_t end, Encoding encoding)
    {
        Header e;
        e.at = at;
        if (at + 8 > source_.size()) truncated(at);
        e.tag = makeTag(std::uint16_t(number(at, 2, encoding.bigEndian)),
                        std::uint16_t(number(at + 2, 2, encoding.bigEndian)));
        if (at + 8 > end) damaged(e, "starts too close to the end of the item that holds it");
        if (groupOf(e.tag) == 0xfffe) {
            // Items and delimiters: a 4-byte length and no VR in every encoding (§7.5).
            e.length = number(at + 4, 4, encoding.bigEndian);
            e.valueAt = at + 8;
        } else if (encoding.explicitVr) {
            if (!source_.read(at + 4, e.vr, 2)) truncated(at);
            if (!looksLikeVr(e.vr)) damaged(e, "has no value representation");
            if (!isKnownVr(e.vr))
                damaged(e, "has an unknown value representation '" + std::string(e.vr, 2) + "'");
            if (hasLongLength(e.vr)) {
                if (at + 12 > source_.size()) truncated(at);
                if (at + 12 > end)
                    damaged(e, "starts too close to the end of the item that holds it");
                e.length = number(at + 8, 4, encoding.bigEndian);
                e.valueAt = at + 12;
            } else {
                e.length = number(at + 6, 2, encoding.bigEndian);
                e.valueAt = at + 8;
            }
        } else {
            e.length = number(at + 4, 4, encoding.bigEndian);
            e.valueAt = at + 8;
        }
        return e;
    }

    /// A defined length inside the source and inside `end` (PS3.5 §7.5.1: an element of a
    /// defined-length item or sequence ends within it). `mayBeShort`: the top-level pixel data,
    /// which may run past the end of a cut file (the pixel reader refuses that, naming how
    /// much is there).
    void requireInside(const Header& e, std::uint64_t end, bool mayBeShort)
    {
        if (e.undefinedLength()) return;
        const std::uint64_t size = source_.size();
        if (e.valueAt + e.length > size && !mayBeShort)
            damaged(e, "says " + std::to_string(e.length) + " bytes, the file (truncated?) has " +
                           std::to_string(size > e.valueAt ? size - e.valueAt : 0) + " left");
        if (e.valueAt + e.length > end && end < size)
            damaged(e, "runs past the end of the item or sequence that holds it");
    }

    /// PS3.5 §7.1: the elements of a data set ascend by tag, and each occurs once.
    void requireAscending(const Header& e, Tag previous)
    {
        if (previous == 0 || e.tag > previous) return;
        if (e.tag == previous) damaged(e, "occurs twice in one data set");
        damaged(e, "follows " + tagText(previous) +
                       " (the elements of a data set ascend by tag, PS3.5 §7.1)");
    }

    /// The elements from `at` to `end` (or to the item delimitation item); returns the position
    /// after the last. Keeps the values of `keepTags` into `keep`.
    std::uint64_t elements(std::uint64_t at, std::uint64_t end, Encoding encoding, int depth,
                           Scope scope, Values* keep, const std::vector<Tag>* keepTags)
    {
        Tag previous = 0;
        for (;;) {
            if (at >= end) {
                if (scope != Scope::ItemToDelimiter) return at;
                if (end >= source_.size())
                    fail(path_, "damaged DICOM: the file ends inside an item of undefined length "
                                "(no item delimitation item)");
                fail(path_, "damaged DICOM: an item of undefined length runs past the end of the "
                            "sequence that holds it");
            }
            // Elements past the pixel data's tag (padding, signatures) are not read at all.
            if (scope == Scope::TopLevel && at + 4 <= source_.size() &&
                makeTag(std::uint16_t(number(at, 2, encoding.bigEndian)),
                        std::uint16_t(number(at + 2, 2, encoding.bigEndian))) > kPixelData)
                return at;
            const Header e = header(at, end, encoding);
            if (groupOf(e.tag) == 0xfffe) {
                if (scope == Scope::ItemToDelimiter && e.tag == kItemDelimitation) return e.valueAt;
                damaged(e, "is an item or delimiter outside a sequence");
            }
            requireAscending(e, previous);
            previous = e.tag;
            const bool topLevel = scope == Scope::TopLevel;
            at = element(e, end, encoding, depth, topLevel, keep, keepTags);
            if (topLevel && e.tag == kPixelData) return at;
        }
    }

    /// One element whose header is `e`; returns the position after it.
    std::uint64_t element(const Header& e, std::uint64_t end, Encoding encoding, int depth,
                          bool topLevel, Values* keep, const std::vector<Tag>* keepTags)
    {
        const bool pixelData = e.tag == kPixelData;
        const bool kept = keep && keepTags &&
                          std::find(keepTags->begin(), keepTags->end(), e.tag) != keepTags->end();
        const bool itemsKept = topLevel && request_.itemsOf != 0 && e.tag == request_.itemsOf;
        requireInside(e, end, topLevel && pixelData);
        if (topLevel && (e.tag == kFloatPixelData || e.tag == kDoubleFloatPixelData))
            out_.floatPixelData = true;
        if (pixelData && e.undefinedLength()) {
            PixelDataPlace* place = topLevel ? &out_.pixelData : nullptr;
            if (place) {
                place->found = true;
                place->encapsulated = true;
                place->vr = std::string(e.vr[0] ? e.vr : "", e.vr[0] ? 2 : 0);
            }
            return fragments(e, end, encoding, place);
        }
        bool sequence = false;
        Encoding inside = encoding;
        if (e.undefinedLength()) {
            if (encoding.explicitVr && e.hasVr("UN")) {
                // An undefined-length UN holds a sequence in implicit VR little endian
                // (PS3.5 §6.2.2 note).
                inside = {false, false};
            } else if (encoding.explicitVr && !e.hasVr("SQ")) {
                damaged(e, "has an undefined length");
            }
            // Implicit VR: an undefined length is a sequence's (§7.5.1).
            sequence = true;
        } else {
            // An implicit VR data set does not say which elements are sequences: only the one
            // whose items are kept is read as one, the others are skipped whole.
            sequence = encoding.explicitVr ? e.hasVr("SQ") : itemsKept;
        }
        if (kept) {
            Value& value = (*keep)[e.tag];
            value.bigEndian = encoding.bigEndian;
            value.sequence = sequence;
            if (!sequence) {
                if (e.length > kMaxKeptValueBytes)
                    damaged(e, "is " + std::to_string(e.length) + " bytes long, more than the " +
                                   std::to_string(kMaxKeptValueBytes) +
                                   " bytes volclip reads of it");
                value.bytes.resize(e.length);
                if (e.length > 0 && !source_.read(e.valueAt, value.bytes.data(), e.length))
                    truncated(e.valueAt);
            }
        }
        if (pixelData && topLevel) {
            PixelDataPlace& place = out_.pixelData;
            place.found = true;
            place.vr = std::string(e.vr[0] ? e.vr : "", e.vr[0] ? 2 : 0);
            place.value = {e.valueAt, e.length};
            const std::uint64_t size = source_.size();
            place.available =
                std::min<std::uint64_t>(e.length, size > e.valueAt ? size - e.valueAt : 0);
            return e.valueAt + place.available;
        }
        if (!sequence) return e.valueAt + e.length;
        if (depth + 1 > kMaxSequenceDepth)
            fail(path_, "damaged DICOM: sequences nested more than " +
                            std::to_string(kMaxSequenceDepth) + " deep");
        std::vector<Values>* items = itemsKept ? &out_.items : nullptr;
        if (e.undefinedLength()) return items_(e.valueAt, end, true, inside, depth + 1, items);
        items_(e.valueAt, e.valueAt + e.length, false, inside, depth + 1, items);
        return e.valueAt + e.length;
    }

    /// The items of a sequence from `at`: to `end` (a defined length) or, with `toDelimiter`,
    /// to its sequence delimitation item; returns the position after it.
    std::uint64_t items_(std::uint64_t at, std::uint64_t end, bool toDelimiter, Encoding encoding,
                         int depth, std::vector<Values>* items)
    {
        for (;;) {
            if (!toDelimiter && at >= end) return at;
            if (toDelimiter && at >= end) {
                if (end >= source_.size())
                    fail(path_, "damaged DICOM: the file ends inside a sequence of undefined "
                                "length (no sequence delimitation item)");
                fail(path_, "damaged DICOM: a sequence of undefined length runs past the end of "
                            "the item that holds it");
            }
            const Header item = header(at, end, encoding);
            if (toDelimiter && item.tag == kSequenceDelimitation) return item.valueAt;
            if (item.tag != kItem) damaged(item, "stands where a sequence item belongs");
            requireInside(item, end, false);
            Values* keep = nullptr;
            if (items) {
                if (items->size() >= kMaxKeptItems)
                    fail(path_, "damaged DICOM: more than " + std::to_string(kMaxKeptItems) +
                                    " items in one sequence");
                keep = &items->emplace_back();
            }
            const std::vector<Tag>* keepTags = items ? &request_.keepInItems : nullptr;
            if (item.undefinedLength()) {
                at = elements(item.valueAt, end, encoding, depth, Scope::ItemToDelimiter, keep,
                              keepTags);
            } else {
                elements(item.valueAt, item.valueAt + item.length, encoding, depth, Scope::Item,
                         keep, keepTags);
                at = item.valueAt + item.length;
            }
        }
    }

    /// Encapsulated pixel data (PS3.5 §A.4): items of defined length, the first the basic
    /// offset table, up to the sequence delimitation item. Records them in `place` when given.
    std::uint64_t fragments(const Header& e, std::uint64_t end, Encoding encoding,
                            PixelDataPlace* place)
    {
        std::uint64_t at = e.valueAt;
        bool first = true;
        for (;;) {
            if (at >= end) {
                if (end >= source_.size())
                    fail(path_, "damaged DICOM: the file ends inside the encapsulated pixel data "
                                "(no sequence delimitation item)");
                fail(path_, "damaged DICOM: encapsulated pixel data runs past the end of the "
                            "item that holds it");
            }
            const Header item = header(at, end, encoding);
            if (item.tag == kSequenceDelimitation) return item.valueAt;
            if (item.tag != kItem) damaged(item, "stands where a pixel data fragment belongs");
            if (item.undefinedLength())
                damaged(item, "is a pixel data fragment of undefined length");
            requireInside(item, end, false);
            if (place) {
                const ByteRange range{item.valueAt, item.length};
                if (first)
                    place->offsetTable = range;
                else
                    place->fragments.push_back(range);
            }
            first = false;
            at = item.valueAt + item.length;
        }
    }

    [[noreturn]] void truncated(std::uint64_t at)
    {
        fail(path_, "damaged DICOM: the file ends inside an element header (byte " +
                        std::to_string(at) + ")");
    }

    [[noreturn]] void damaged(const Header& e, const std::string& problem)
    {
        fail(path_, "damaged DICOM: element " + tagText(e.tag) + " " + problem);
    }

    const fs::path& path_;
    Source& source_;
    const ParseRequest& request_;
    DicomFile& out_;
};

struct FileCloser {
    void operator()(std::FILE* file) const { std::fclose(file); }
};

/// The rest of the file from `at`, a deflate stream (PS3.5 §A.5: RFC 1951, without a zlib
/// wrapper; one with is taken too), inflated: its first `cap` bytes at most (all of it when it
/// is shorter); `capped` says whether it had more.
std::vector<std::uint8_t> inflateRest(const fs::path& path, std::FILE* file, std::uint64_t at,
                                      std::uint64_t size, std::uint64_t cap, bool& capped)
{
    capped = false;
    std::vector<std::uint8_t> input(std::size_t(std::min<std::uint64_t>(size - at, 1 << 18)));
    if (fseeko(file, off_t(at), SEEK_SET) != 0) fail(path, "cannot be read");
    std::uint64_t left = size - at;
    std::size_t got =
        std::fread(input.data(), 1, std::min<std::uint64_t>(input.size(), left), file);
    left -= got;
    // A zlib header (RFC 1950 §2.2): CM 8 in the low nibble, the first two bytes a multiple of 31.
    const bool wrapped =
        got >= 2 && (input[0] & 0x0f) == 8 && ((unsigned(input[0]) << 8) | input[1]) % 31 == 0;
    z_stream stream{};
    if (inflateInit2(&stream, wrapped ? 15 : -15) != Z_OK) fail(path, "cannot initialise zlib");
    struct End {
        z_stream* s;
        ~End() { inflateEnd(s); }
    } end{&stream};
    std::vector<std::uint8_t> out;
    std::vector<std::uint8_t> chunk(1 << 18);
    stream.next_in = input.data();
    stream.avail_in = uInt(got);
    for (;;) {
        stream.next_out = chunk.data();
        stream.avail_out = uInt(chunk.size());
        const int status = inflate(&stream, Z_NO_FLUSH);
        const std::size_t produced = chunk.size() - stream.avail_out;
        const std::size_t kept = std::size_t(std::min<std::uint64_t>(produced, cap - out.size()));
        out.insert(out.end(), chunk.begin(), chunk.begin() + std::ptrdiff_t(kept));
        if (out.size() >= cap) {
            // What is wanted of it: the rest is not inflated.
            capped = status != Z_STREAM_END || kept < produced;
            break;
        }
        if (status == Z_STREAM_END) break;
        if (status == Z_NEED_DICT || status == Z_DATA_ERROR || status == Z_MEM_ERROR)
            fail(path, std::string("damaged DICOM: the deflated data set is corrupt (") +
                           (stream.msg ? stream.msg : "inflate failed") + ")");
        if (stream.avail_in == 0) {
            // A stream cut short: what was inflated is parsed, and a cut element refused there.
            if (left == 0) break;
            got = std::fread(input.data(), 1, std::min<std::uint64_t>(input.size(), left), file);
            if (got == 0) break;
            left -= got;
            stream.next_in = input.data();
            stream.avail_in = uInt(got);
        } else if (status == Z_BUF_ERROR && produced == 0) {
            fail(path, "damaged DICOM: the deflated data set is corrupt");
        }
    }
    return out;
}

bool plausibleFirstGroup(std::uint16_t group)
{
    // A data set starts with the command or meta group, a DICOMDIR's group or group 0008
    // (their group lengths (gggg,0000) included).
    return group == 0x0000 || group == 0x0002 || group == 0x0004 || group == 0x0008;
}

} // namespace

std::string tagText(Tag tag)
{
    char text[16];
    std::snprintf(text, sizeof text, "(%04x,%04x)", unsigned(tag >> 16), unsigned(tag & 0xffff));
    return text;
}

DicomFile parseDicomFile(const fs::path& path, const ParseRequest& request)
{
    std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb"));
    if (!file) fail(path, std::string("cannot open: ") + std::strerror(errno));
    std::error_code error;
    const std::uint64_t size = fs::file_size(path, error);
    if (error) fail(path, "cannot be read: " + error.message());
    DicomFile out;
    Source source(file.get(), size);
    Parser parser(path, source, request, out);

    std::uint64_t at = 0;
    char marker[4] = {};
    if (source.read(128, marker, 4) && std::equal(marker, marker + 4, "DICM")) at = 132;
    // The meta information follows the preamble; some files have it without the preamble.
    char vr[2] = {};
    if (at + 8 <= size && parser.number(at, 2, false) == 0x0002 && source.read(at + 4, vr, 2) &&
        looksLikeVr(vr)) {
        out.hasMeta = true;
        at = parser.meta(at);
    }

    if (out.transferSyntax.empty()) {
        // No transfer syntax: guess the encoding from the first element as GDCM does (explicit
        // when bytes 4-5 are a VR, big endian when the group reads swapped).
        if (at == size) {
            if (at == 0) fail(path, "not a DICOM file (it is empty)");
            fail(path, "damaged DICOM: no data set after the file meta information (cut short?)");
        } else {
            if (at + 8 > size)
                fail(path, "not a DICOM file (too short for a data element after byte " +
                               std::to_string(at) + ")");
            unsigned char first[6] = {};
            source.read(at, first, 6);
            const std::uint16_t little = std::uint16_t(first[0] | first[1] << 8);
            const std::uint16_t big = std::uint16_t(first[0] << 8 | first[1]);
            const bool explicitVr = looksLikeVr(reinterpret_cast<const char*>(first + 4));
            // A data set starts with a low group: one whose low byte reads zero and high byte
            // not (0x0800) is group 0008 in big endian.
            const bool bigEndian = first[0] == 0 && first[1] != 0;
            // Without the marker and the meta information only the start of the file says
            // whether it is DICOM at all.
            if (at == 0 && !plausibleFirstGroup(bigEndian ? big : little))
                fail(path, "not a DICOM file (no DICM marker at byte 128, and no data element "
                           "at its start)");
            if (bigEndian && !explicitVr)
                fail(path, "not a DICOM file (implicit VR big endian is no DICOM encoding)");
            out.transferSyntax = !explicitVr ? kImplicitVrLittleEndian
                                 : bigEndian ? kExplicitVrBigEndian
                                             : kExplicitVrLittleEndian;
        }
    }
    const std::string& syntax = out.transferSyntax;
    out.explicitVr = syntax != kImplicitVrLittleEndian;
    out.bigEndian = syntax == kExplicitVrBigEndian;
    out.deflated = syntax == kDeflatedExplicitVrLittleEndian;
    // Any other transfer syntax (encapsulated, or unknown to volclip) encodes its data set in
    // explicit VR little endian (PS3.5 §A.4). One that says explicit VR over a data set whose
    // first element has none is read as implicit VR, as GDCM and pydicom do.
    if (out.explicitVr && !out.bigEndian && !out.deflated && at + 6 <= size) {
        char firstVr[2] = {};
        source.read(at + 4, firstVr, 2);
        if (!looksLikeVr(firstVr)) out.explicitVr = false;
    }

    // Nothing after the meta information: a file cut short (every SOP instance has elements).
    if (out.hasMeta && at == size)
        fail(path, "damaged DICOM: no data set after the file meta information (cut short?)");
    if (!out.deflated) {
        parser.dataSet(at, {out.explicitVr, out.bigEndian});
        return out;
    }
    // The header first (no real one comes near kHeaderInflateBytes); for the pixel data, the
    // data set again up to the pixel data's end, within the decoded-size limit: what follows it
    // (padding, another gigabyte of zeros) is never inflated.
    const DicomFile before = out;
    const std::uint64_t limit = readLimits().maxDecodedBytes + kInflatedHeaderBytes;
    const auto overLimit = [&](const std::string& what) {
        fail(path, "the deflated data set inflates to more than " + memorySizeText(limit) + what +
                       " (the decoded-size limit and " + memorySizeText(kInflatedHeaderBytes) +
                       " for the header; raise it with --max-memory or " + kMaxMemoryVariable +
                       ")");
    };
    const auto parseInflated = [&](std::uint64_t cap, bool& capped) {
        auto bytes = std::make_shared<std::vector<std::uint8_t>>(
            inflateRest(path, file.get(), at, size, cap, capped));
        out = before;
        Source memory(*bytes);
        Parser inner(path, memory, request, out);
        inner.dataSet(0, {true, false});
        return bytes;
    };
    bool capped = false;
    std::shared_ptr<std::vector<std::uint8_t>> inflated;
    try {
        inflated = parseInflated(std::min(kHeaderInflateBytes, limit), capped);
    } catch (const Error&) {
        if (!capped) throw;
        // A header that runs past the first part: a scan says so, a read inflates what the
        // limit allows and parses it again.
        if (request.headerOnly && kHeaderInflateBytes < limit)
            fail(path, "the deflated data set's header runs past its first " +
                           memorySizeText(kHeaderInflateBytes) + " (no header is so long)");
        if (request.headerOnly) overLimit("");
        inflated = parseInflated(limit, capped);
        if (capped && !out.pixelData.found) overLimit("");
    }
    const PixelDataPlace& pixels = out.pixelData;
    const std::uint64_t pixelsEnd = pixels.value.offset + pixels.value.length;
    if (!request.headerOnly && capped && pixels.found && !pixels.encapsulated &&
        pixelsEnd > inflated->size()) {
        if (pixelsEnd > limit) overLimit(" up to its pixel data's end");
        inflated = parseInflated(pixelsEnd, capped);
    }
    out.inflated = std::move(inflated);
    return out;
}

std::vector<std::uint8_t> readRange(const fs::path& path, const DicomFile& file,
                                    const ByteRange& range, std::uint64_t count)
{
    const std::uint64_t wanted = std::min(range.length, count);
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(wanted));
    if (file.inflated) {
        const std::vector<std::uint8_t>& data = *file.inflated;
        if (range.offset > data.size() || wanted > data.size() - range.offset)
            fail(path,
                 "truncated: expected " + std::to_string(wanted) + " bytes of pixel data, got " +
                     std::to_string(range.offset < data.size() ? data.size() - range.offset : 0));
        std::memcpy(bytes.data(), data.data() + range.offset, bytes.size());
        return bytes;
    }
    std::unique_ptr<std::FILE, FileCloser> in(std::fopen(path.c_str(), "rb"));
    if (!in) fail(path, std::string("cannot open: ") + std::strerror(errno));
    if (fseeko(in.get(), off_t(range.offset), SEEK_SET) != 0)
        fail(path, std::string("cannot seek: ") + std::strerror(errno));
    const std::size_t got = std::fread(bytes.data(), 1, bytes.size(), in.get());
    if (got != bytes.size())
        fail(path, "truncated: expected " + std::to_string(wanted) + " bytes of pixel data, got " +
                       std::to_string(got));
    return bytes;
}

} // namespace volclip::io::detail::dicom
