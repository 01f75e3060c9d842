#include "MovieProgressBar.h"

#include <unistd.h>

#include <cmath>

namespace volclip::app {

MovieProgressBar::MovieProgressBar(std::FILE* stream, bool quiet)
    : stream_(stream), quiet_(quiet), terminal_(::isatty(::fileno(stream)) != 0)
{
}

std::string MovieProgressBar::text(const movie::MovieProgress& progress)
{
    const double fps = progress.elapsedS > 0.0 ? progress.done / progress.elapsedS : 0.0;
    const double left = fps > 0.0 ? (progress.frames - progress.done) / fps : 0.0;
    char line[128];
    std::snprintf(line, sizeof line, "%d/%d frames  %.1f fps  %.0f s left", progress.done,
                  progress.frames, fps, std::ceil(left));
    return line;
}

void MovieProgressBar::show(const movie::MovieProgress& progress)
{
    if (quiet_ || progress.frames <= 0) return;
    if (terminal_) {
        constexpr int kWidth = 30;
        const int filled = progress.done * kWidth / progress.frames;
        std::fprintf(stream_, "\rmovie [%s%s] %s ", std::string(std::size_t(filled), '#').c_str(),
                     std::string(std::size_t(kWidth - filled), '.').c_str(),
                     text(progress).c_str());
        std::fflush(stream_);
        drawn_ = true;
        return;
    }
    const int tenth = progress.done * 10 / progress.frames;
    if (tenth == lastTenth_) return;
    lastTenth_ = tenth;
    std::fprintf(stream_, "movie: %s\n", text(progress).c_str());
    std::fflush(stream_);
}

void MovieProgressBar::end()
{
    if (drawn_) std::fputc('\n', stream_);
    drawn_ = false;
}

} // namespace volclip::app
