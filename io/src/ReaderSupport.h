#pragma once

// Shared plumbing of the image readers: bounded, read-only file input (plain or deflate), size
// checks done before any allocation, byte order and scalar conversion. Not public API.

#include "volclip/core/Error.h"
#include "volclip/io/RawImage.h"

#include <array>
#include <bit>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace volclip::io::detail {

/// Largest voxel count a reader accepts: far beyond any MR volume, small enough that a lying
/// header cannot make us allocate without bound.
inline constexpr std::uint64_t kMaxVoxels = std::uint64_t(1) << 31;

/// How a file's name reads in messages.
std::string displayName(const std::filesystem::path& path);

/// Throw Error("<path>: <message>").
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& message);

/// Throw a clear Error when `path` is missing or is not a regular file.
void requireRegularFile(const std::filesystem::path& path);

/// A number as messages show it: 10 significant digits, exponent when large or small.
std::string numberText(double value);

std::string toLower(std::string_view text);
/// `text` without white space of any kind at its ends (volclip::trim with kWhiteSpace): for
/// header text, where a line may end in "\r".
std::string trim(std::string_view text);
/// Lower-case name of the file with all its extensions, e.g. ".nii.gz" for "A.b.nii.gz" gives
/// the last two when the last is ".gz", otherwise the last one.
std::string lowerExtension(const std::filesystem::path& path);

/// Text of a file as a message quotes it: at most `maxChars` bytes of it (then "..."), control
/// characters and bytes that are not UTF-8 escaped (volclip::oneLine), between single quotes.
/// File text never reaches a message raw: a newline in an attribute, a binary footer.
std::string quotedText(std::string_view text, std::size_t maxChars = 40);
/// The same without the quotes, for a name shown in a field (a GIfTI coordinate space).
std::string shownText(std::string_view text, std::size_t maxChars = 40);

/// Whether the file starts with the gzip magic bytes.
bool hasGzipMagic(const std::filesystem::path& path);

enum class Compression { None, Deflate };

/// Sequential read-only input from a file starting at a byte offset, optionally inflating a zlib
/// or gzip stream (concatenated gzip members included).
class FileInput {
public:
    FileInput(const std::filesystem::path& path, std::uint64_t offset, Compression compression);
    ~FileInput();
    FileInput(const FileInput&) = delete;
    FileInput& operator=(const FileInput&) = delete;

    /// Reads up to `count` bytes; fewer only at the end of the data. Throws Error on a corrupt
    /// compressed stream or a read error.
    std::size_t read(void* destination, std::size_t count);
    /// Reads exactly `count` bytes or throws Error("<path>: truncated: expected ... of <what>").
    void readExactly(void* destination, std::size_t count, const std::string& what);
    void skip(std::uint64_t count, const std::string& what);
    /// Upper bound of the bytes still readable: what is left of the file, times deflate's
    /// maximum expansion when compressed. Lets a header be checked before allocating.
    std::uint64_t maxRemaining() const;
    bool isCompressed() const { return compression_ == Compression::Deflate; }

private:
    std::size_t readCompressed(std::uint8_t* destination, std::size_t count);

    std::filesystem::path path_;
    std::FILE* file_ = nullptr;
    std::uint64_t fileBytesLeft_ = 0;
    Compression compression_;
    struct Inflater;
    std::unique_ptr<Inflater> inflater_;
};

/// A regular file read whole into memory: what a reader that needs all of a file (a surface)
/// works on. Read rather than mapped: a mapped file that another program truncates while it is
/// read ends the process with SIGBUS; a read one is only short.
class WholeFile {
public:
    /// Throws Error naming `path` when it is not a regular file, cannot be read, or is larger
    /// than the memory the process may have.
    explicit WholeFile(const std::filesystem::path& path);

    const std::uint8_t* data() const { return bytes_.data(); }
    std::size_t size() const { return bytes_.size(); }

private:
    std::vector<std::uint8_t> bytes_;
};

/// Voxel count of `dims`, or Error when a dimension is not positive or the count is absurd.
std::uint64_t checkedVoxelCount(const std::filesystem::path& path,
                                const std::array<std::int64_t, 3>& dims);

/// Read `bytes` bytes of voxel data into a new buffer after checking that the input can hold
/// them; the message of a short read says how many bytes were found.
std::vector<std::uint8_t> readVoxelBytes(FileInput& input, std::uint64_t bytes,
                                         const std::filesystem::path& path);

/// Reverse the byte order of each `elementSize`-byte element.
void swapBytes(std::vector<std::uint8_t>& bytes, std::size_t elementSize);

/// Text header of an attached-or-detached header format: the lines up to the first empty line
/// (or the end of the file) and the byte offset just after that empty line. Refuses headers
/// above a sane size and binary content.
struct TextHeader {
    std::vector<std::string> lines;
    std::uint64_t dataOffset = 0;
    bool endedByBlankLine = false;
};
TextHeader readTextHeader(const std::filesystem::path& path, bool stopAtBlankLine,
                          const std::string& stopAfterKeyPrefix = {});

/// Parse whitespace-separated numbers; Error naming `field` when one is not a number.
std::vector<double> parseNumbers(const std::filesystem::path& path, const std::string& field,
                                 std::string_view text);
std::int64_t parseInteger(const std::filesystem::path& path, const std::string& field,
                          std::string_view text);

template <typename T>
T loadScalar(const std::uint8_t* bytes)
{
    T value;
    std::memcpy(&value, bytes, sizeof(T));
    return value;
}

/// Call `visit(index, storedValue)` for each voxel, converting from the image's scalar type
/// once per image instead of once per voxel.
template <typename Visit>
void forEachStored(const RawImage& raw, Visit&& visit)
{
    auto run = [&](auto tag) {
        using T = decltype(tag);
        const std::size_t count = raw.bytes.size() / sizeof(T);
        const std::uint8_t* data = raw.bytes.data();
        for (std::size_t i = 0; i < count; ++i)
            visit(i, double(loadScalar<T>(data + i * sizeof(T))));
    };
    switch (raw.type) {
    case ScalarType::UInt8: run(std::uint8_t{}); break;
    case ScalarType::Int8: run(std::int8_t{}); break;
    case ScalarType::UInt16: run(std::uint16_t{}); break;
    case ScalarType::Int16: run(std::int16_t{}); break;
    case ScalarType::UInt32: run(std::uint32_t{}); break;
    case ScalarType::Int32: run(std::int32_t{}); break;
    case ScalarType::Float32: run(float{}); break;
    case ScalarType::Float64: run(double{}); break;
    }
}

/// Frame `frame` (>= 0) of a NIfTI file; an Error when the file has fewer.
/// Write `header` then `data` to `temporary` (the writers' atomic temporary of `target`),
/// gzip-compressed or not. Throws Error naming `target` when it cannot be written.
void writeHeaderAndData(const std::filesystem::path& target, const std::filesystem::path& temporary,
                        const std::vector<std::uint8_t>& header,
                        const std::vector<std::uint8_t>& data, bool compressed);

/// Error naming `path` when `bytes` of decoded data (`what`: "voxel data", "the vertex and
/// triangle arrays", ...) exceed readLimits().maxDecodedBytes, saying how much is needed and how
/// to raise the limit; or exceed the memory this process may have (memoryLimitBytes). Called from
/// the header's claims, before anything is allocated or inflated.
void requireDecodedSize(const std::filesystem::path& path, std::uint64_t bytes,
                        const std::string& what);

/// Whether `path` lies inside `folder` once both are resolved through their symlinks (the part
/// of `path` that does not exist is taken as written, `..` included). Opens neither.
bool isInsideFolder(const std::filesystem::path& folder, const std::filesystem::path& path);

/// The data file `named` by the header `header` under its key `key` ("data file",
/// "ElementDataFile", ...), as it lies beside the header (`named` relative to the header's
/// folder, or absolute). Error naming the header and what it gave when that lies, after
/// symlinks, outside the header's folder and readLimits().allowOutsideData is off; the file is
/// not opened, and nothing of it (its size, whether it exists) reaches the message.
std::filesystem::path dataFileInside(const std::filesystem::path& header,
                                     const std::filesystem::path& named, const std::string& key,
                                     const std::string& holder = "header");

/// A file descriptor closed when it goes.
struct FileDescriptor {
    int fd = -1;
    FileDescriptor() = default;
    explicit FileDescriptor(int f) : fd(f) {}
    FileDescriptor(const FileDescriptor&) = delete;
    FileDescriptor& operator=(const FileDescriptor&) = delete;
    FileDescriptor(FileDescriptor&& other) noexcept;
    ~FileDescriptor();
};

/// What a third-party library (libgiftiio, GDCM's decoders, libjpeg, OpenJPEG) writes to stderr
/// whatever it is told: while one lives, stderr (fd 2) points at an anonymous file, so that bad
/// input gives volclip's one line and the library's words can go into it, never raw onto the
/// terminal. One capture at a time in the process (it holds a mutex; the window is the library
/// call, milliseconds); another thread's writes to stderr in that window land in the capture
/// too, so what was captured only words an error and never decides one.
class CapturedStderr {
public:
    explicit CapturedStderr(const char* name);
    ~CapturedStderr();
    CapturedStderr(const CapturedStderr&) = delete;
    CapturedStderr& operator=(const CapturedStderr&) = delete;

    /// stderr back as it was; the first non-empty line written (of those starting with
    /// `prefix`, without it, when a prefix is given), trimmed and at most 200 characters; ""
    /// when none.
    std::string finish(const std::string& prefix = {});

private:
    void restore();

    std::unique_lock<std::mutex> lock_;
    FileDescriptor capture_;
    int saved_ = -1;
};

/// io::memoryLimitBytes (RawImage.h), as the readers call it.
using io::memoryLimitBytes;

RawImage readNifti(const std::filesystem::path& path, int frame);
RawImage readNrrd(const std::filesystem::path& path);
/// Frame `frame` (>= 0) of a FreeSurfer MGH file (.mgh, or gzipped .mgz / .mgh.gz).
RawImage readMgh(const std::filesystem::path& path, int frame);

struct NrrdReadOptions {
    /// Accept a leading axis without space direction (kind `list`) of any size in a 4D file: the
    /// layers of a 3D Slicer segmentation. Otherwise only 3D scalar images are read.
    bool allowLeadingList = false;
    /// false: parse the header only (image.bytes stays empty).
    bool readVoxels = true;
};
/// A NRRD file as stored: the image (with `listSize` values per voxel, interleaved, when the
/// file has a leading list axis), the axis kinds in lower case, and the `key:=value` pairs.
struct NrrdContents {
    RawImage image;
    std::int64_t listSize = 1;
    std::vector<std::string> kinds;
    std::map<std::string, std::string> keyValues;
};
NrrdContents readNrrdContents(const std::filesystem::path& path, const NrrdReadOptions& options);
RawImage readMetaImage(const std::filesystem::path& path);
/// A DICOM folder's series (`series` as ImageReadOptions::series) or a single DICOM file.
RawImage readDicom(const std::filesystem::path& path, const std::string& series);

} // namespace volclip::io::detail
