#include "ProgressBar.h"

#include <unistd.h>

#include <utility>

namespace volclip::app {

ProgressBar::ProgressBar(std::FILE* stream, std::string label, bool quiet)
    : stream_(stream), label_(std::move(label)), quiet_(quiet),
      terminal_(::isatty(::fileno(stream)) != 0)
{
}

void ProgressBar::show(int done, int total, const std::string& text)
{
    if (quiet_ || total <= 0) return;
    if (terminal_) {
        constexpr int kWidth = 30;
        const int filled = done * kWidth / total;
        lastBar_ = "\r" + label_ + " [" + std::string(std::size_t(filled), '#') +
                   std::string(std::size_t(kWidth - filled), '.') + "] " + text + " ";
        // Padded, so that a shorter text leaves nothing of a longer one behind.
        std::fprintf(stream_, "%s\033[K", lastBar_.c_str());
        std::fflush(stream_);
        drawn_ = true;
        return;
    }
    const int tenth = done * 10 / total;
    if (tenth == lastTenth_) return;
    lastTenth_ = tenth;
    std::fprintf(stream_, "%s: %s\n", label_.c_str(), text.c_str());
    std::fflush(stream_);
}

void ProgressBar::print(const std::string& line)
{
    if (drawn_) std::fputs("\r\033[K", stream_);
    std::fprintf(stream_, "%s\n", line.c_str());
    if (drawn_) std::fputs(lastBar_.c_str(), stream_);
    std::fflush(stream_);
}

void ProgressBar::end()
{
    if (drawn_) std::fputc('\n', stream_);
    drawn_ = false;
}

double secondsLeft(int done, int total, double elapsedS)
{
    return done > 0 ? elapsedS * double(total - done) / double(done) : 0.0;
}

} // namespace volclip::app
