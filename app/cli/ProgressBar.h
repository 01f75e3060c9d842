#pragma once

#include <cstdio>
#include <string>

namespace volclip::app {

/// Progress on a stream: "LABEL [####......] TEXT". On a terminal one line redrawn in place;
/// elsewhere (a log, a pipe) a plain "LABEL: TEXT" line at each tenth of the work. Quiet:
/// nothing.
class ProgressBar {
public:
    ProgressBar(std::FILE* stream, std::string label, bool quiet);
    /// `done` of `total` steps; `text` says the rest ("120/360 frames  28.1 fps  8 s left").
    void show(int done, int total, const std::string& text);
    /// A line of its own above the bar (a failure to report): the bar is drawn again after it.
    void print(const std::string& line);
    /// Ends the redrawn line (a terminal's), if one was drawn.
    void end();

private:
    std::FILE* stream_;
    std::string label_;
    bool quiet_;
    bool terminal_;
    bool drawn_ = false;
    int lastTenth_ = -1;
    std::string lastBar_;
};

/// The seconds left at the pace so far: `done` of `total` steps in `elapsedS`; 0 before the
/// first step.
double secondsLeft(int done, int total, double elapsedS);

} // namespace volclip::app
