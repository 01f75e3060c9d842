#include "ViewerScript.h"

#include "volclip/core/Error.h"

#include <fstream>
#include <map>
#include <sstream>
#include <utility>

namespace volclip::app {

namespace {

/// Verb -> (fewest, most) words after it.
const std::map<std::string, std::pair<int, int>>& verbArity()
{
    static const std::map<std::string, std::pair<int, int>> arity{
        {"preset", {1, 1}},
        {"technique", {1, 1}},
        {"mode", {1, 1}},
        {"clipping", {1, 1}},
        {"clip-label", {2, 2}},
        {"clip-translate", {1, 1}},
        {"clip-rotate", {1, 1}},
        {"clip-scale", {1, 1}},
        {"drag-clip", {2, 2}},
        {"orbit", {2, 2}},
        {"pan", {2, 2}},
        {"zoom", {1, 1}},
        {"view", {1, 1}},
        {"reset", {0, 0}},
        {"tf", {1, 1}},
        {"window", {2, 2}},
        {"tags", {1, 1}},
        {"label", {2, 2}},
        {"crosshair", {1, 1}},
        {"screenshot", {1, 2}},
        {"window-screenshot", {1, 1}},
        {"save-preset", {1, 1}},
        {"frames", {1, 1}},
        {"quit", {0, 0}},
        {"drop", {1, 64}},
        {"open-series", {1, 1}},
        {"panel-state", {1, 1}},
        {"hold-worker", {1, 1}},
        {"mouse-drag", {3, 6}},
        {"open-panel", {1, 1}},
        {"focus-path", {0, 0}},
        {"layout", {1, 1}},
        {"undo", {0, 0}},
        {"redo", {0, 0}},
        {"probe-point", {3, 3}},
        {"handles-3d", {1, 1}},
        {"tool", {1, 1}},
        {"view-layout", {1, 2}},
        {"slice-window", {1, 2}},
        {"box-around-labels", {1, 2}},
        {"overlay", {1, 1}},
        {"overlay-threshold", {2, 3}},
        {"overlay-colours", {2, 3}},
        {"overlay-opacity", {2, 2}},
        {"overlay-style", {2, 2}},
        {"overlay-clipped", {2, 2}},
        {"overlay-remove", {1, 1}},
        {"colour-bar", {1, 1}},
        {"keyframe", {0, 1}},
        {"keyframe-remove", {1, 1}},
        {"movie-mode", {1, 2}},
        {"movie-length", {1, 2}},
        {"movie-size", {1, 1}},
        {"scrub", {1, 1}},
        {"movie", {1, 2}},
        {"movie-start", {1, 2}},
        {"movie-cancel", {0, 0}},
        {"movie-wait", {0, 0}},
        {"movie-state", {1, 1}},
    };
    return arity;
}

} // namespace

std::string ViewerScript::where(const ScriptStep& step) const
{
    return file.string() + ":" + std::to_string(step.line) + ": ";
}

ViewerScript readViewerScript(const std::filesystem::path& file)
{
    std::ifstream in(file);
    if (!in) throw Error(file.string() + ": cannot open the script");
    ViewerScript script;
    script.file = file;
    std::string text;
    int line = 0;
    while (std::getline(in, text)) {
        ++line;
        const auto comment = text.find('#');
        if (comment != std::string::npos) text.erase(comment);
        std::istringstream words(text);
        ScriptStep step;
        step.line = line;
        if (!(words >> step.verb)) continue;
        for (std::string word; words >> word;) step.args.push_back(word);
        const auto arity = verbArity().find(step.verb);
        if (arity == verbArity().end())
            throw Error(script.where(step) + "unknown action '" + step.verb + "'");
        const int count = int(step.args.size());
        if (count < arity->second.first || count > arity->second.second)
            throw Error(script.where(step) + step.verb + ": expected " +
                        std::to_string(arity->second.first) +
                        (arity->second.second > arity->second.first
                             ? " to " + std::to_string(arity->second.second)
                             : std::string()) +
                        " values, got " + std::to_string(count));
        script.steps.push_back(std::move(step));
    }
    if (in.bad()) throw Error(file.string() + ": cannot read the script");
    return script;
}

} // namespace volclip::app
