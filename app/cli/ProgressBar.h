#pragma once

#include "volclip/movie/MovieFrames.h"

#include <cstdio>
#include <string>

namespace volclip::app {

/// A movie's progress on a stream: frames done of all, frames per second and the time left. On
/// a terminal one line redrawn in place; elsewhere (a log, a pipe) a plain line at each tenth of
/// the movie. Quiet: nothing.
class MovieProgressBar {
public:
    MovieProgressBar(std::FILE* stream, bool quiet);
    void show(const movie::MovieProgress& progress);
    /// Ends the redrawn line (a terminal's), if one was drawn.
    void end();

    /// "120/360 frames  28.1 fps  8 s left": the text of a progress.
    static std::string text(const movie::MovieProgress& progress);

private:
    std::FILE* stream_;
    bool quiet_;
    bool terminal_;
    bool drawn_ = false;
    int lastTenth_ = -1;
};

} // namespace volclip::app
