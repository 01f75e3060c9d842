#include "volclip/movie/MovieWriter.h"

#include "volclip/core/Error.h"
#include "volclip/io/OutputFiles.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <regex>
#include <system_error>
#include <thread>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::movie {

namespace {

/// Frames queued ahead of the encoder: enough to ride out an uneven frame, few enough that a
/// 4K movie does not hold much memory.
constexpr std::size_t kQueuedFrames = 4;

std::atomic<unsigned> gTemporaryCounter{0};

/// `output` without a trailing slash ("out/" -> "out").
fs::path withoutTrailingSlash(const fs::path& output)
{
    std::string text = output.string();
    while (text.size() > 1 && text.back() == '/') text.pop_back();
    return text;
}

/// A hidden name beside `path`, ending as `path` ends (OpenCV chooses the container by it).
fs::path temporaryBeside(const fs::path& path)
{
    const fs::path plain = withoutTrailingSlash(path);
    return plain.parent_path() /
           ("." + plain.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
            std::to_string(gTemporaryCounter.fetch_add(1)) + plain.extension().string());
}

std::string frameName(int k)
{
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05d.png", k);
    return name;
}

void removeQuietly(const fs::path& path)
{
    std::error_code ignored;
    fs::remove_all(path, ignored);
}

} // namespace

MovieFormat movieFormatOf(const fs::path& output, const std::string& flag)
{
    const std::string text = output.string();
    std::error_code error;
    if (!text.empty() && (text.back() == '/' || fs::is_directory(output, error)))
        return MovieFormat::PngFrames;
    const std::string extension = output.extension().string();
    if (extension == ".mp4") return MovieFormat::Mp4;
    if (extension == ".avi") return MovieFormat::Avi;
    throw Error(flag + " " + text +
                ": expected FILE.mp4 (H.264), FILE.avi (MJPEG) or a folder DIR/ (PNG frames)");
}

void checkMovieOutput(const fs::path& output, glm::ivec2 size, const std::string& flag)
{
    const MovieFormat format = movieFormatOf(output, flag);
    if (format == MovieFormat::Mp4 && (size.x % 2 != 0 || size.y % 2 != 0))
        throw Error(flag + " " + output.string() + ": H.264 needs an even width and height, not " +
                    std::to_string(size.x) + "x" + std::to_string(size.y) +
                    " (or write FILE.avi or DIR/)");
    if (format != MovieFormat::PngFrames) {
        io::checkWritableOutput(output, {output.extension().string()}, flag);
        return;
    }
    // A folder of frames: made beside it first, so its parent must take a new folder now.
    const fs::path plain = withoutTrailingSlash(output);
    const fs::path parent = plain.parent_path().empty() ? fs::path(".") : plain.parent_path();
    std::error_code error;
    const fs::file_status status = fs::status(parent, error);
    if (status.type() == fs::file_type::not_found)
        throw Error(flag + " " + output.string() + ": folder " + parent.string() +
                    " does not exist");
    if (status.type() != fs::file_type::directory)
        throw Error(flag + " " + output.string() + ": " + parent.string() + " is not a folder");
    if (fs::exists(plain, error) && !fs::is_directory(plain, error))
        throw Error(flag + " " + output.string() + ": is a file, not a folder");
    const fs::path probe = temporaryBeside(output);
    if (!fs::create_directory(probe, error))
        throw Error(flag + " " + output.string() + ": cannot write there: " + error.message());
    fs::remove(probe, error);
}

struct MovieWriter::Impl {
    fs::path output;
    MovieFormat format = MovieFormat::Mp4;
    fs::path temporary;
    glm::ivec2 size{0};
    cv::VideoWriter video;
    int written = 0;

    std::mutex mutex;
    std::condition_variable changed;
    std::deque<io::Image> queue;
    bool closing = false;
    std::exception_ptr failure;
    std::thread encoder;
    std::atomic<double> encodeSeconds{0.0};
    bool finished = false;

    void encode(const io::Image& frame)
    {
        if (format == MovieFormat::PngFrames) {
            io::writePng(frame, temporary / frameName(written++));
            return;
        }
        const cv::Mat rgba(frame.height, frame.width, CV_8UC4,
                           const_cast<std::uint8_t*>(frame.rgba.data()));
        cv::Mat bgr;
        cv::cvtColor(rgba, bgr, cv::COLOR_RGBA2BGR);
        video.write(bgr);
        ++written;
    }

    void run()
    {
        for (;;) {
            io::Image frame;
            {
                std::unique_lock lock(mutex);
                changed.wait(lock, [&] { return closing || !queue.empty(); });
                if (queue.empty()) return;
                frame = std::move(queue.front());
                queue.pop_front();
            }
            changed.notify_all();
            try {
                const auto start = std::chrono::steady_clock::now();
                encode(frame);
                encodeSeconds =
                    encodeSeconds +
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            } catch (...) {
                std::lock_guard lock(mutex);
                failure = std::current_exception();
                queue.clear();
                closing = true;
                changed.notify_all();
                return;
            }
        }
    }

    void stopEncoder()
    {
        {
            std::lock_guard lock(mutex);
            closing = true;
        }
        changed.notify_all();
        if (encoder.joinable()) encoder.join();
    }

    /// The frames of an earlier movie in the folder `into` set aside, the new ones moved in,
    /// then the earlier ones removed; a rename that fails puts the earlier frames back.
    void moveFramesInto(const fs::path& into)
    {
        static const std::regex framePattern("frame-[0-9]{5,}\\.png");
        const fs::path aside = temporaryBeside(output);
        fs::create_directory(aside);
        std::vector<fs::path> earlier;
        int movedIn = 0;
        try {
            for (const fs::directory_entry& entry : fs::directory_iterator(into))
                if (std::regex_match(entry.path().filename().string(), framePattern))
                    earlier.push_back(entry.path().filename());
            for (const fs::path& name : earlier) fs::rename(into / name, aside / name);
            for (; movedIn < written; ++movedIn)
                fs::rename(temporary / frameName(movedIn), into / frameName(movedIn));
        } catch (...) {
            std::error_code ignored;
            for (int k = 0; k < movedIn; ++k) fs::remove(into / frameName(k), ignored);
            for (const fs::path& name : earlier) fs::rename(aside / name, into / name, ignored);
            removeQuietly(aside);
            throw;
        }
        removeQuietly(aside);
        removeQuietly(temporary);
    }
};

MovieWriter::MovieWriter(const fs::path& output, int fps, glm::ivec2 size)
    : impl_(std::make_unique<Impl>())
{
    Impl& m = *impl_;
    m.output = withoutTrailingSlash(output);
    m.format = movieFormatOf(output, "movie");
    m.size = size;
    m.temporary = temporaryBeside(output);
    if (m.format == MovieFormat::PngFrames) {
        std::error_code error;
        if (!fs::create_directory(m.temporary, error))
            throw Error(output.string() + ": cannot write: " + error.message());
    } else {
        // Made first, so that a folder that takes no file is reported as such rather than as an
        // encoder that would not open.
        const int fd = ::open(m.temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd < 0) throw Error(output.string() + ": cannot write: " + std::strerror(errno));
        ::close(fd);
        const int fourcc = m.format == MovieFormat::Mp4
                               ? cv::VideoWriter::fourcc('a', 'v', 'c', '1')
                               : cv::VideoWriter::fourcc('M', 'J', 'P', 'G');
        bool opened = false;
        try {
            opened = m.video.open(m.temporary.string(), cv::CAP_FFMPEG, fourcc, double(fps),
                                  cv::Size(size.x, size.y), true);
        } catch (const cv::Exception&) {
            opened = false;
        }
        if (!opened) {
            removeQuietly(m.temporary);
            throw Error(output.string() + ": cannot open the " +
                        (m.format == MovieFormat::Mp4 ? "H.264 (avc1) encoder for MP4"
                                                      : "MJPEG encoder for AVI") +
                        " (OpenCV's FFmpeg backend)");
        }
    }
    m.encoder = std::thread([&m] { m.run(); });
}

MovieWriter::~MovieWriter()
{
    Impl& m = *impl_;
    m.stopEncoder();
    if (!m.finished) {
        if (m.video.isOpened()) m.video.release();
        removeQuietly(m.temporary);
    }
}

void MovieWriter::push(io::Image frame)
{
    Impl& m = *impl_;
    VOLCLIP_CHECK(frame.width == m.size.x && frame.height == m.size.y);
    std::unique_lock lock(m.mutex);
    m.changed.wait(lock, [&] { return m.failure || m.queue.size() < kQueuedFrames; });
    if (m.failure) std::rethrow_exception(m.failure);
    m.queue.push_back(std::move(frame));
    lock.unlock();
    m.changed.notify_all();
}

void MovieWriter::finish()
{
    Impl& m = *impl_;
    m.stopEncoder();
    if (m.failure) std::rethrow_exception(m.failure);
    if (m.format == MovieFormat::PngFrames) {
        std::error_code error;
        try {
            if (fs::is_directory(m.output, error))
                m.moveFramesInto(m.output);
            else
                fs::rename(m.temporary, m.output);
        } catch (const fs::filesystem_error& e) {
            throw Error(m.output.string() + ": cannot write: " + e.code().message());
        }
        m.finished = true;
        return;
    }
    m.video.release();
    std::error_code error;
    if (fs::file_size(m.temporary, error) == 0 || error)
        throw Error(m.output.string() + ": the encoder wrote nothing");
    fs::rename(m.temporary, m.output, error);
    if (error) throw Error(m.output.string() + ": cannot write: " + error.message());
    m.finished = true;
}

double MovieWriter::encodeSeconds() const
{
    return impl_->encodeSeconds;
}

} // namespace volclip::movie
