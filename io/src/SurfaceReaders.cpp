// Cortical surfaces: FreeSurfer's binary triangle format (read here; its counts checked against
// the file before anything is allocated) and GIfTI (through nifticlib's GIfTI library, whose
// header is read first without the data so that its dimensions can be checked against the file).

#include "MeshReaders.h"

#include "ReaderSupport.h"

// A C library whose header has no extern "C" of its own.
extern "C" {
#include <gifti/gifti_io.h>
}

#include <expat.h>
#include <zlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

/// More vertices or triangles than any cortical surface has (a pial surface has about 150 000
/// vertices, a high-resolution one a few million); a lying header is refused above it.
constexpr std::uint64_t kMaxSurfaceElements = std::uint64_t(1) << 27;

std::vector<std::uint8_t> readAll(const fs::path& path)
{
    requireRegularFile(path);
    FileInput input(path, 0, Compression::None);
    std::vector<std::uint8_t> bytes(std::size_t(input.maxRemaining()));
    input.readExactly(bytes.data(), bytes.size(), "surface data");
    return bytes;
}

std::uint32_t bigEndian32(const std::uint8_t* p)
{
    return std::uint32_t(p[0]) << 24 | std::uint32_t(p[1]) << 16 | std::uint32_t(p[2]) << 8 |
           std::uint32_t(p[3]);
}

float bigEndianFloat(const std::uint8_t* p)
{
    const std::uint32_t bits = bigEndian32(p);
    float value;
    std::memcpy(&value, &bits, sizeof value);
    return value;
}

std::string vectorText(const glm::dvec3& v)
{
    std::string text = "(";
    text += numberText(v.x) + ", " + numberText(v.y) + ", " + numberText(v.z);
    return text + ")";
}

/// The volume-info footer after the faces (nibabel's _read_volume_info): the tag 20 (or 2, 0,
/// 20), then the lines "valid = 1", "filename = ...", "volume = W H D", "voxelsize = ...",
/// "xras = ...", "yras = ...", "zras = ...", "cras = X Y Z"; what follows is other tags.
/// The c_ras when the footer is there and valid.
std::optional<glm::dvec3> readVolumeInfo(const fs::path& path, const std::uint8_t* begin,
                                         const std::uint8_t* end)
{
    std::size_t left = std::size_t(end - begin);
    if (left < 4) return std::nullopt;
    const std::uint8_t* p = begin;
    if (bigEndian32(p) == 20) {
        p += 4;
    } else if (left >= 12 && bigEndian32(p) == 2 && bigEndian32(p + 4) == 0 &&
               bigEndian32(p + 8) == 20) {
        p += 12;
    } else {
        return std::nullopt; // another tag (a command line, ...): no volume info
    }
    static constexpr std::array<std::string_view, 8> kKeys = {
        "valid", "filename", "volume", "voxelsize", "xras", "yras", "zras", "cras"};
    bool valid = false;
    glm::dvec3 cras{0.0};
    for (std::string_view key : kKeys) {
        const std::uint8_t* lineEnd = std::find(p, end, std::uint8_t('\n'));
        if (lineEnd == end && key != "cras")
            fail(path, "volume-info footer: truncated before its '" + std::string(key) + "' line");
        const std::string line(reinterpret_cast<const char*>(p), std::size_t(lineEnd - p));
        p = lineEnd == end ? end : lineEnd + 1;
        const std::size_t equals = line.find('=');
        if (equals == std::string::npos || trim(line.substr(0, equals)) != key ||
            line.find('=', equals + 1) != std::string::npos)
            fail(path, "volume-info footer: expected '" + std::string(key) + " = ...', found '" +
                           trim(line.substr(0, 60)) + "'");
        const std::string value = trim(line.substr(equals + 1));
        if (key == "valid") valid = !value.empty() && value[0] == '1';
        if (key == "cras") {
            const std::vector<double> numbers =
                parseNumbers(path, "volume-info footer cras", value);
            if (numbers.size() != 3 || !std::isfinite(numbers[0]) || !std::isfinite(numbers[1]) ||
                !std::isfinite(numbers[2]))
                fail(path, "volume-info footer: cras is not three finite numbers");
            cras = {numbers[0], numbers[1], numbers[2]};
        }
    }
    if (!valid) return std::nullopt;
    return cras;
}

void placeFreeSurfer(const fs::path& path, Mesh& mesh, const std::optional<glm::dvec3>& footer,
                     const std::optional<glm::dvec3>& fromVolume)
{
    const std::optional<glm::dvec3> cras = footer ? footer : fromVolume;
    if (!cras) {
        mesh.space = "tkregister RAS, taken as scanner RAS (no c_ras: no volume-info footer "
                     "and no MGH/MGZ volume)";
        mesh.spaceWarning = path.string() +
                            ": FreeSurfer surface without a c_ras (no volume-info footer, no "
                            ".mgh/.mgz volume): its tkregister RAS is taken as scanner RAS";
        return;
    }
    mesh.space = "scanner RAS (tkregister RAS + c_ras " + vectorText(*cras) + " of " +
                 (footer ? "the volume-info footer" : "the MGH/MGZ volume") + ")";
    const glm::vec3 shift(*cras);
    for (glm::vec3& p : mesh.positions) p += shift;
}

// ---- GIfTI

/// The GIfTI library keeps its settings and its XML parser's state in globals, and this file
/// points the process's stderr elsewhere while it runs (CapturedStderr).
std::mutex& giftiMutex()
{
    static std::mutex mutex;
    return mutex;
}

/// What the library does not check, or does not read as nibabel does, from one pass of expat
/// over the file: each DataArray's Encoding and Endian as written, whether its data lies in a
/// file of its own, and how much data its <Data> holds. The library fills an array from its
/// Dims: ASCII text with fewer numbers leaves zeros, more numbers are dropped, and Base64 of
/// the wrong length is at most a message on stderr; these counts are what catches that.
struct ScannedArray {
    std::string encoding; ///< the attribute as written
    std::string endian;
    std::string dataType;
    std::string externalFile;
    bool integers = false;         ///< an integer DataType: ASCII numbers read with strtol
    std::uint64_t asciiValues = 0; ///< numbers in <Data> (ASCII)
    std::string badToken;          ///< the first thing in ASCII <Data> that is not a number
    std::uint64_t base64Chars = 0; ///< Base64 alphabet characters in <Data>
    std::uint64_t base64Padding = 0;
    int badBase64 = -1; ///< the first character in Base64 <Data> outside Base64 (-1: none)
    /// GZipBase64Binary: the bytes its data inflates to, and whether zlib refused it. What
    /// the library decodes is checked against these: its own complaints go only to stderr.
    std::uint64_t inflatedBytes = 0;
    bool inflateFailed = false;
    struct Inflater;
    std::shared_ptr<Inflater> inflater;
};

/// Base64 decoded and inflated as it is scanned, only to count the bytes.
struct ScannedArray::Inflater {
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
    /// The decoded bytes so far through zlib.
    void flush(ScannedArray& array)
    {
        if (input.empty()) return;
        if (!ready || ended) { // no zlib, or bytes after the end of the stream
            array.inflateFailed = true;
            input.clear();
            return;
        }
        unsigned char out[1 << 16];
        stream.next_in = input.data();
        stream.avail_in = static_cast<uInt>(input.size());
        while (stream.avail_in > 0 && !ended) {
            stream.next_out = out;
            stream.avail_out = sizeof out;
            const int status = inflate(&stream, Z_NO_FLUSH);
            array.inflatedBytes += sizeof out - stream.avail_out;
            if (status == Z_STREAM_END) {
                ended = true;
            } else if (status != Z_OK && status != Z_BUF_ERROR) {
                array.inflateFailed = true;
                ended = true;
            } else if (status == Z_BUF_ERROR && stream.avail_in > 0 && stream.avail_out > 0) {
                array.inflateFailed = true;
                ended = true;
            }
        }
        if (ended && stream.avail_in > 0) array.inflateFailed = true; // data after the stream
        input.clear();
    }
};

struct GiftiScan {
    std::vector<ScannedArray> arrays;
    bool inArray = false;
    bool inData = false;
    std::string token; ///< the ASCII number being read (expat may split text anywhere)
};

/// The canonical names of GIfTI's encodings and byte orders, and the long names that nibabel
/// reads and writes as well (nibabel's own test file base64bin.gii has Encoding=
/// "GIFTI_ENCODING_B64BIN" Endian="GIFTI_ENDIAN_LITTLE"), which nifticlib's library takes for
/// "Undefined".
constexpr std::array<std::pair<std::string_view, std::string_view>, 6> kGiftiAliases = {{
    {"GIFTI_ENCODING_ASCII", "ASCII"},
    {"GIFTI_ENCODING_B64BIN", "Base64Binary"},
    {"GIFTI_ENCODING_B64GZ", "GZipBase64Binary"},
    {"GIFTI_ENCODING_EXTBIN", "ExternalFileBinary"},
    {"GIFTI_ENDIAN_BIG", "BigEndian"},
    {"GIFTI_ENDIAN_LITTLE", "LittleEndian"},
}};

std::string canonicalName(const std::string& name)
{
    for (const auto& [alias, canonical] : kGiftiAliases)
        if (name == alias) return std::string(canonical);
    return name;
}

bool isBase64Char(unsigned char c)
{
    return std::isalnum(c) || c == '+' || c == '/';
}

void finishToken(GiftiScan& scan)
{
    if (scan.token.empty()) return;
    ScannedArray& array = scan.arrays.back();
    const char* begin = scan.token.c_str();
    char* end = nullptr;
    errno = 0;
    if (array.integers)
        (void)std::strtoll(begin, &end, 10);
    else
        (void)std::strtod(begin, &end);
    if (end == begin || *end != '\0') {
        if (array.badToken.empty()) array.badToken = scan.token.substr(0, 40);
    } else {
        ++array.asciiValues;
    }
    scan.token.clear();
}

void XMLCALL scanStart(void* user, const XML_Char* name, const XML_Char** attributes)
{
    GiftiScan& scan = *static_cast<GiftiScan*>(user);
    const std::string_view element(name);
    if (element == "DataArray") {
        scan.inArray = true;
        ScannedArray& array = scan.arrays.emplace_back();
        for (const XML_Char** a = attributes; a[0] && a[1]; a += 2) {
            const std::string_view key(a[0]);
            if (key == "Encoding") array.encoding = a[1];
            if (key == "Endian") array.endian = a[1];
            if (key == "DataType") array.dataType = a[1];
            if (key == "ExternalFileName") array.externalFile = a[1];
        }
        array.integers = array.dataType.find("INT") != std::string::npos;
    } else if (element == "Data" && scan.inArray) {
        scan.inData = true;
        scan.token.clear();
    }
}

void XMLCALL scanEnd(void* user, const XML_Char* name)
{
    GiftiScan& scan = *static_cast<GiftiScan*>(user);
    const std::string_view element(name);
    if (element == "Data" && scan.inData) {
        finishToken(scan);
        scan.inData = false;
    } else if (element == "DataArray") {
        scan.inArray = false;
        scan.inData = false;
    }
}

void XMLCALL scanText(void* user, const XML_Char* text, int length)
{
    GiftiScan& scan = *static_cast<GiftiScan*>(user);
    if (!scan.inData) return;
    ScannedArray& array = scan.arrays.back();
    const std::string encoding = canonicalName(array.encoding);
    if (encoding == "ASCII") {
        for (int i = 0; i < length; ++i) {
            const char c = text[i];
            if (std::isspace(static_cast<unsigned char>(c))) {
                finishToken(scan);
            } else if (scan.token.size() < 64) {
                scan.token += c;
            } else if (array.badToken.empty()) {
                array.badToken = scan.token.substr(0, 40) + "...";
            }
        }
    } else if (encoding == "Base64Binary" || encoding == "GZipBase64Binary") {
        const bool gzip = encoding == "GZipBase64Binary";
        if (gzip && !array.inflater) array.inflater = std::make_shared<ScannedArray::Inflater>();
        for (int i = 0; i < length; ++i) {
            const auto c = static_cast<unsigned char>(text[i]);
            if (gzip && isBase64Char(c)) array.inflater->add(c);
            if (isBase64Char(c))
                ++array.base64Chars;
            else if (c == '=')
                ++array.base64Padding;
            else if (!std::isspace(c) && array.badBase64 < 0)
                array.badBase64 = c;
        }
        if (gzip) array.inflater->flush(array);
    }
}

/// The whole file through expat: refused here when it is not well-formed XML.
GiftiScan scanGifti(const fs::path& path, const std::vector<std::uint8_t>& bytes)
{
    GiftiScan scan;
    const std::unique_ptr<std::remove_pointer_t<XML_Parser>, decltype(&XML_ParserFree)> parser(
        XML_ParserCreate(nullptr), &XML_ParserFree);
    if (!parser) fail(path, "cannot read: out of memory for the XML parser");
    XML_SetUserData(parser.get(), &scan);
    XML_SetElementHandler(parser.get(), scanStart, scanEnd);
    XML_SetCharacterDataHandler(parser.get(), scanText);
    constexpr std::size_t kChunk = std::size_t(1) << 20;
    std::size_t offset = 0;
    do {
        const std::size_t length = std::min(kChunk, bytes.size() - offset);
        const bool last = offset + length == bytes.size();
        if (XML_Parse(parser.get(), reinterpret_cast<const char*>(bytes.data() + offset),
                      int(length), last ? 1 : 0) == XML_STATUS_ERROR)
            fail(path, std::string("not a readable GIfTI file (malformed XML: ") +
                           XML_ErrorString(XML_GetErrorCode(parser.get())) + " at line " +
                           std::to_string(XML_GetCurrentLineNumber(parser.get())) + ")");
        offset += length;
    } while (offset < bytes.size());
    return scan;
}

struct GiftiFree {
    void operator()(gifti_image* image) const { gifti_free_image(image); }
};
using GiftiImage = std::unique_ptr<gifti_image, GiftiFree>;

/// What the library read, and the first error line it said on stderr ("" when none): the
/// image decides, the words only explain.
struct GiftiRead {
    GiftiImage image;
    std::string message;
};

GiftiRead readGiftiImage(const std::string& libraryPath, bool withData)
{
    gifti_set_verb(0); // its notes off; its errors it writes at any verbosity (CapturedStderr)
    // Line breaks in Base64 (nibabel's base64bin.gii has them) skipped without a word: anything
    // else outside Base64 the scan has refused already.
    gifti_set_b64_check(GIFTI_B64_CHECK_SKIP);
    CapturedStderr capture("gifti");
    GiftiImage image(gifti_read_image(libraryPath.c_str(), withData ? 1 : 0));
    std::string message = capture.finish("** ");
    return {std::move(image), std::move(message)};
}

/// The file as the library should read it: itself, or, when it uses nibabel's long names for
/// encodings and byte orders, a copy in memory (/proc/self/fd/N of a memfd) with GIfTI's names.
struct LibraryInput {
    FileDescriptor copy;
    std::string path;
};

LibraryInput libraryInput(const fs::path& path, const std::vector<std::uint8_t>& bytes,
                          const GiftiScan& scan)
{
    LibraryInput input;
    input.path = path.string();
    bool aliases = false;
    for (const ScannedArray& array : scan.arrays)
        aliases = aliases || canonicalName(array.encoding) != array.encoding ||
                  canonicalName(array.endian) != array.endian;
    if (!aliases) return input;
    std::string text(bytes.begin(), bytes.end());
    for (const auto& [alias, canonical] : kGiftiAliases)
        for (const char quote : {'"', '\''}) {
            const std::string from = quote + std::string(alias) + quote;
            const std::string to = quote + std::string(canonical) + quote;
            for (std::size_t at = text.find(from); at != std::string::npos;
                 at = text.find(from, at + to.size()))
                text.replace(at, from.size(), to);
        }
    input.copy.fd = ::memfd_create("volclip-gifti", MFD_CLOEXEC);
    if (input.copy.fd < 0) fail(path, std::string("cannot read: ") + std::strerror(errno));
    for (std::size_t done = 0; done < text.size();) {
        const ssize_t wrote = ::write(input.copy.fd, text.data() + done, text.size() - done);
        if (wrote <= 0) fail(path, std::string("cannot read: ") + std::strerror(errno));
        done += std::size_t(wrote);
    }
    input.path = "/proc/self/fd/" + std::to_string(input.copy.fd);
    return input;
}

const char* encodingName(int encoding)
{
    switch (encoding) {
    case GIFTI_ENCODING_ASCII: return "ASCII";
    case GIFTI_ENCODING_B64BIN: return "Base64Binary";
    case GIFTI_ENCODING_B64GZ: return "GZipBase64Binary";
    case GIFTI_ENCODING_EXTBIN: return "ExternalFileBinary";
    default: return "an unknown encoding";
    }
}

/// The scan's record of `array` (by its place in the image; the library keeps every array).
const ScannedArray& scannedArray(const fs::path& path, const gifti_image* image,
                                 const giiDataArray* array, const GiftiScan& scan)
{
    if (image->numDA < 0 || std::size_t(image->numDA) != scan.arrays.size())
        fail(path, "GIfTI: the library found " + std::to_string(image->numDA) +
                       " data arrays, the XML has " + std::to_string(scan.arrays.size()));
    for (int i = 0; i < image->numDA; ++i)
        if (image->darray[i] == array) return scan.arrays[std::size_t(i)];
    fail(path, "GIfTI: a data array the XML does not have");
}

std::string dimsText(const giiDataArray& array)
{
    std::string text;
    for (int d = 0; d < array.num_dim && d < 6; ++d)
        text += (d ? " x " : "") + std::to_string(array.dims[d]);
    return text;
}

/// The surface's data array of `intent` (the first), its shape checked: N x 3 of `what`.
giiDataArray* surfaceArray(const fs::path& path, gifti_image* image, int intent,
                           const std::string& what, std::uint64_t fileBytes, const GiftiScan& scan)
{
    giiDataArray* array = gifti_find_DA(image, intent, 0);
    if (!array) return nullptr;
    const ScannedArray& scanned = scannedArray(path, image, array, scan);
    const std::string name = what + " array";
    if (array->num_dim != 2 || array->dims[1] != 3 || array->dims[0] <= 0)
        fail(path, name + ": expected N x 3 values, found " + std::to_string(array->num_dim) +
                       " dimensions" +
                       (array->num_dim >= 1 ? " (" + dimsText(*array) + ")" : std::string()));
    const std::uint64_t count = std::uint64_t(array->dims[0]);
    if (count > kMaxSurfaceElements)
        fail(path, name + ": " + std::to_string(count) + " rows, more than the " +
                       std::to_string(kMaxSurfaceElements) + " a surface may have");
    if (array->encoding == GIFTI_ENCODING_UNDEF)
        fail(path, name + ": Encoding '" + scanned.encoding.substr(0, 40) +
                       "' is not a GIfTI encoding (ASCII, Base64Binary, GZipBase64Binary or "
                       "ExternalFileBinary)");
    if (array->encoding != GIFTI_ENCODING_ASCII && array->encoding != GIFTI_ENCODING_B64BIN &&
        array->encoding != GIFTI_ENCODING_B64GZ)
        fail(path, name + ": " + encodingName(array->encoding) +
                       " GIfTI data is not read (ASCII, Base64Binary or GZipBase64Binary)");
    if (array->encoding != GIFTI_ENCODING_ASCII && array->endian == GIFTI_ENDIAN_UNDEF)
        fail(path, name + ": Endian '" + scanned.endian.substr(0, 40) +
                       "' is not a GIfTI byte order (BigEndian or LittleEndian)");
    const bool points = intent == NIFTI_INTENT_POINTSET;
    const bool typeOk =
        points ? array->datatype == NIFTI_TYPE_FLOAT32 || array->datatype == NIFTI_TYPE_FLOAT64
               : array->datatype == NIFTI_TYPE_INT32 || array->datatype == NIFTI_TYPE_UINT32;
    if (!typeOk)
        fail(path, name + ": data type " + std::to_string(array->datatype) + " (expected " +
                       (points ? "NIFTI_TYPE_FLOAT32 or FLOAT64" : "NIFTI_TYPE_INT32 or UINT32") +
                       ")");
    // The library counts bytes in int: 2^31 or more of them (2^27 rows of FLOAT64 points are
    // 3.2 GB) overflow it, and more than this process may have cannot be allocated.
    const std::uint64_t values = 3 * count;
    const std::uint64_t bytes = values * (array->datatype == NIFTI_TYPE_FLOAT64 ? 8 : 4);
    const std::uint64_t limit = std::min<std::uint64_t>(std::uint64_t(1) << 31, memoryLimitBytes());
    if (bytes >= limit)
        fail(path, name + ": " + std::to_string(count) + " x 3 values are " +
                       std::to_string(bytes) + " bytes, more than the " +
                       std::to_string(limit - 1) + " a GIfTI data array may have");
    // What the file must hold for the dimensions it claims, before the library allocates them:
    // two characters a value as text, 4/3 of the bytes as Base64, and at most deflate's
    // expansion (1032:1) of the Base64 as gzip.
    const std::uint64_t need = array->encoding == GIFTI_ENCODING_ASCII    ? 2 * values - 1
                               : array->encoding == GIFTI_ENCODING_B64BIN ? (bytes + 2) / 3 * 4
                                                                          : bytes / 1032 * 4 / 3;
    if (need > fileBytes)
        fail(path, name + ": " + std::to_string(count) + " x 3 values (" +
                       encodingName(array->encoding) + ") need at least " + std::to_string(need) +
                       " bytes, the file has " + std::to_string(fileBytes));

    // The data against the dimensions: the count the library does not check.
    const std::string counts = name + ": its GIfTI dimensions " + dimsText(*array) + " are " +
                               std::to_string(values) + " values, ";
    if (array->encoding == GIFTI_ENCODING_ASCII) {
        if (!scanned.badToken.empty())
            fail(path, name + ": '" + scanned.badToken + "' in its ASCII GIfTI data is not " +
                           (scanned.integers ? "an integer" : "a number"));
        if (scanned.asciiValues != values)
            fail(path, counts + "its ASCII data has " + std::to_string(scanned.asciiValues));
    } else {
        if (scanned.badBase64 >= 0)
            fail(path, name + ": character " + std::to_string(scanned.badBase64) + " in its " +
                           encodingName(array->encoding) + " GIfTI data is not Base64");
        const std::uint64_t quads = scanned.base64Chars + scanned.base64Padding;
        if (quads % 4 != 0 || scanned.base64Padding > 2)
            fail(path, name + ": its " + std::string(encodingName(array->encoding)) +
                           " GIfTI data is not whole Base64 (" + std::to_string(quads) +
                           " characters, not a multiple of 4)");
        const std::uint64_t decoded = quads / 4 * 3 - scanned.base64Padding;
        if (array->encoding == GIFTI_ENCODING_B64BIN && decoded != bytes)
            fail(path, counts + std::to_string(bytes) + " bytes; its Base64Binary data has " +
                           std::to_string(decoded));
        if (array->encoding == GIFTI_ENCODING_B64GZ && scanned.inflateFailed)
            fail(path, name + ": its GZipBase64Binary GIfTI data is not zlib data (or has more "
                              "after it)");
        if (array->encoding == GIFTI_ENCODING_B64GZ && scanned.inflatedBytes != bytes)
            fail(path, counts + std::to_string(bytes) +
                           " bytes; its GZipBase64Binary data inflates to " +
                           std::to_string(scanned.inflatedBytes));
    }
    return array;
}

void checkDecoded(const fs::path& path, const giiDataArray* array, const std::string& what)
{
    std::int64_t product = 1;
    for (int d = 0; d < array->num_dim; ++d) product *= array->dims[d];
    if (!array->data || array->nvals != product || array->nvals != 3 * std::int64_t(array->dims[0]))
        fail(path, what + " array: the GIfTI data does not match its dimensions");
}

template <typename T>
T valueAt(const giiDataArray& array, std::size_t row, std::size_t column)
{
    const std::size_t rows = std::size_t(array.dims[0]);
    const std::size_t index =
        array.ind_ord == GIFTI_IND_ORD_COL_MAJOR ? column * rows + row : row * 3 + column;
    return static_cast<const T*>(array.data)[index];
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
    const std::string from = system.dataspace ? system.dataspace : "?";
    const std::string to = system.xformspace ? system.xformspace : "?";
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

bool hasFreeSurferSurfaceMagic(const fs::path& path)
{
    std::FILE* file = std::fopen(path.string().c_str(), "rb");
    if (!file) return false;
    std::uint8_t magic[3] = {0, 0, 0};
    const std::size_t got = std::fread(magic, 1, 3, file);
    std::fclose(file);
    return got == 3 && magic[0] == 0xFF && magic[1] == 0xFF && magic[2] == 0xFE;
}

Mesh readFreeSurferSurface(const fs::path& path, const std::optional<glm::dvec3>& centreRas)
{
    const std::vector<std::uint8_t> bytes = readAll(path);
    return readFreeSurferSurface(path, bytes.data(), bytes.size(), centreRas);
}

Mesh readFreeSurferSurface(const fs::path& path, const std::uint8_t* data, std::size_t size,
                           const std::optional<glm::dvec3>& centreRas)
{
    const std::uint8_t* const end = data + size;
    if (size < 3 || data[0] != 0xFF || data[1] != 0xFF || data[2] != 0xFE)
        fail(path, "not a FreeSurfer triangle surface (no magic bytes FF FF FE)");
    // "created by ...\n\n", read as nibabel does: a line, then the next line.
    const std::uint8_t* p = std::find(data + 3, end, std::uint8_t('\n'));
    if (p != end) p = std::find(p + 1, end, std::uint8_t('\n'));
    if (p == end) fail(path, "truncated: the 'created by' line does not end in two newlines");
    ++p;
    if (end - p < 8) fail(path, "truncated: no vertex and face counts");
    const std::int32_t vertices = std::int32_t(bigEndian32(p));
    const std::int32_t faces = std::int32_t(bigEndian32(p + 4));
    p += 8;
    if (vertices <= 0 || faces <= 0)
        fail(path, std::to_string(vertices) + " vertices and " + std::to_string(faces) +
                       " faces: both must be positive");
    const std::uint64_t need = 12 * (std::uint64_t(vertices) + std::uint64_t(faces));
    const std::uint64_t have = std::uint64_t(end - p);
    if (need > have)
        fail(path, "truncated: " + std::to_string(vertices) + " vertices and " +
                       std::to_string(faces) + " faces need " + std::to_string(need) +
                       " bytes, the file has " + std::to_string(have) + " after its header");

    Mesh mesh;
    mesh.positions.resize(std::size_t(vertices));
    for (std::size_t v = 0; v < mesh.positions.size(); ++v, p += 12) {
        const glm::vec3 position(bigEndianFloat(p), bigEndianFloat(p + 4), bigEndianFloat(p + 8));
        if (!std::isfinite(position.x) || !std::isfinite(position.y) || !std::isfinite(position.z))
            fail(path, "vertex " + std::to_string(v) + " is not finite");
        mesh.positions[v] = position;
    }
    mesh.triangles.resize(std::size_t(faces));
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f, p += 12) {
        const glm::uvec3 t(bigEndian32(p), bigEndian32(p + 4), bigEndian32(p + 8));
        for (int i = 0; i < 3; ++i)
            if (t[i] >= std::uint32_t(vertices))
                fail(path, "face " + std::to_string(f) + ": vertex " +
                               std::to_string(std::int32_t(t[i])) + " is not one of the " +
                               std::to_string(vertices) + " vertices");
        mesh.triangles[f] = t;
    }
    placeFreeSurfer(path, mesh, readVolumeInfo(path, p, end), centreRas);
    return mesh;
}

Mesh readGifti(const fs::path& path)
{
    const std::vector<std::uint8_t> bytes = readAll(path);
    const std::uint64_t fileBytes = bytes.size();
    // Well-formed XML, and what the library is not asked about: data in a file of its own is
    // refused before the library would open that file.
    const GiftiScan scan = scanGifti(path, bytes);
    for (std::size_t i = 0; i < scan.arrays.size(); ++i) {
        const ScannedArray& array = scan.arrays[i];
        if (canonicalName(array.encoding) == "ExternalFileBinary" || !array.externalFile.empty())
            fail(path, "data array " + std::to_string(i) +
                           ": ExternalFileBinary GIfTI data (in a file of its own" +
                           (array.externalFile.empty() ? std::string()
                                                       : ", " + array.externalFile.substr(0, 80)) +
                           ") is not read (ASCII, Base64Binary or GZipBase64Binary)");
    }

    const std::lock_guard lock(giftiMutex());
    const LibraryInput input = libraryInput(path, bytes, scan);
    {
        // The header alone first: its dimensions are checked against the file before the
        // library allocates what they claim.
        const GiftiRead header = readGiftiImage(input.path, false);
        if (!header.image)
            fail(path, "not a readable GIfTI file (" +
                           (header.message.empty() ? "malformed GIfTI header" : header.message) +
                           ")");
        giiDataArray* points = surfaceArray(path, header.image.get(), NIFTI_INTENT_POINTSET,
                                            "NIFTI_INTENT_POINTSET", fileBytes, scan);
        if (!points) fail(path, "no NIFTI_INTENT_POINTSET data array: not a GIfTI surface");
        if (!surfaceArray(path, header.image.get(), NIFTI_INTENT_TRIANGLE, "NIFTI_INTENT_TRIANGLE",
                          fileBytes, scan))
            fail(path, "no NIFTI_INTENT_TRIANGLE data array: points without triangles are not "
                       "a surface");
    }
    const GiftiRead read = readGiftiImage(input.path, true);
    if (!read.image)
        fail(path, "not a readable GIfTI file (its data cannot be decoded: " +
                       (read.message.empty() ? "truncated, a wrong encoding or counts that do "
                                               "not match the data"
                                             : read.message) +
                       ")");
    gifti_image* const image = read.image.get();
    giiDataArray* points =
        surfaceArray(path, image, NIFTI_INTENT_POINTSET, "NIFTI_INTENT_POINTSET", fileBytes, scan);
    giiDataArray* triangles =
        surfaceArray(path, image, NIFTI_INTENT_TRIANGLE, "NIFTI_INTENT_TRIANGLE", fileBytes, scan);
    if (!points || !triangles) fail(path, "the surface's data arrays changed between reads");
    checkDecoded(path, points, "NIFTI_INTENT_POINTSET");
    checkDecoded(path, triangles, "NIFTI_INTENT_TRIANGLE");

    Mesh mesh;
    const std::size_t vertexCount = std::size_t(points->dims[0]);
    mesh.positions.resize(vertexCount);
    const std::optional<glm::dmat4> transform = giftiTransform(path, *points, mesh.space);
    for (std::size_t v = 0; v < vertexCount; ++v) {
        glm::dvec3 position;
        for (int k = 0; k < 3; ++k)
            position[k] = points->datatype == NIFTI_TYPE_FLOAT64
                              ? valueAt<double>(*points, v, std::size_t(k))
                              : double(valueAt<float>(*points, v, std::size_t(k)));
        if (transform) position = glm::dvec3(*transform * glm::dvec4(position, 1.0));
        if (!std::isfinite(position.x) || !std::isfinite(position.y) ||
            !std::isfinite(position.z) ||
            std::max({std::abs(position.x), std::abs(position.y), std::abs(position.z)}) >
                double(std::numeric_limits<float>::max()))
            fail(path, "vertex " + std::to_string(v) + " is not finite");
        mesh.positions[v] = glm::vec3(position);
    }
    const std::size_t triangleCount = std::size_t(triangles->dims[0]);
    mesh.triangles.resize(triangleCount);
    for (std::size_t f = 0; f < triangleCount; ++f) {
        glm::uvec3 t;
        for (int k = 0; k < 3; ++k) {
            // INT32 and UINT32 alike: a negative index is a huge unsigned one, refused below.
            t[k] = valueAt<std::uint32_t>(*triangles, f, std::size_t(k));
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
