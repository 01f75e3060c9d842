#include "ViewerBench.h"

#include "JsonFile.h"

#include "volclip/core/Error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace volclip::app {

namespace {

struct Record {
    double tMs = 0.0, uiMs = 0.0;
    std::optional<double> viewMs;
    bool interacting = false;
    glm::ivec2 viewSize{0}, renderSize{0};
    bool showsFull() const { return viewMs && renderSize == viewSize; }
    bool showsDrag() const { return viewMs && renderSize != viewSize; }
};

double quantile(std::vector<double> values, double q)
{
    if (values.empty()) return 0.0;
    std::sort(values.begin(), values.end());
    const std::size_t at = std::min(values.size() - 1, std::size_t(q * double(values.size())));
    return values[at];
}

std::string readAll(const fs::path& path)
{
    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

} // namespace

int runViewerBench(glm::ivec2 viewSize, double dragSeconds, const std::string& jsonPath)
{
    const fs::path self = fs::read_symlink("/proc/self/exe");
    const fs::path dir =
        fs::temp_directory_path() / ("volclip-viewer-bench-" + std::to_string(::getpid()));
    fs::create_directories(dir);
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%.2f", dragSeconds);
    // Settle (the first frame builds its programs), then the three drags; each step waits for
    // the full picture of the last before the next begins.
    std::ofstream(dir / "drag.txt") << "frames 30\n"
                                    << "mouse-drag view 240,0 " << seconds << "\n"
                                    << "mouse-drag view 120,60 " << seconds << " ctrl\n"
                                    << "mouse-drag tf-point:2 40,-30 " << seconds << "\n"
                                    << "frames 10\n";
    // The viewer's window: the panel, the 3D view and the slice column (Viewer.cpp).
    const int width = 360 + viewSize.x + std::max(viewSize.y / 3, 120);
    const int height = std::max(viewSize.y, 360);
    const char* display = std::getenv("DISPLAY");
    const std::string xvfb = display && *display
                                 ? std::string()
                                 : "xvfb-run -a -s '-screen 0 " + std::to_string(width + 64) + "x" +
                                       std::to_string(height + 64) + "x24' ";
    const std::string command = "cd '" + dir.string() + "' && " + xvfb + "'" + self.string() +
                                "' view --preset left-hemisphere-cut --size " +
                                std::to_string(viewSize.x) + "x" + std::to_string(viewSize.y) +
                                " --script drag.txt --stats stats.json >viewer.out 2>viewer.err";
    const int status = std::system(command.c_str());
    const fs::path statsPath = dir / "stats.json";
    if (status != 0 || !fs::exists(statsPath)) {
        const std::string err = readAll(dir / "viewer.err");
        fs::remove_all(dir);
        throw Error("bench --viewer: the viewer failed (" +
                    (xvfb.empty() ? std::string("on DISPLAY") : std::string("under xvfb-run")) +
                    "): " + err);
    }
    std::vector<Record> records;
    {
        std::ifstream in(statsPath);
        const nlohmann::json stats = nlohmann::json::parse(in);
        for (const auto& frame : stats.at("frames")) {
            Record r;
            r.tMs = frame.at("t_ms");
            r.uiMs = frame.at("ui_ms");
            if (!frame.at("view_ms").is_null()) r.viewMs = frame.at("view_ms").get<double>();
            r.interacting = frame.at("interacting");
            r.viewSize = {frame.at("view_size")[0], frame.at("view_size")[1]};
            r.renderSize = {frame.at("render_size")[0], frame.at("render_size")[1]};
            records.push_back(r);
        }
    }
    const std::string rendererLine = readAll(dir / "viewer.err");
    fs::remove_all(dir);
    if (records.size() < 10) throw Error("bench --viewer: the viewer wrote too few frames");

    // The interface: time between frames (what a person sees), and each frame's own time.
    std::vector<double> intervals, own;
    for (std::size_t i = 0; i + 1 < records.size(); ++i)
        intervals.push_back(records[i + 1].tMs - records[i].tMs);
    for (const Record& r : records) own.push_back(r.uiMs);
    // Full frames after the first (which builds its programs), and the interface meanwhile.
    std::vector<double> fullMs, dragMs, intervalsDuringFull;
    bool first = true;
    for (std::size_t i = 0; i < records.size(); ++i) {
        const Record& r = records[i];
        if (r.showsDrag()) dragMs.push_back(*r.viewMs);
        if (!r.showsFull()) continue;
        if (first) {
            first = false;
            continue;
        }
        fullMs.push_back(*r.viewMs);
        for (std::size_t j = 1; j <= i; ++j)
            if (records[j - 1].tMs >= r.tMs - *r.viewMs)
                intervalsDuringFull.push_back(records[j].tMs - records[j - 1].tMs);
    }
    // The drags: runs of interacting frames; their drag frames shown, and from each release
    // (the last interacting frame) to the first full picture after it.
    double dragTime = 0.0;
    int dragFrames = 0;
    std::vector<double> releaseToFull;
    for (std::size_t i = 0; i < records.size();) {
        if (!records[i].interacting) {
            ++i;
            continue;
        }
        std::size_t end = i;
        while (end + 1 < records.size() && records[end + 1].interacting) ++end;
        dragTime += records[end].tMs - records[i].tMs;
        for (std::size_t j = i; j <= end; ++j) dragFrames += records[j].showsDrag() ? 1 : 0;
        for (std::size_t j = end + 1; j < records.size(); ++j)
            if (records[j].showsFull()) {
                releaseToFull.push_back(records[j].tMs - records[end].tMs);
                break;
            }
        i = end + 1;
    }
    const double dragFps = dragTime > 0.0 ? 1000.0 * dragFrames / dragTime : 0.0;
    const double fullMedian = quantile(fullMs, 0.5);
    const double fullFps = fullMedian > 0.0 ? 1000.0 / fullMedian : 0.0;
    std::string renderer = rendererLine.substr(0, rendererLine.find('\n'));
    const std::string prefix = "volclip: viewer on ";
    if (renderer.rfind(prefix, 0) == 0) renderer = renderer.substr(prefix.size());

    std::printf("viewer     left-hemisphere-cut, %dx%d 3D view, drags of %.1f s; %s\n", viewSize.x,
                viewSize.y, dragSeconds, renderer.c_str());
    std::printf("machine    %u CPUs%s\n\n", std::thread::hardware_concurrency(),
                xvfb.empty() ? "" : ", under Xvfb");
    std::printf("%-44s %10s %10s\n", "", "median", "p95");
    std::printf("%-44s %10.1f %10.1f\n", "interface frame time, ms", quantile(intervals, 0.5),
                quantile(intervals, 0.95));
    std::printf("%-44s %10.1f %10.1f\n", "interface frame time while a full frame renders",
                quantile(intervalsDuringFull, 0.5), quantile(intervalsDuringFull, 0.95));
    std::printf("%-44s %10.1f %10.1f\n", "interface frame's own time, ms", quantile(own, 0.5),
                quantile(own, 0.95));
    std::printf("%-44s %10.1f %10.1f\n", "drag frame, ms", quantile(dragMs, 0.5),
                quantile(dragMs, 0.95));
    std::printf("%-44s %10.1f %10.1f\n", "full frame, ms", fullMedian, quantile(fullMs, 0.95));
    std::printf("%-44s %10.1f %10.1f\n", "release to full picture, ms",
                quantile(releaseToFull, 0.5), quantile(releaseToFull, 0.95));
    std::printf("\ndrag frames per second %.1f (%d in %.1f s of drags), full frames per second "
                "%.2f, drag frame / full frame %.2f\n",
                dragFps, dragFrames, dragTime / 1000.0, fullFps,
                fullMedian > 0.0 ? quantile(dragMs, 0.5) / fullMedian : 0.0);
    if (!jsonPath.empty()) {
        nlohmann::json row = {
            {"scene", "viewer-left-hemisphere-cut"},
            {"renderer", "volclip"},
            {"compositor", "raycast"},
            {"size", {viewSize.x, viewSize.y}},
            {"frames", int(records.size())},
            {"fps", fullFps},
            {"interface_frame_ms_median", quantile(intervals, 0.5)},
            {"interface_frame_ms_p95", quantile(intervals, 0.95)},
            {"interface_frame_ms_p95_during_full_frame", quantile(intervalsDuringFull, 0.95)},
            {"interface_own_ms_median", quantile(own, 0.5)},
            {"interface_own_ms_p95", quantile(own, 0.95)},
            {"drag_fps", dragFps},
            {"drag_frame_ms_median", quantile(dragMs, 0.5)},
            {"full_frame_ms_median", fullMedian},
            {"release_to_full_ms", releaseToFull},
        };
        writeJsonFile(jsonPath, {{"machine",
                                  {{"gl_renderer", renderer},
                                   {"cpus", std::thread::hardware_concurrency()},
                                   {"display", xvfb.empty() ? "DISPLAY" : "Xvfb"}}},
                                 {"rows", nlohmann::json::array({row})}});
    }
    return 0;
}

} // namespace volclip::app
