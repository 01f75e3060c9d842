#pragma once

#include "volclip/io/Image.h"

#include <glm/glm.hpp>

#include <filesystem>
#include <memory>
#include <string>

namespace volclip::movie {

/// What a movie's output path asks for.
enum class MovieFormat {
    Mp4,       ///< FILE.mp4: H.264 (fourcc avc1)
    Avi,       ///< FILE.avi: MJPEG
    PngFrames, ///< DIR/ (or an existing folder): frame-00000.png, frame-00001.png, ...
};

/// The format of `output`; Error naming `flag` for any other path.
MovieFormat movieFormatOf(const std::filesystem::path& output, const std::string& flag);

/// Error naming `flag` unless a movie of `size` can be written to `output`: a format
/// movieFormatOf knows, a folder to write into, and for MP4 an even width and height (H.264's
/// 4:2:0 colour takes pixels in pairs). Checked before any frame is rendered.
void checkMovieOutput(const std::filesystem::path& output, glm::ivec2 size,
                      const std::string& flag);

/// Writes frames to a movie, encoding them on a thread of its own while the caller renders the
/// next. The movie goes to a temporary beside `output` (a hidden file, or a hidden folder for PNG
/// frames) and takes its name only in finish(): a writer destroyed before, by an error or a
/// cancel, leaves nothing behind. An existing movie at `output` is replaced only then (for a
/// folder, the frame-NNNNN.png files in it are; nothing else there is touched).
class MovieWriter {
public:
    /// Opens the encoder; Error naming `output` when the folder cannot be written or the
    /// encoder cannot be opened.
    MovieWriter(const std::filesystem::path& output, int fps, glm::ivec2 size);
    ~MovieWriter();
    MovieWriter(const MovieWriter&) = delete;
    MovieWriter& operator=(const MovieWriter&) = delete;

    /// Queue the next frame (of the writer's size). Waits while the encoder is a few frames
    /// behind; rethrows what the encoder threw.
    void push(io::Image frame);
    /// Encode what is queued, close the movie and give it its name.
    void finish();
    /// Seconds the encoder thread spent encoding and writing.
    double encodeSeconds() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace volclip::movie
