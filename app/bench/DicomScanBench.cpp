#include "DicomScanBench.h"

#include "JsonFile.h"

#include "volclip/io/DicomSeries.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

namespace volclip::app {

int runDicomScanBench(const std::filesystem::path& folder, const std::string& jsonPath)
{
    // The first run reads the files from disk unless the page cache has them; the median is
    // of the runs after it, which the cache serves: the scan's own cost.
    const int runs = 5;
    std::vector<double> seconds;
    std::size_t files = 0;
    std::size_t series = 0;
    for (int run = 0; run < runs; ++run) {
        const auto start = std::chrono::steady_clock::now();
        std::size_t total = 0;
        io::DicomScanProgress progress;
        progress.report = [&](std::size_t, std::size_t count) { total = count; };
        const std::vector<io::DicomSeries> list = io::listDicomSeries(folder, progress);
        seconds.push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        files = total;
        series = list.size();
    }
    std::vector<double> warm(seconds.begin() + 1, seconds.end());
    std::sort(warm.begin(), warm.end());
    const double median = warm.size() % 2
                              ? warm[warm.size() / 2]
                              : 0.5 * (warm[warm.size() / 2 - 1] + warm[warm.size() / 2]);
    const double filesPerSecond = median > 0.0 ? double(files) / median : 0.0;

    std::printf("folder     %s\nmachine    %u CPUs; %d runs, the median of the last %d\n\n",
                folder.string().c_str(), std::thread::hardware_concurrency(), runs, runs - 1);
    std::printf("%8s %8s %12s %12s %10s\n", "files", "series", "first s", "median s", "files/s");
    std::printf("%8zu %8zu %12.3f %12.3f %10.0f\n", files, series, seconds.front(), median,
                filesPerSecond);
    if (!jsonPath.empty()) {
        writeJsonFile(jsonPath, {{"machine", {{"cpus", std::thread::hardware_concurrency()}}},
                                 {"folder", folder.string()},
                                 {"files", files},
                                 {"series", series},
                                 {"runs", seconds},
                                 {"first_s", seconds.front()},
                                 {"median_s", median},
                                 {"files_per_s", filesPerSecond}});
    }
    return 0;
}

} // namespace volclip::app
