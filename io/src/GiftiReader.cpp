// GIfTI surfaces (the GIfTI 1.0 format, gifti.projects.nitrc.org) through nifticlib's GIfTI
// library (Debian libgiftiio). volclip's own passes of expat over the file's bytes check what
// the library does not: the size of each piece of the file's markup, the surface arrays'
// attributes, their declared sizes against the memory limit (a first pass, up to the second
// surface array's start tag, so that this comes before anything is inflated or allocated),
// and the data's counts against the dimensions. The second, full pass writes the document the
// library parses: the two surface arrays alone, their attributes as the scan read them, their
// coordinate systems and data, and nothing else (no comment, metadata, label table or other
// array).
//
// That copy is what keeps the library linear in the file. The library feeds expat 2 KiB to
// 1 MiB at a time, its buffer following each DataArray's declared size whatever
// gifti_set_xml_buf_size said, and expat before 2.6 tokenizes a token that spans several feeds
// again from its start at each one: one long comment or attribute would cost the square of its
// length (a 1 MiB comment fed 2 KiB at a time, about a second). In the copy every token is a
// few dozen bytes; only character data is long, and expat hands that on as it comes.

#include "MeshReaders.h"

#include "ReaderSupport.h"

#include "volclip/io/ReadLimits.h"

// A C library whose header has no extern "C" of its own.
extern "C" {
#include <gifti/gifti_io.h>
}

#include <expat.h>
#include <zlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

/// The longest tag (with all its attributes), comment, processing instruction or declaration,
/// and the longest text of an element other than <Data>, a GIfTI file may have. GIfTI's own
/// are names, numbers and short metadata.
constexpr std::size_t kMaxMarkupBytes = std::size_t(1) << 20;
/// How much of the file expat is given at a time: a token that ends within kMaxMarkupBytes is
/// then tokenized at most twice, and one that does not is refused after the next feed.
constexpr std::size_t kFeedBytes = std::size_t(1) << 20;
/// Bytes of the library's copy written at a time.
constexpr std::size_t kCopyBuffer = std::size_t(1) << 20;

const std::string kTooLong =
    ": volclip reads at most 1 MiB of any one tag, comment or text of a GIfTI file";

enum class Encoding { Ascii, Base64, GzipBase64, External };

/// GIfTI's names of its encodings, and the long names nibabel reads and writes as well (its
/// test file base64bin.gii has Encoding="GIFTI_ENCODING_B64BIN"), which the library takes for
/// "Undefined".
std::optional<Encoding> encodingNamed(std::string_view name)
{
    if (name == "ASCII" || name == "GIFTI_ENCODING_ASCII") return Encoding::Ascii;
    if (name == "Base64Binary" || name == "GIFTI_ENCODING_B64BIN") return Encoding::Base64;
    if (name == "GZipBase64Binary" || name == "GIFTI_ENCODING_B64GZ") return Encoding::GzipBase64;
    if (name == "ExternalFileBinary" || name == "GIFTI_ENCODING_EXTBIN") return Encoding::External;
    return std::nullopt;
}

const char* encodingName(Encoding encoding)
{
    switch (encoding) {
    case Encoding::Ascii: return "ASCII";
    case Encoding::Base64: return "Base64Binary";
    case Encoding::GzipBase64: return "GZipBase64Binary";
    case Encoding::External: return "ExternalFileBinary";
    }
    return "";
}

int libraryEncoding(Encoding encoding)
{
    switch (encoding) {
    case Encoding::Ascii: return GIFTI_ENCODING_ASCII;
    case Encoding::Base64: return GIFTI_ENCODING_B64BIN;
    case Encoding::GzipBase64: return GIFTI_ENCODING_B64GZ;
    case Encoding::External: return GIFTI_ENCODING_EXTBIN;
    }
    return GIFTI_ENCODING_UNDEF;
}

/// A decimal number as GIfTI writes counts and offsets, blanks around it allowed.
std::optional<std::uint64_t> wholeNumber(std::string_view text)
{
    const std::string trimmed = trim(text);
    if (trimmed.empty() || trimmed.size() > 18) return std::nullopt;
    std::uint64_t value = 0;
    const auto [end, error] =
        std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), value);
    if (error != std::errc() || end != trimmed.data() + trimmed.size()) return std::nullopt;
    return value;
}

/// Base64 decoded and inflated as it is scanned, only to count the bytes; never more than
/// `cap` of them (the array's declared size: one inflate call past it says enough).
struct Inflater {
    z_stream stream{};
    bool ready = false;
    bool ended = false;
    std::uint32_t bits = 0;
    int bitCount = 0;
    std::vector<unsigned char> input;
    Inflater() { ready = inflateInit(&stream) == Z_OK; }
    Inflater(const Inflater&) = delete;
    Inflater& operator=(const Inflater&) = delete;
    ~Inflater()
    {
        if (ready) inflateEnd(&stream);
    }
    void add(unsigned char c)
    {
        const int value = std::isupper(c)   ? c - 'A'
                          : std::islower(c) ? c - 'a' + 26
                          : std::isdigit(c) ? c - '0' + 52
                          : c == '+'        ? 62
                                            : 63;
        bits = (bits << 6) | std::uint32_t(value);
        bitCount += 6;
        if (bitCount >= 8) {
            bitCount -= 8;
            input.push_back(static_cast<unsigned char>((bits >> bitCount) & 0xff));
        }
    }
};

/// A surface array (the first NIFTI_INTENT_POINTSET or NIFTI_INTENT_TRIANGLE) as the scan
/// read it: its attributes checked, and how much data its <Data> holds. The library fills an
/// array from its dimensions whatever the data: ASCII text with fewer numbers leaves zeros,
/// more numbers are dropped, and Base64 of the wrong length is at most a message on stderr;
/// these counts are what catches that.
struct SurfaceArray {
    std::size_t index = 0; ///< among the file's DataArrays
    bool points = false;
    std::string name; ///< "NIFTI_INTENT_POINTSET array", as messages name it
    Encoding encoding = Encoding::Ascii;
    bool bigEndian = false;
    std::string dataType; ///< NIFTI_TYPE_FLOAT32, ...
    int libraryType = 0;
    std::size_t valueBytes = 4;
    bool columnMajor = false;
    std::uint64_t rows = 0;
    std::string externalFile;
    std::uint64_t externalOffset = 0;

    std::uint64_t values() const { return 3 * rows; }
    std::uint64_t bytes() const { return values() * valueBytes; }
    bool integers() const { return !points; }

    std::uint64_t asciiValues = 0; ///< numbers in <Data> (ASCII)
    std::string badToken;          ///< the first thing in ASCII <Data> that is not a number
    std::uint64_t base64Chars = 0; ///< Base64 alphabet characters in <Data>
    std::uint64_t base64Padding = 0;
    int badBase64 = -1; ///< the first character in Base64 <Data> outside Base64 (-1: none)
    /// GZipBase64Binary: the bytes its data inflates to (up to one step past its declared
    /// size), and whether zlib refused it.
    std::uint64_t inflatedBytes = 0;
    bool inflateFailed = false;
    std::unique_ptr<Inflater> inflater;
};

/// What a GIfTI file's elements are to the scan; only Gifti, Array, Transform, TransformPart
/// and Data of a surface array go into the library's copy.
enum class Element { Gifti, Array, Transform, TransformPart, Data, Other };

struct OpenElement {
    Element element = Element::Other;
    int array = -1; ///< into GiftiScan::arrays
    bool copied = false;
    std::string name;
    std::uint64_t textBytes = 0;
};

/// The document the library parses, in memory (a memfd it opens as /proc/self/fd/N).
class LibraryCopy {
public:
    explicit LibraryCopy(const fs::path& path) : path_(path)
    {
        file_.fd = ::memfd_create("volclip-gifti", MFD_CLOEXEC);
        if (file_.fd < 0) fail(path, std::string("cannot read: ") + std::strerror(errno));
        buffer_.reserve(kCopyBuffer + 4096);
    }

    void put(std::string_view text)
    {
        buffer_ += text;
        if (buffer_.size() >= kCopyBuffer) flush();
    }

    /// Character data as XML text: & < > escaped (expat gave them unescaped).
    void putText(std::string_view text)
    {
        while (!text.empty()) {
            const std::size_t special = text.find_first_of("&<>");
            buffer_ += text.substr(0, special);
            if (special == std::string_view::npos) break;
            buffer_ += text[special] == '&' ? "&amp;" : text[special] == '<' ? "&lt;" : "&gt;";
            text.remove_prefix(special + 1);
        }
        if (buffer_.size() >= kCopyBuffer) flush();
    }

    void flush()
    {
        for (std::size_t done = 0; done < buffer_.size();) {
            const ssize_t wrote = ::write(file_.fd, buffer_.data() + done, buffer_.size() - done);
            if (wrote <= 0) fail(path_, std::string("cannot read: ") + std::strerror(errno));
            done += std::size_t(wrote);
        }
        buffer_.clear();
    }

    std::string libraryPath() const { return "/proc/self/fd/" + std::to_string(file_.fd); }

private:
    fs::path path_;
    FileDescriptor file_;
    std::string buffer_;
};

/// What a pass of the scan does: Declared reads the surface arrays' start tags (and checks the
/// markup up to the second), so that their declared sizes are checked before anything is
/// inflated; Full checks and counts everything and writes the library's copy.
enum class Pass { Declared, Full };

struct GiftiScan {
    GiftiScan(const fs::path& p, Pass pass_) : path(p), pass(pass_)
    {
        if (pass == Pass::Full) copy.emplace(p);
    }

    void put(std::string_view text)
    {
        if (copy) copy->put(text);
    }
    void putText(std::string_view text)
    {
        if (copy) copy->putText(text);
    }

    fs::path path;
    Pass pass;
    std::uint64_t fileBytes = 0;
    XML_Parser parser = nullptr;
    /// The first refusal, when a handler met one: expat is stopped and the message thrown once
    /// it has returned (no exception crosses its C frames).
    std::optional<std::string> failure;

    std::vector<OpenElement> open;
    std::size_t arrayCount = 0;
    std::vector<SurfaceArray> arrays; ///< the surface arrays, in the file's order
    int pointsArray = -1;
    int trianglesArray = -1;
    /// Declared: both surface arrays found, the parser stopped on purpose.
    bool complete = false;
    std::string token; ///< the ASCII number being read (expat may split text anywhere)
    std::optional<LibraryCopy> copy;
};

/// Where expat is in the file (the start of the current event, or just past the last one).
std::uint64_t byteIndex(const GiftiScan& scan)
{
    const XML_Index index = XML_GetCurrentByteIndex(scan.parser);
    return index < 0 ? 0 : std::uint64_t(index);
}

/// The current event's markup (a tag, a comment, ...) within kMaxMarkupBytes.
void requireShortMarkup(const GiftiScan& scan, const std::string& what)
{
    const int bytes = XML_GetCurrentByteCount(scan.parser);
    if (bytes > 0 && std::size_t(bytes) > kMaxMarkupBytes)
        fail(scan.path, what + " of " + std::to_string(bytes) + " bytes (at byte " +
                            std::to_string(byteIndex(scan)) + ")" + kTooLong);
}

/// Run a handler's work; a refusal stops expat and is kept for after it has returned.
template <typename Work>
void guarded(void* user, Work&& work)
{
    GiftiScan& scan = *static_cast<GiftiScan*>(user);
    if (scan.failure) return;
    try {
        work(scan);
    } catch (const Error& error) {
        scan.failure = error.what();
    } catch (const std::bad_alloc&) {
        scan.failure = displayName(scan.path) + ": cannot read: out of memory";
    }
    if (scan.failure) XML_StopParser(scan.parser, XML_FALSE);
}

const char* attribute(const XML_Char** attributes, std::string_view key)
{
    for (const XML_Char** a = attributes; a[0] && a[1]; a += 2)
        if (key == a[0]) return a[1];
    return nullptr;
}

/// Memory the surface needs once read, from the arrays' declared sizes, checked before
/// anything of them is inflated or allocated: the arrays as decoded (by the library, or read
/// from their external file), the mesh made of them, and for GZipBase64Binary the library's
/// buffer of the compressed data (sized for the largest such array, 1.01 times it). The
/// arrays' own sizes are those of the file's format; a FreeSurfer surface, whose arrays are
/// read where they lie in the file (its bytes already counted), needs only the mesh.
void requireDeclaredSizes(const GiftiScan& scan)
{
    std::uint64_t bytes = 0;
    std::uint64_t compressedBuffer = 0;
    std::uint64_t vertices = 0, triangles = 0;
    for (const SurfaceArray& array : scan.arrays) {
        bytes += array.bytes();
        (array.points ? vertices : triangles) += array.rows;
        if (array.encoding == Encoding::GzipBase64)
            compressedBuffer = std::max(compressedBuffer, array.bytes() + array.bytes() / 100 + 12);
    }
    requireDecodedSize(scan.path, bytes + meshBytes(vertices, triangles) + compressedBuffer,
                       "surface (its vertex and triangle arrays)");
}

/// A surface array's attributes, checked before its data is read: the shape N x 3, the type,
/// the encoding and byte order, and what the file can hold of the sizes they declare.
SurfaceArray surfaceArray(const GiftiScan& scan, const XML_Char** attributes, bool points)
{
    SurfaceArray array;
    array.index = scan.arrayCount - 1;
    array.points = points;
    array.name = std::string(points ? "NIFTI_INTENT_POINTSET" : "NIFTI_INTENT_TRIANGLE") + " array";
    const auto given = [&](std::string_view key) {
        const char* value = attribute(attributes, key);
        return std::string(value ? value : "");
    };

    const std::string dimensionality = given("Dimensionality");
    const std::optional<std::uint64_t> rows = wholeNumber(given("Dim0"));
    const std::optional<std::uint64_t> columns = wholeNumber(given("Dim1"));
    if (wholeNumber(dimensionality) != 2 || !rows || columns != 3 || *rows == 0)
        fail(scan.path, array.name + ": expected N x 3 values, found Dimensionality " +
                            quotedText(dimensionality) + " with Dim0 " + quotedText(given("Dim0")) +
                            " and Dim1 " + quotedText(given("Dim1")));
    array.rows = *rows;
    if (array.rows > kMaxSurfaceElements)
        fail(scan.path, array.name + ": " + std::to_string(array.rows) + " rows, more than the " +
                            std::to_string(kMaxSurfaceElements) + " a surface may have");

    const std::string encoding = given("Encoding");
    const std::optional<Encoding> known = encodingNamed(encoding);
    if (!known)
        fail(scan.path, array.name + ": Encoding " + quotedText(encoding) +
                            " is not a GIfTI encoding (ASCII, Base64Binary, GZipBase64Binary or "
                            "ExternalFileBinary)");
    array.encoding = *known;
    const std::string endian = given("Endian");
    if (endian == "BigEndian" || endian == "GIFTI_ENDIAN_BIG") {
        array.bigEndian = true;
    } else if (array.encoding != Encoding::Ascii && endian != "LittleEndian" &&
               endian != "GIFTI_ENDIAN_LITTLE") {
        fail(scan.path, array.name + ": Endian " + quotedText(endian) +
                            " is not a GIfTI byte order (BigEndian or LittleEndian)");
    }

    array.dataType = given("DataType");
    if (points &&
        (array.dataType == "NIFTI_TYPE_FLOAT32" || array.dataType == "NIFTI_TYPE_FLOAT64")) {
        array.libraryType =
            array.dataType == "NIFTI_TYPE_FLOAT32" ? NIFTI_TYPE_FLOAT32 : NIFTI_TYPE_FLOAT64;
    } else if (!points &&
               (array.dataType == "NIFTI_TYPE_INT32" || array.dataType == "NIFTI_TYPE_UINT32")) {
        array.libraryType =
            array.dataType == "NIFTI_TYPE_INT32" ? NIFTI_TYPE_INT32 : NIFTI_TYPE_UINT32;
    } else {
        fail(scan.path,
             array.name + ": data type " + quotedText(array.dataType) + " (expected " +
                 (points ? "NIFTI_TYPE_FLOAT32 or FLOAT64" : "NIFTI_TYPE_INT32 or UINT32") + ")");
    }
    array.valueBytes = array.libraryType == NIFTI_TYPE_FLOAT64 ? 8 : 4;

    const std::string order = given("ArrayIndexingOrder");
    array.columnMajor = order == "ColumnMajorOrder";
    if (!order.empty() && order != "RowMajorOrder" && !array.columnMajor)
        fail(scan.path, array.name + ": ArrayIndexingOrder " + quotedText(order) +
                            " is not RowMajorOrder or ColumnMajorOrder");

    if (array.encoding == Encoding::External) {
        array.externalFile = given("ExternalFileName");
        if (array.externalFile.empty())
            fail(scan.path, array.name + ": ExternalFileBinary data without an ExternalFileName");
        const std::string offset = given("ExternalFileOffset");
        const std::optional<std::uint64_t> at = offset.empty() ? 0 : wholeNumber(offset);
        if (!at)
            fail(scan.path, array.name + ": ExternalFileOffset " + quotedText(offset) +
                                " is not a byte offset");
        array.externalOffset = *at;
    }

    // The library counts an array's bytes in int: 2^31 or more of them (2^27 rows of FLOAT64
    // points are 3.2 GB) overflow it.
    const std::uint64_t values = array.values();
    const std::uint64_t bytes = array.bytes();
    const std::uint64_t limit = std::min<std::uint64_t>(std::uint64_t(1) << 31, memoryLimitBytes());
    if (bytes >= limit)
        fail(scan.path, array.name + ": " + std::to_string(array.rows) + " x 3 values are " +
                            std::to_string(bytes) + " bytes, more than the " +
                            std::to_string(limit - 1) + " a GIfTI data array may have");
    // What the file must hold for the dimensions it claims: two characters a value as text,
    // 4/3 of the bytes as Base64, and at most deflate's expansion (1032:1) of the Base64 as
    // gzip. External data is measured against its own file.
    if (array.encoding != Encoding::External) {
        const std::uint64_t need = array.encoding == Encoding::Ascii    ? 2 * values - 1
                                   : array.encoding == Encoding::Base64 ? (bytes + 2) / 3 * 4
                                                                        : bytes / 1032 * 4 / 3;
        if (need > scan.fileBytes)
            fail(scan.path, array.name + ": " + std::to_string(array.rows) + " x 3 values (" +
                                encodingName(array.encoding) + ") need at least " +
                                std::to_string(need) + " bytes, the file has " +
                                std::to_string(scan.fileBytes));
    }
    return array;
}

/// The DataArray start tag as the library is given it: the attributes the scan read, in
/// GIfTI's names. ExternalFileName is left out, so that the library opens no other file.
std::string libraryArrayTag(const SurfaceArray& array)
{
    return std::string("<DataArray Intent=\"") +
           (array.points ? "NIFTI_INTENT_POINTSET" : "NIFTI_INTENT_TRIANGLE") + "\" DataType=\"" +
           array.dataType + "\" ArrayIndexingOrder=\"" +
           (array.columnMajor ? "ColumnMajorOrder" : "RowMajorOrder") +
           "\" Dimensionality=\"2\" Dim0=\"" + std::to_string(array.rows) +
           "\" Dim1=\"3\" Encoding=\"" + encodingName(array.encoding) + "\" Endian=\"" +
           (array.bigEndian ? "BigEndian" : "LittleEndian") + "\">";
}

OpenElement startArray(GiftiScan& scan, const XML_Char** attributes)
{
    ++scan.arrayCount;
    const char* intent = attribute(attributes, "Intent");
    const std::string_view name = intent ? intent : "";
    const bool points = name == "NIFTI_INTENT_POINTSET" && scan.pointsArray < 0;
    const bool triangles = name == "NIFTI_INTENT_TRIANGLE" && scan.trianglesArray < 0;
    // Any other array (a shape, a label, a second POINTSET) is not read: left out of the copy.
    if (!points && !triangles) return {Element::Other, -1, false, "DataArray"};
    scan.arrays.push_back(surfaceArray(scan, attributes, points));
    const int index = int(scan.arrays.size()) - 1;
    (points ? scan.pointsArray : scan.trianglesArray) = index;
    if (scan.pass == Pass::Declared && scan.pointsArray >= 0 && scan.trianglesArray >= 0) {
        scan.complete = true;
        XML_StopParser(scan.parser, XML_FALSE);
    }
    scan.put(libraryArrayTag(scan.arrays.back()));
    return {Element::Array, index, true, "DataArray"};
}

void XMLCALL scanStart(void* user, const XML_Char* name, const XML_Char** attributes)
{
    guarded(user, [&](GiftiScan& scan) {
        const std::string_view element(name);
        for (const XML_Char** a = attributes; a[0] && a[1]; a += 2) {
            const std::size_t bytes = std::strlen(a[1]);
            if (bytes > kMaxMarkupBytes)
                fail(scan.path, "the value of attribute " + quotedText(a[0]) + " of <" +
                                    shownText(element) + "> has " + std::to_string(bytes) +
                                    " bytes (at byte " + std::to_string(byteIndex(scan)) + ")" +
                                    kTooLong);
        }
        requireShortMarkup(scan, "a <" + shownText(element) + "> tag");
        OpenElement open;
        open.name = name;
        if (scan.open.empty()) {
            if (element != "GIFTI")
                fail(scan.path, "not a GIfTI file (its root element is <" + shownText(element) +
                                    ">, not <GIFTI>)");
            open = {Element::Gifti, -1, true, "GIFTI"};
            scan.put("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
                     "<GIFTI Version=\"1.0\" NumberOfDataArrays=\"2\">");
        } else {
            const OpenElement& parent = scan.open.back();
            if (parent.element == Element::Gifti && element == "DataArray") {
                open = startArray(scan, attributes);
            } else if (parent.element == Element::Array) {
                const SurfaceArray& array = scan.arrays[std::size_t(parent.array)];
                if (element == "CoordinateSystemTransformMatrix" && array.points)
                    open = {Element::Transform, parent.array, true, open.name};
                else if (element == "Data")
                    open = {Element::Data, parent.array, array.encoding != Encoding::External,
                            open.name};
            } else if (parent.element == Element::Transform &&
                       (element == "DataSpace" || element == "TransformedSpace" ||
                        element == "MatrixData")) {
                open = {Element::TransformPart, parent.array, true, open.name};
            }
            // (A DataArray's start tag, with its attributes, startArray has written.)
            if (open.copied && open.element != Element::Array) scan.put("<" + open.name + ">");
            if (open.element == Element::Data && open.copied) scan.token.clear();
        }
        scan.open.push_back(std::move(open));
    });
}

bool isBase64Char(unsigned char c)
{
    return std::isalnum(c) || c == '+' || c == '/';
}

void finishToken(GiftiScan& scan, SurfaceArray& array)
{
    if (scan.token.empty()) return;
    const char* begin = scan.token.c_str();
    char* end = nullptr;
    errno = 0;
    if (array.integers())
        (void)std::strtoll(begin, &end, 10);
    else
        (void)std::strtod(begin, &end);
    if (end == begin || *end != '\0') {
        if (array.badToken.empty()) array.badToken = scan.token;
    } else {
        ++array.asciiValues;
    }
    scan.token.clear();
}

/// The decoded bytes so far through zlib, up to one inflate step past the declared size.
void inflateSome(SurfaceArray& array)
{
    Inflater& z = *array.inflater;
    if (z.input.empty()) return;
    if (!z.ready || z.ended) { // no zlib, or bytes after the end of the stream (or the cap)
        if (!z.ready || array.inflatedBytes <= array.bytes()) array.inflateFailed = true;
        z.input.clear();
        return;
    }
    unsigned char out[1 << 16];
    z.stream.next_in = z.input.data();
    z.stream.avail_in = static_cast<uInt>(z.input.size());
    while (z.stream.avail_in > 0 && !z.ended) {
        z.stream.next_out = out;
        z.stream.avail_out = sizeof out;
        const int status = inflate(&z.stream, Z_NO_FLUSH);
        array.inflatedBytes += sizeof out - z.stream.avail_out;
        if (array.inflatedBytes > array.bytes()) {
            z.ended = true; // more than declared: the count says so, the rest is not inflated
        } else if (status == Z_STREAM_END) {
            z.ended = true;
        } else if (status != Z_OK && status != Z_BUF_ERROR) {
            array.inflateFailed = true;
            z.ended = true;
        } else if (status == Z_BUF_ERROR && z.stream.avail_in > 0 && z.stream.avail_out > 0) {
            array.inflateFailed = true;
            z.ended = true;
        }
    }
    // Data after the end of the stream.
    if (z.ended && z.stream.avail_in > 0 && array.inflatedBytes <= array.bytes())
        array.inflateFailed = true;
    z.input.clear();
}

void scanData(GiftiScan& scan, SurfaceArray& array, std::string_view text)
{
    if (array.encoding == Encoding::Ascii) {
        for (const char c : text) {
            if (std::isspace(static_cast<unsigned char>(c))) {
                finishToken(scan, array);
            } else if (scan.token.size() < 64) {
                scan.token += c;
            } else if (array.badToken.empty()) {
                array.badToken = scan.token;
            }
        }
        return;
    }
    const bool gzip = array.encoding == Encoding::GzipBase64;
    if (gzip && !array.inflater) array.inflater = std::make_unique<Inflater>();
    for (const char ch : text) {
        const auto c = static_cast<unsigned char>(ch);
        if (isBase64Char(c)) {
            ++array.base64Chars;
            if (gzip) array.inflater->add(c);
        } else if (c == '=') {
            ++array.base64Padding;
        } else if (!std::isspace(c) && array.badBase64 < 0) {
            array.badBase64 = c;
        }
    }
    if (gzip) inflateSome(array);
}

void XMLCALL scanText(void* user, const XML_Char* text, int length)
{
    guarded(user, [&](GiftiScan& scan) {
        if (scan.open.empty()) return;
        OpenElement& top = scan.open.back();
        const std::string_view piece(text, std::size_t(length));
        if (top.element == Element::Data && top.copied) {
            if (scan.pass == Pass::Declared) return;
            scanData(scan, scan.arrays[std::size_t(top.array)], piece);
            scan.putText(piece);
            return;
        }
        top.textBytes += piece.size();
        if (top.textBytes > kMaxMarkupBytes)
            fail(scan.path, "the text of <" + shownText(top.name) + "> has more than " +
                                std::to_string(kMaxMarkupBytes) + " bytes (at byte " +
                                std::to_string(byteIndex(scan)) + ")" + kTooLong);
        if (top.element == Element::TransformPart) scan.putText(piece);
    });
}

void XMLCALL scanEnd(void* user, const XML_Char* name)
{
    guarded(user, [&](GiftiScan& scan) {
        requireShortMarkup(scan, "an end tag");
        const OpenElement open = std::move(scan.open.back());
        scan.open.pop_back();
        if (open.element == Element::Data && open.copied) {
            SurfaceArray& array = scan.arrays[std::size_t(open.array)];
            finishToken(scan, array);
            if (array.inflater) inflateSome(array);
        }
        if (open.copied) scan.put(std::string("</") + name + ">");
    });
}

void XMLCALL scanComment(void* user, const XML_Char*)
{
    guarded(user, [](GiftiScan& scan) { requireShortMarkup(scan, "a comment"); });
}

void XMLCALL scanInstruction(void* user, const XML_Char*, const XML_Char*)
{
    guarded(user, [](GiftiScan& scan) { requireShortMarkup(scan, "a processing instruction"); });
}

/// Everything else: the XML declaration, the DOCTYPE, CDATA section marks, blanks outside the
/// root element.
void XMLCALL scanOther(void* user, const XML_Char*, int)
{
    guarded(user, [](GiftiScan& scan) { requireShortMarkup(scan, "a declaration"); });
}

void XMLCALL scanEntity(void* user, const XML_Char* name, int, const XML_Char*, int,
                        const XML_Char*, const XML_Char*, const XML_Char*, const XML_Char*)
{
    // Entities would let a small file expand into a large one (and a GIfTI has no use for
    // them): refused, rather than counted.
    guarded(user, [&](GiftiScan& scan) {
        fail(scan.path, "declares the XML entity " + quotedText(name) +
                            " (a GIfTI file has none; entities are not read)");
    });
}

/// What the markup starting at byte `at` is and how long, for the refusal of a token expat
/// has not finished after kMaxMarkupBytes: it reports nothing of a token until its end, and
/// the file is not parsed to that end just to say so.
std::string longMarkup(std::string_view text, std::size_t at)
{
    const std::string_view rest = text.substr(at);
    const auto length = [&](std::string_view end) {
        const std::size_t found = rest.find(end);
        return found == std::string_view::npos
                   ? std::to_string(rest.size()) + " bytes (unfinished at the end of the file)"
                   : std::to_string(found + end.size()) + " bytes";
    };
    const std::string where = " (at byte " + std::to_string(at) + ")";
    if (rest.starts_with("<!--")) return "a comment of " + length("-->") + where;
    if (rest.starts_with("<?")) return "a processing instruction of " + length("?>") + where;
    if (rest.starts_with("<!")) return "a declaration of more than 1 MiB" + where;
    if (!rest.starts_with("<")) return "markup of more than 1 MiB" + where;
    // A tag: its name, then name="value" pairs (quote-aware, as expat reads them).
    const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; };
    std::size_t i = 1;
    while (i < rest.size() && !space(rest[i]) && rest[i] != '>' && rest[i] != '/') ++i;
    const std::string_view element = rest.substr(1, i - 1);
    std::string_view longestName;
    std::size_t longest = 0;
    std::optional<std::size_t> end;
    while (i < rest.size()) {
        while (i < rest.size() && space(rest[i])) ++i;
        if (i < rest.size() && rest[i] == '>') end = i + 1;
        if (i + 1 < rest.size() && rest[i] == '/' && rest[i + 1] == '>') end = i + 2;
        if (end) break;
        const std::size_t nameStart = i;
        while (i < rest.size() && rest[i] != '=' && !space(rest[i]) && rest[i] != '>') ++i;
        const std::string_view attributeName = rest.substr(nameStart, i - nameStart);
        while (i < rest.size() && space(rest[i])) ++i;
        if (i >= rest.size() || rest[i] != '=') break;
        ++i;
        while (i < rest.size() && space(rest[i])) ++i;
        if (i >= rest.size() || (rest[i] != '"' && rest[i] != '\'')) break;
        const std::size_t close = rest.find(rest[i], i + 1);
        const std::size_t valueBytes =
            (close == std::string_view::npos ? rest.size() : close) - i - 1;
        if (valueBytes > longest) {
            longest = valueBytes;
            longestName = attributeName;
        }
        if (close == std::string_view::npos) break;
        i = close + 1;
    }
    const std::string tag = "<" + shownText(element) + ">";
    if (longest > kMaxMarkupBytes)
        return "the value of attribute " + quotedText(longestName) + " of " + tag + " has " +
               std::to_string(longest) + " bytes" + where;
    return "a " + tag + " tag of " + (end ? std::to_string(*end) + " bytes" : "more than 1 MiB") +
           where;
}

/// The data of a surface array against its dimensions: the count the library does not check.
void requireDataMatchesDimensions(const fs::path& path, const SurfaceArray& array)
{
    if (array.encoding == Encoding::External) return; // its file's size is checked on reading
    const std::string encoding = encodingName(array.encoding);
    const std::string counts = array.name + ": its GIfTI dimensions " + std::to_string(array.rows) +
                               " x 3 are " + std::to_string(array.values()) + " values, ";
    if (array.encoding == Encoding::Ascii) {
        if (!array.badToken.empty())
            fail(path, array.name + ": " + quotedText(array.badToken) +
                           " in its ASCII GIfTI data is not " +
                           (array.integers() ? "an integer" : "a number"));
        if (array.asciiValues != array.values())
            fail(path, counts + "its ASCII data has " + std::to_string(array.asciiValues));
        return;
    }
    if (array.badBase64 >= 0)
        fail(path, array.name + ": character " + std::to_string(array.badBase64) + " in its " +
                       encoding + " GIfTI data is not Base64");
    const std::uint64_t quads = array.base64Chars + array.base64Padding;
    if (quads % 4 != 0 || array.base64Padding > 2)
        fail(path, array.name + ": its " + encoding + " GIfTI data is not whole Base64 (" +
                       std::to_string(quads) + " characters, not a multiple of 4)");
    const std::uint64_t decoded = quads / 4 * 3 - array.base64Padding;
    if (array.encoding == Encoding::Base64 && decoded != array.bytes())
        fail(path, counts + std::to_string(array.bytes()) + " bytes; its Base64Binary data has " +
                       std::to_string(decoded));
    if (array.encoding == Encoding::GzipBase64) {
        if (array.inflateFailed)
            fail(path, array.name + ": its GZipBase64Binary GIfTI data is not zlib data (or "
                                    "has more after it)");
        if (array.inflatedBytes > array.bytes())
            fail(path, counts + std::to_string(array.bytes()) +
                           " bytes; its GZipBase64Binary data inflates to more (inflating "
                           "stopped there)");
        if (array.inflatedBytes != array.bytes())
            fail(path, counts + std::to_string(array.bytes()) +
                           " bytes; its GZipBase64Binary data inflates to " +
                           std::to_string(array.inflatedBytes));
    }
}

/// The file through expat, in kFeedBytes pieces: refused here when it is not well-formed XML,
/// not a GIfTI surface, or has markup longer than kMaxMarkupBytes. The Full pass writes the
/// library's copy as it goes; the Declared pass stops at the second surface array.
void scanGifti(GiftiScan& scan, const WholeFile& file)
{
    scan.fileBytes = file.size();
    const std::unique_ptr<std::remove_pointer_t<XML_Parser>, decltype(&XML_ParserFree)> parser(
        XML_ParserCreate(nullptr), &XML_ParserFree);
    if (!parser) fail(scan.path, "cannot read: out of memory for the XML parser");
    scan.parser = parser.get();
    XML_SetUserData(parser.get(), &scan);
    XML_SetElementHandler(parser.get(), scanStart, scanEnd);
    XML_SetCharacterDataHandler(parser.get(), scanText);
    XML_SetCommentHandler(parser.get(), scanComment);
    XML_SetProcessingInstructionHandler(parser.get(), scanInstruction);
    XML_SetEntityDeclHandler(parser.get(), scanEntity);
    XML_SetDefaultHandlerExpand(parser.get(), scanOther);
    const auto* bytes = reinterpret_cast<const char*>(file.data());
    const std::string_view text(bytes ? bytes : "", file.size());
    std::size_t offset = 0;
    do {
        const std::size_t length = std::min(kFeedBytes, text.size() - offset);
        const bool last = offset + length == text.size();
        const XML_Status status =
            XML_Parse(parser.get(), text.data() + offset, int(length), last ? 1 : 0);
        if (scan.failure) throw Error(*scan.failure);
        if (scan.complete) return;
        if (status == XML_STATUS_ERROR)
            fail(scan.path, std::string("not a readable GIfTI file (malformed XML: ") +
                                XML_ErrorString(XML_GetErrorCode(parser.get())) + " at line " +
                                std::to_string(XML_GetCurrentLineNumber(parser.get())) + ")");
        offset += length;
        // Outside a handler the index is just past the last whole token: what follows it is
        // one token expat keeps, and tokenizes again from its start at the next feed.
        const std::uint64_t pending = offset - std::min<std::uint64_t>(offset, byteIndex(scan));
        if (!last && pending > kMaxMarkupBytes)
            fail(scan.path, longMarkup(text, std::size_t(offset - pending)) + kTooLong);
    } while (offset < text.size());
    scan.parser = nullptr;
    if (scan.pass == Pass::Declared) return;

    if (scan.pointsArray < 0)
        fail(scan.path, "no NIFTI_INTENT_POINTSET data array: not a GIfTI surface");
    if (scan.trianglesArray < 0)
        fail(scan.path,
             "no NIFTI_INTENT_TRIANGLE data array: points without triangles are not a surface");
    for (const SurfaceArray& array : scan.arrays) requireDataMatchesDimensions(scan.path, array);
    scan.copy->flush();
}

/// An ExternalFileBinary array's data, as nibabel reads it: raw values of the array's type and
/// byte order at ExternalFileOffset of ExternalFileName, named relative to the GIfTI's folder.
/// A file outside that folder (after symlinks) is refused unopened unless
/// readLimits().allowOutsideData; so is anything but a regular file (a FIFO would block).
std::vector<std::uint8_t> readExternalData(const fs::path& path, const SurfaceArray& array)
{
    const fs::path file =
        dataFileInside(path, array.externalFile, array.name + ": its ExternalFileName");
    std::error_code error;
    const fs::file_type type = fs::status(file, error).type(); // a stat: nothing is opened
    if (type != fs::file_type::regular)
        fail(path,
             array.name + ": its ExternalFileName " + quotedText(array.externalFile, 200) +
                 (type == fs::file_type::not_found ? " does not exist" : " is not a regular file"));
    FileInput input(file, array.externalOffset, Compression::None);
    if (input.maxRemaining() < array.bytes())
        fail(path, array.name + ": its ExternalFileName " + quotedText(array.externalFile, 200) +
                       " has " + std::to_string(input.maxRemaining()) + " bytes after offset " +
                       std::to_string(array.externalOffset) + ", the array needs " +
                       std::to_string(array.bytes()));
    std::vector<std::uint8_t> data(std::size_t(array.bytes()));
    input.readExactly(data.data(), data.size(), "external GIfTI data");
    if (array.bigEndian != (std::endian::native == std::endian::big))
        swapBytes(data, array.valueBytes);
    return data;
}

/// The GIfTI library keeps its settings and its XML parser's state in globals, and the read
/// points the process's stderr elsewhere while it runs (CapturedStderr).
std::mutex& giftiMutex()
{
    static std::mutex mutex;
    return mutex;
}

struct GiftiFree {
    void operator()(gifti_image* image) const { gifti_free_image(image); }
};
using GiftiImage = std::unique_ptr<gifti_image, GiftiFree>;

/// What the library read of the copy, and the first error line it said on stderr ("" when
/// none): the image decides, the words only explain.
struct GiftiRead {
    GiftiImage image;
    std::string message;
};

GiftiRead readGiftiImage(const std::string& libraryPath)
{
    gifti_set_verb(0); // its notes off; its errors it writes at any verbosity (CapturedStderr)
    // Line breaks in Base64 (nibabel's base64bin.gii has them) skipped without a word: anything
    // else outside Base64 the scan has refused already.
    gifti_set_b64_check(GIFTI_B64_CHECK_SKIP);
    // Read up to 1 MiB at a time until the first DataArray; from there the library sizes its
    // buffer by each array itself (2 KiB to 1 MiB), which the copy's short tokens allow.
    gifti_set_xml_buf_size(int(kFeedBytes));
    CapturedStderr capture("gifti");
    GiftiImage image(gifti_read_image(libraryPath.c_str(), 1));
    std::string message = capture.finish("** ");
    return {std::move(image), std::move(message)};
}

/// The library's array for `array`, and that it read the attributes as the scan did.
const giiDataArray& libraryArray(const fs::path& path, const gifti_image& image, std::size_t place,
                                 const SurfaceArray& array)
{
    const giiDataArray* da = image.darray ? image.darray[place] : nullptr;
    if (!da || da->num_dim != 2 || std::uint64_t(da->dims[0]) != array.rows || da->dims[1] != 3 ||
        da->datatype != array.libraryType || da->encoding != libraryEncoding(array.encoding) ||
        (da->ind_ord == GIFTI_IND_ORD_COL_MAJOR) != array.columnMajor)
        fail(path, array.name + ": the GIfTI library read its attributes otherwise");
    if (array.encoding != Encoding::External &&
        (!da->data || std::uint64_t(da->nvals) != array.values() ||
         std::size_t(da->nbyper) != array.valueBytes))
        fail(path, array.name + ": the GIfTI data does not match its dimensions");
    return *da;
}

/// Row `row`, column `column` of an N x 3 array of `T` in either index order.
template <typename T>
T valueAt(const void* data, const SurfaceArray& array, std::size_t row, std::size_t column)
{
    const std::size_t index =
        array.columnMajor ? column * std::size_t(array.rows) + row : row * 3 + column;
    T value;
    std::memcpy(&value, static_cast<const std::uint8_t*>(data) + index * sizeof(T), sizeof(T));
    return value;
}

bool isIdentity(const double (&m)[4][4])
{
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            if (m[r][c] != (r == c ? 1.0 : 0.0)) return false;
    return true;
}

/// The POINTSET's coordinate system transform, when it has one that moves the points.
std::optional<glm::dmat4> giftiTransform(const fs::path& path, const giiDataArray& points,
                                         std::string& space)
{
    space = "scanner RAS (GIfTI coordinates as stored)";
    if (points.numCS < 1 || !points.coordsys || !points.coordsys[0]) return std::nullopt;
    const giiCoordSystem& system = *points.coordsys[0];
    const std::string from = system.dataspace ? shownText(system.dataspace) : "?";
    const std::string to = system.xformspace ? shownText(system.xformspace) : "?";
    bool zero = true;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            if (!std::isfinite(system.xform[r][c]))
                fail(path, "coordinate system transform: not finite numbers");
            zero = zero && system.xform[r][c] == 0.0;
        }
    if (zero || isIdentity(system.xform)) {
        space = "scanner RAS (GIfTI coordinates, " + from + " -> " + to + " by the identity)";
        return std::nullopt;
    }
    if (system.xform[3][0] != 0.0 || system.xform[3][1] != 0.0 || system.xform[3][2] != 0.0 ||
        system.xform[3][3] != 1.0)
        fail(path, "coordinate system transform: its last row is not 0 0 0 1");
    glm::dmat4 m(1.0);
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m[c][r] = system.xform[r][c];
    if (!(std::abs(glm::determinant(m)) > 1e-12))
        fail(path, "coordinate system transform: singular");
    space = "scanner RAS (GIfTI coordinates, transform " + from + " -> " + to + " applied)";
    return m;
}

} // namespace

Mesh readGifti(const fs::path& path)
{
    const WholeFile file(path);
    {
        GiftiScan declared(path, Pass::Declared);
        scanGifti(declared, file);
        if (!declared.arrays.empty()) requireDeclaredSizes(declared);
    }
    GiftiScan scan(path, Pass::Full);
    scanGifti(scan, file);
    const SurfaceArray& points = scan.arrays[std::size_t(scan.pointsArray)];
    const SurfaceArray& triangles = scan.arrays[std::size_t(scan.trianglesArray)];
    std::vector<std::vector<std::uint8_t>> external(scan.arrays.size());
    for (std::size_t i = 0; i < scan.arrays.size(); ++i)
        if (scan.arrays[i].encoding == Encoding::External)
            external[i] = readExternalData(path, scan.arrays[i]);

    const std::lock_guard lock(giftiMutex());
    const GiftiRead read = readGiftiImage(scan.copy->libraryPath());
    if (!read.image || read.image->numDA != 2)
        fail(path, "not a readable GIfTI file (its data cannot be decoded: " +
                       (read.message.empty() ? "truncated, a wrong encoding or counts that do "
                                               "not match the data"
                                             : read.message) +
                       ")");
    const auto data = [&](int index) -> std::pair<const giiDataArray*, const void*> {
        const SurfaceArray& array = scan.arrays[std::size_t(index)];
        const giiDataArray& da = libraryArray(path, *read.image, std::size_t(index), array);
        if (array.encoding == Encoding::External) return {&da, external[std::size_t(index)].data()};
        return {&da, da.data};
    };
    const auto [pointsArray, pointsData] = data(scan.pointsArray);
    const void* trianglesData = data(scan.trianglesArray).second;

    Mesh mesh;
    const std::size_t vertexCount = std::size_t(points.rows);
    mesh.positions.resize(vertexCount);
    const std::optional<glm::dmat4> transform = giftiTransform(path, *pointsArray, mesh.space);
    const bool float64 = points.libraryType == NIFTI_TYPE_FLOAT64;
    for (std::size_t v = 0; v < vertexCount; ++v) {
        glm::dvec3 position;
        for (int k = 0; k < 3; ++k)
            position[k] = float64 ? valueAt<double>(pointsData, points, v, std::size_t(k))
                                  : double(valueAt<float>(pointsData, points, v, std::size_t(k)));
        if (transform) position = glm::dvec3(*transform * glm::dvec4(position, 1.0));
        if (!std::isfinite(position.x) || !std::isfinite(position.y) ||
            !std::isfinite(position.z) ||
            std::max({std::abs(position.x), std::abs(position.y), std::abs(position.z)}) >
                double(std::numeric_limits<float>::max()))
            fail(path, "vertex " + std::to_string(v) + " is not finite");
        mesh.positions[v] = glm::vec3(position);
    }
    const std::size_t triangleCount = std::size_t(triangles.rows);
    mesh.triangles.resize(triangleCount);
    for (std::size_t f = 0; f < triangleCount; ++f) {
        glm::uvec3 t;
        for (int k = 0; k < 3; ++k) {
            // INT32 and UINT32 alike: a negative index is a huge unsigned one, refused below.
            t[k] = valueAt<std::uint32_t>(trianglesData, triangles, f, std::size_t(k));
            if (t[k] >= vertexCount)
                fail(path, "triangle " + std::to_string(f) + ": vertex " +
                               std::to_string(std::int64_t(std::int32_t(t[k]))) +
                               " is not one of the " + std::to_string(vertexCount) + " vertices");
        }
        mesh.triangles[f] = t;
    }
    return mesh;
}

} // namespace volclip::io::detail
