#include "ReaderSupport.h"

#include "volclip/core/Text.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <optional>
#include <new>
#include <sstream>
#include <system_error>
#include <utility>

#include "volclip/core/Message.h"
#include "volclip/io/ReadLimits.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/resource.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

constexpr std::size_t kInputChunk = std::size_t(1) << 18;
// deflate cannot expand data by more than about 1032:1; a little slack covers headers.
constexpr std::uint64_t kMaxDeflateRatio = 1100;
constexpr std::uint64_t kMaxTextHeaderBytes = std::uint64_t(1) << 20;

} // namespace

std::string displayName(const fs::path& path)
{
    return path.string();
}

void fail(const fs::path& path, const std::string& message)
{
    throw Error(displayName(path) + ": " + message);
}

void requireRegularFile(const fs::path& path)
{
    std::error_code error;
    const auto status = fs::status(path, error);
    if (status.type() == fs::file_type::not_found) fail(path, "no such file");
    if (error) fail(path, "cannot open: " + error.message());
    if (status.type() == fs::file_type::directory) fail(path, "is a directory, not an image file");
    if (status.type() != fs::file_type::regular) fail(path, "not a regular file");
}

std::string numberText(double value)
{
    std::ostringstream text;
    text.precision(10);
    text << value;
    return text.str();
}

std::string toLower(std::string_view text)
{
    std::string lower(text);
    for (char& c : lower) c = char(std::tolower(static_cast<unsigned char>(c)));
    return lower;
}

std::string trim(std::string_view text)
{
    return volclip::trim(text, kWhiteSpace);
}

std::string lowerExtension(const fs::path& path)
{
    std::string last = toLower(path.extension().string());
    if (last == ".gz") return toLower(path.stem().extension().string()) + last;
    return last;
}

std::string shownText(std::string_view text, std::size_t maxChars)
{
    if (text.size() <= maxChars) return oneLine(text);
    return oneLine(text.substr(0, maxChars)) + "...";
}

std::string quotedText(std::string_view text, std::size_t maxChars)
{
    return "'" + shownText(text, maxChars) + "'";
}

bool hasGzipMagic(const fs::path& path)
{
    std::FILE* file = std::fopen(path.c_str(), "rb");
    if (!file) return false;
    unsigned char magic[2] = {0, 0};
    const std::size_t got = std::fread(magic, 1, 2, file);
    std::fclose(file);
    return got == 2 && magic[0] == 0x1f && magic[1] == 0x8b;
}

struct FileInput::Inflater {
    z_stream stream{};
    std::vector<std::uint8_t> input = std::vector<std::uint8_t>(kInputChunk);
    bool finished = false;
    bool initialised = false;

    ~Inflater()
    {
        if (initialised) inflateEnd(&stream);
    }
};

FileInput::FileInput(const fs::path& path, std::uint64_t offset, Compression compression)
    : path_(path), compression_(compression)
{
    requireRegularFile(path);
    file_ = std::fopen(path.c_str(), "rb");
    if (!file_) fail(path, std::string("cannot open: ") + std::strerror(errno));
    std::error_code error;
    const std::uint64_t size = fs::file_size(path, error);
    if (error) {
        std::fclose(file_);
        fail(path, "cannot read: " + error.message());
    }
    fileBytesLeft_ = offset < size ? size - offset : 0;
    if (offset > 0 && offset < size && fseeko(file_, off_t(offset), SEEK_SET) != 0) {
        std::fclose(file_);
        fail(path, std::string("cannot seek: ") + std::strerror(errno));
    }
    if (compression == Compression::Deflate) {
        inflater_ = std::make_unique<Inflater>();
        // 15 + 32: accept zlib and gzip wrappers alike.
        if (inflateInit2(&inflater_->stream, 15 + 32) != Z_OK) {
            std::fclose(file_);
            fail(path, "cannot initialise zlib");
        }
        inflater_->initialised = true;
    }
}

WholeFile::WholeFile(const fs::path& path)
{
    requireRegularFile(path);
    // O_NONBLOCK: should the name have become a FIFO since it was looked at, open returns.
    const FileDescriptor file(::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK));
    if (file.fd < 0) fail(path, std::string("cannot open: ") + std::strerror(errno));
    struct stat status {};
    if (::fstat(file.fd, &status) != 0)
        fail(path, std::string("cannot read: ") + std::strerror(errno));
    // What was opened is checked too: the name may have been replaced since it was looked at.
    if (!S_ISREG(status.st_mode)) fail(path, "not a regular file");
    // Against the memory the process may have; the decoded-size limit is for what the file
    // decodes to (a text format is larger than that), which its reader checks.
    const auto size = std::uint64_t(status.st_size);
    if (size > memoryLimitBytes())
        fail(path, "the file has " + memorySizeText(size) + ", more than the " +
                       memorySizeText(memoryLimitBytes()) + " of memory this process may use");
    bytes_.resize(std::size_t(size));
    std::size_t done = 0;
    while (done < bytes_.size()) {
        const ssize_t got = ::read(file.fd, bytes_.data() + done, bytes_.size() - done);
        if (got < 0 && errno == EINTR) continue;
        if (got < 0) fail(path, std::string("cannot read: ") + std::strerror(errno));
        if (got == 0) break; // shorter than it was a moment ago: the reader sees what is there
        done += std::size_t(got);
    }
    bytes_.resize(done);
}

FileInput::~FileInput()
{
    if (file_) std::fclose(file_);
}

std::uint64_t FileInput::maxRemaining() const
{
    if (compression_ == Compression::None) return fileBytesLeft_;
    if (inflater_->finished) return 0;
    return (fileBytesLeft_ + inflater_->stream.avail_in) * kMaxDeflateRatio + (1 << 16);
}

std::size_t FileInput::read(void* destination, std::size_t count)
{
    auto* out = static_cast<std::uint8_t*>(destination);
    if (compression_ == Compression::Deflate) return readCompressed(out, count);
    const std::size_t wanted = std::size_t(std::min<std::uint64_t>(count, fileBytesLeft_));
    const std::size_t got = std::fread(out, 1, wanted, file_);
    if (got < wanted && std::ferror(file_))
        fail(path_, std::string("read error: ") + std::strerror(errno));
    fileBytesLeft_ -= got;
    return got;
}

std::size_t FileInput::readCompressed(std::uint8_t* destination, std::size_t count)
{
    Inflater& z = *inflater_;
    std::size_t produced = 0;
    while (produced < count && !z.finished) {
        if (z.stream.avail_in == 0) {
            const std::size_t wanted =
                std::size_t(std::min<std::uint64_t>(z.input.size(), fileBytesLeft_));
            const std::size_t got = std::fread(z.input.data(), 1, wanted, file_);
            if (got < wanted && std::ferror(file_))
                fail(path_, std::string("read error: ") + std::strerror(errno));
            fileBytesLeft_ -= got;
            if (got == 0) break; // the stream ended early: the caller reports the truncation
            z.stream.next_in = z.input.data();
            z.stream.avail_in = uInt(got);
        }
        // uInt is 32-bit: feed large requests in slices.
        const std::size_t slice = std::min<std::size_t>(count - produced, 1u << 30);
        z.stream.next_out = destination + produced;
        z.stream.avail_out = uInt(slice);
        const int status = inflate(&z.stream, Z_NO_FLUSH);
        produced += slice - z.stream.avail_out;
        if (status == Z_STREAM_END) {
            // gzip allows concatenated members; anything else after the end is ignored.
            if (z.stream.avail_in == 0 && fileBytesLeft_ > 0) {
                const std::size_t got = std::fread(
                    z.input.data(), 1,
                    std::size_t(std::min<std::uint64_t>(z.input.size(), fileBytesLeft_)), file_);
                fileBytesLeft_ -= got;
                z.stream.next_in = z.input.data();
                z.stream.avail_in = uInt(got);
            }
            if (z.stream.avail_in >= 2 && z.stream.next_in[0] == 0x1f &&
                z.stream.next_in[1] == 0x8b) {
                inflateReset(&z.stream);
            } else {
                z.finished = true;
            }
        } else if (status == Z_NEED_DICT || status == Z_DATA_ERROR || status == Z_MEM_ERROR) {
            fail(path_, std::string("corrupt compressed data: ") +
                            (z.stream.msg ? z.stream.msg : "inflate failed"));
        } else if (status == Z_BUF_ERROR && z.stream.avail_in > 0) {
            fail(path_, "corrupt compressed data");
        }
    }
    return produced;
}

void FileInput::readExactly(void* destination, std::size_t count, const std::string& what)
{
    const std::size_t got = read(destination, count);
    if (got < count) {
        fail(path_, "truncated: expected " + std::to_string(count) + " bytes of " + what +
                        ", got " + std::to_string(got));
    }
}

void FileInput::skip(std::uint64_t count, const std::string& what)
{
    std::vector<std::uint8_t> scratch(std::size_t(std::min<std::uint64_t>(count, kInputChunk)));
    std::uint64_t left = count;
    while (left > 0) {
        const std::size_t step = std::size_t(std::min<std::uint64_t>(left, scratch.size()));
        const std::size_t got = read(scratch.data(), step);
        if (got < step) {
            fail(path_, "truncated: expected " + std::to_string(count) + " bytes of " + what +
                            ", got " + std::to_string(count - left + got));
        }
        left -= got;
    }
}

std::uint64_t checkedVoxelCount(const fs::path& path, const std::array<std::int64_t, 3>& dims)
{
    std::uint64_t count = 1;
    for (std::int64_t d : dims) {
        if (d <= 0) {
            fail(path, "invalid dimensions " + std::to_string(dims[0]) + "x" +
                           std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                           " (each must be positive)");
        }
        // Both factors are below 2^31 here, so the product cannot overflow.
        if (std::uint64_t(d) > kMaxVoxels || count * std::uint64_t(d) > kMaxVoxels) {
            fail(path, "dimensions " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                           "x" + std::to_string(dims[2]) + " are too large (more than " +
                           std::to_string(kMaxVoxels) + " voxels)");
        }
        count *= std::uint64_t(d);
    }
    return count;
}

std::vector<std::uint8_t> readVoxelBytes(FileInput& input, std::uint64_t bytes,
                                         const fs::path& path)
{
    const std::uint64_t available = input.maxRemaining();
    if (bytes > available && input.isCompressed()) {
        fail(path, "truncated or corrupt: the header declares " + std::to_string(bytes) +
                       " bytes of voxel data, more than the compressed file can hold");
    }
    if (bytes > available) {
        fail(path, "truncated: expected " + std::to_string(bytes) + " bytes of voxel data, got " +
                       std::to_string(available));
    }
    requireDecodedSize(path, bytes, "voxel data");
    std::vector<std::uint8_t> data;
    try {
        data.resize(std::size_t(bytes));
    } catch (const std::bad_alloc&) {
        fail(path, "not enough memory for " + std::to_string(bytes) + " bytes of voxel data");
    }
    input.readExactly(data.data(), data.size(), "voxel data");
    return data;
}

void requireDecodedSize(const fs::path& path, std::uint64_t bytes, const std::string& what)
{
    const std::uint64_t limit = readLimits().maxDecodedBytes;
    if (bytes > limit) {
        // A limit to suggest: the size needed, rounded up to a whole GiB, MiB or KiB.
        const auto [unit, suffix] =
            bytes >= (std::uint64_t(1) << 30)   ? std::pair(std::uint64_t(1) << 30, "G")
            : bytes >= (std::uint64_t(1) << 20) ? std::pair(std::uint64_t(1) << 20, "M")
                                                : std::pair(std::uint64_t(1) << 10, "K");
        const std::string suggestion = std::to_string((bytes + unit - 1) / unit) + suffix;
        fail(path, "the " + what + " needs " + memorySizeText(bytes) +
                       " decoded, more than the limit of " + memorySizeText(limit) +
                       " (raise it with --max-memory " + suggestion + ", " + kMaxMemoryVariable +
                       "=" + suggestion + " or volclip.set_max_memory)");
    }
    // Linux hands out more memory than it has and kills the process later: ask first.
    const std::uint64_t machine = memoryLimitBytes();
    if (bytes > machine)
        fail(path, "the " + what + " needs " + memorySizeText(bytes) + ", more than the " +
                       memorySizeText(machine) + " of memory this process may use");
}

namespace {

/// `path` made absolute with every symlink among its components followed, as the kernel would
/// follow them (`..` after a link goes up from where the link led), dangling links included:
/// the part after a name that does not exist is taken as written, but a link there is still
/// followed, so that whether an outside file exists decides nothing. nullopt after 40 links
/// (a loop, as ELOOP) or a link that cannot be read.
std::optional<fs::path> resolvedThroughLinks(const fs::path& path)
{
    std::error_code error;
    const fs::path absolute = fs::absolute(path, error);
    if (error) return std::nullopt;
    const fs::path components = absolute.relative_path();
    std::deque<fs::path> left(components.begin(), components.end());
    fs::path done = absolute.root_path();
    int links = 0;
    while (!left.empty()) {
        const fs::path component = left.front();
        left.pop_front();
        if (component.empty() || component == ".") continue;
        if (component == "..") {
            done = done.parent_path();
            continue;
        }
        const fs::path next = done / component;
        if (fs::symlink_status(next, error).type() != fs::file_type::symlink) {
            done = next;
            continue;
        }
        if (++links > 40) return std::nullopt;
        const fs::path target = fs::read_symlink(next, error);
        if (error) return std::nullopt;
        if (target.is_absolute()) done = target.root_path();
        const fs::path relative = target.relative_path();
        left.insert(left.begin(), relative.begin(), relative.end());
    }
    return done;
}

} // namespace

bool isInsideFolder(const fs::path& folder, const fs::path& path)
{
    const std::optional<fs::path> root = resolvedThroughLinks(folder.empty() ? "." : folder);
    const std::optional<fs::path> resolved = resolvedThroughLinks(path);
    if (!root || !resolved) return false;
    // Component by component: /data/a is not inside /data/ab.
    auto r = root->begin();
    auto p = resolved->begin();
    for (; r != root->end(); ++r, ++p) {
        if (r->empty()) continue; // a trailing separator
        if (p == resolved->end() || *p != *r) return false;
    }
    return true;
}

fs::path dataFileInside(const fs::path& header, const fs::path& named, const std::string& key,
                        const std::string& holder)
{
    const fs::path folder = header.has_parent_path() ? header.parent_path() : fs::path(".");
    const fs::path file = named.is_absolute() ? named : folder / named;
    if (!readLimits().allowOutsideData && !isInsideFolder(folder, file))
        fail(header, key + " " + quotedText(named.string(), 200) + " lies outside the " + holder +
                         "'s folder (refused without opening it; "
                         "--allow-outside-data or allow_outside_data=True permits it)");
    return file;
}

FileDescriptor::FileDescriptor(FileDescriptor&& other) noexcept : fd(std::exchange(other.fd, -1)) {}

FileDescriptor::~FileDescriptor()
{
    if (fd >= 0) ::close(fd);
}

namespace {

std::mutex& stderrCaptureMutex()
{
    static std::mutex mutex;
    return mutex;
}

} // namespace

CapturedStderr::CapturedStderr(const char* name) : lock_(stderrCaptureMutex())
{
    std::fflush(stderr);
    capture_.fd = ::memfd_create(name, MFD_CLOEXEC);
    if (capture_.fd < 0) return; // not captured: the library's words reach stderr
    saved_ = ::dup(STDERR_FILENO);
    if (saved_ >= 0 && ::dup2(capture_.fd, STDERR_FILENO) < 0) {
        ::close(saved_);
        saved_ = -1;
    }
}

CapturedStderr::~CapturedStderr()
{
    restore();
}

std::string CapturedStderr::finish(const std::string& prefix)
{
    if (saved_ < 0) return {};
    restore();
    char text[4096];
    const ssize_t got = ::pread(capture_.fd, text, sizeof text, 0);
    if (got <= 0) return {};
    const std::string all(text, std::size_t(got));
    std::string line;
    for (std::size_t start = 0; line.empty() && start < all.size();) {
        std::size_t stop = all.find('\n', start);
        if (stop == std::string::npos) stop = all.size();
        const std::string candidate = trim(std::string_view(all).substr(start, stop - start));
        if (prefix.empty())
            line = candidate;
        else if (candidate.rfind(prefix, 0) == 0)
            line = trim(std::string_view(candidate).substr(prefix.size()));
        start = stop + 1;
    }
    if (line.size() > 200) line = line.substr(0, 200) + "...";
    return line;
}

void CapturedStderr::restore()
{
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, STDERR_FILENO);
    ::close(saved_);
    saved_ = -1;
}

void swapBytes(std::vector<std::uint8_t>& bytes, std::size_t elementSize)
{
    if (elementSize <= 1) return;
    for (std::size_t i = 0; i + elementSize <= bytes.size(); i += elementSize)
        std::reverse(bytes.begin() + std::ptrdiff_t(i),
                     bytes.begin() + std::ptrdiff_t(i + elementSize));
}

TextHeader readTextHeader(const fs::path& path, bool stopAtBlankLine,
                          const std::string& stopAfterKeyPrefix)
{
    FileInput input(path, 0, Compression::None);
    TextHeader header;
    std::string line;
    std::uint64_t offset = 0;
    const std::string stopKey = toLower(stopAfterKeyPrefix);
    char buffer[4096];
    for (;;) {
        const std::size_t got = input.read(buffer, sizeof buffer);
        if (got == 0) break;
        for (std::size_t i = 0; i < got; ++i) {
            const char c = buffer[i];
            ++offset;
            if (c == '\0') fail(path, "not a text header (binary data before the header ends)");
            if (c != '\n') {
                line.push_back(c);
                continue;
            }
            if (!line.empty() && line.back() == '\r') line.pop_back();
            if (stopAtBlankLine && trim(line).empty()) {
                header.dataOffset = offset;
                header.endedByBlankLine = true;
                return header;
            }
            header.lines.push_back(line);
            if (!stopKey.empty() && toLower(trim(line)).rfind(stopKey, 0) == 0) {
                header.dataOffset = offset;
                return header;
            }
            line.clear();
        }
        if (offset > kMaxTextHeaderBytes) {
            fail(path, "header is longer than " + std::to_string(kMaxTextHeaderBytes) +
                           " bytes (not a valid header)");
        }
    }
    if (!line.empty()) {
        if (line.back() == '\r') line.pop_back();
        header.lines.push_back(line);
    }
    header.dataOffset = offset;
    return header;
}

std::vector<double> parseNumbers(const fs::path& path, const std::string& field,
                                 std::string_view text)
{
    std::vector<double> numbers;
    std::size_t i = 0;
    while (i < text.size()) {
        while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
        if (i == text.size()) break;
        std::size_t end = i;
        while (end < text.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
        const std::string token(text.substr(i, end - i));
        const std::string lower = toLower(token);
        double value = 0.0;
        if (lower == "nan") {
            value = std::numeric_limits<double>::quiet_NaN();
        } else {
            const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
            if (result.ec != std::errc() || result.ptr != token.data() + token.size())
                fail(path, "invalid number '" + token + "' in " + field);
        }
        numbers.push_back(value);
        i = end;
    }
    return numbers;
}

std::int64_t parseInteger(const fs::path& path, const std::string& field, std::string_view text)
{
    const std::string token = trim(text);
    std::int64_t value = 0;
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    if (token.empty() || result.ec != std::errc() || result.ptr != token.data() + token.size())
        fail(path, "invalid integer '" + token + "' in " + field);
    return value;
}

void writeHeaderAndData(const fs::path& target, const fs::path& temporary,
                        const std::vector<std::uint8_t>& header,
                        const std::vector<std::uint8_t>& data, bool compressed)
{
    if (!compressed) {
        std::FILE* file = std::fopen(temporary.c_str(), "wb");
        if (!file) throw Error(target.string() + ": cannot write: " + std::strerror(errno));
        const bool written = std::fwrite(header.data(), 1, header.size(), file) == header.size() &&
                             std::fwrite(data.data(), 1, data.size(), file) == data.size();
        const int error = errno;
        if (std::fclose(file) != 0 || !written)
            throw Error(target.string() +
                        ": cannot write: " + std::strerror(written ? errno : error));
        return;
    }
    gzFile file = gzopen(temporary.c_str(), "wb6");
    if (!file) throw Error(target.string() + ": cannot write: " + std::strerror(errno));
    const auto writeAll = [&](const std::vector<std::uint8_t>& bytes) {
        std::size_t done = 0;
        while (done < bytes.size()) {
            // gzwrite takes an unsigned int count.
            const unsigned chunk = unsigned(std::min<std::size_t>(bytes.size() - done, 1u << 30));
            if (gzwrite(file, bytes.data() + done, chunk) != int(chunk)) return false;
            done += chunk;
        }
        return true;
    };
    const bool written = writeAll(header) && writeAll(data);
    const int closed = gzclose(file);
    if (!written || closed != Z_OK) throw Error(target.string() + ": cannot write compressed data");
}

} // namespace volclip::io::detail

namespace volclip::io {

std::uint64_t memoryLimitBytes()
{
    std::uint64_t limit = std::numeric_limits<std::uint64_t>::max();
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long pageSize = sysconf(_SC_PAGE_SIZE);
    if (pages > 0 && pageSize > 0) limit = std::uint64_t(pages) * std::uint64_t(pageSize);
    // ulimit -d / -v (batch jobs, clusters).
    for (int resource : {RLIMIT_DATA, RLIMIT_AS}) {
        rlimit bound{};
        if (getrlimit(resource, &bound) == 0 && bound.rlim_cur != RLIM_INFINITY)
            limit = std::min<std::uint64_t>(limit, bound.rlim_cur);
    }
    return limit;
}

} // namespace volclip::io
