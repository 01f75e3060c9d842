#include "SegmentationBench.h"

#include "JsonFile.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"
#include "volclip/io/Phantom.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Surface.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <thread>

namespace volclip::app {

namespace {

struct Timing {
    std::string step;
    std::string detail;
    double seconds;
};

/// Best of `repeats` runs: the machine's noise only ever adds time.
double bestSeconds(int repeats, const std::function<void()>& work)
{
    double best = 1e300;
    for (int r = 0; r < repeats; ++r) {
        const auto start = std::chrono::steady_clock::now();
        work();
        best = std::min(
            best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    return best;
}

} // namespace

int runSegmentationBench(const std::string& jsonPath)
{
    const std::filesystem::path aal = "/usr/share/mricron/templates/aal.nii.gz";
    io::LabelMap labels;
    std::vector<std::uint16_t> pair;
    std::string source;
    if (std::filesystem::exists(aal)) {
        labels = io::readLabelMap(aal);
        pair = {37, 38};
        source = aal.string() + " (hippocampi 37,38)";
    } else {
        labels = io::makePhantom(181).labels;
        pair = {8, 9};
        source = "phantom 181^3 (hippocampi 8,9)";
    }
    const std::vector<std::uint16_t> all = labels.distinctLabels();
    const segmentation::Mask pairMask = segmentation::maskOfLabels(labels, pair);
    const segmentation::Mask allMask = segmentation::maskOfLabels(labels, all);
    const int repeats = 3;
    std::vector<Timing> timings;

    // Label map -> smoothed mesh, the mask included in the time.
    const auto timeMesh = [&](const std::vector<std::uint16_t>& ids, const std::string& what) {
        io::Mesh mesh;
        const double seconds = bestSeconds(repeats, [&] {
            mesh = segmentation::surfaceFromMask(segmentation::maskOfLabels(labels, ids));
        });
        timings.push_back({"mesh",
                           std::to_string(ids.size()) + what + ", smoothed, " +
                               std::to_string(mesh.triangles.size()) + " triangles",
                           seconds});
        return mesh;
    };
    timeMesh(pair, " labels");
    const io::Mesh allMesh = timeMesh(all, " labels (union)");

    const double keep =
        std::min(1.0, 100000.0 / double(std::max<std::size_t>(1, allMesh.triangles.size())));
    const io::Mesh mesh100k = segmentation::decimateMesh(allMesh, keep);
    const float band = 4.0f;
    timings.push_back(
        {"distance from mesh",
         std::to_string(mesh100k.triangles.size()) + " triangles on " +
             std::to_string(labels.grid.dims.x) + "x" + std::to_string(labels.grid.dims.y) + "x" +
             std::to_string(labels.grid.dims.z) + ", band 4 mm",
         bestSeconds(repeats,
                     [&] { segmentation::distanceFromMesh(mesh100k, labels.grid, band); })});
    timings.push_back(
        {"distance from labels", std::to_string(pair.size()) + " labels, EDT",
         bestSeconds(repeats, [&] { segmentation::distanceFromMask(pairMask, band); })});
    timings.push_back(
        {"distance from labels", std::to_string(all.size()) + " labels (union), EDT",
         bestSeconds(repeats, [&] { segmentation::distanceFromMask(allMask, band); })});

    std::printf("labels     %s\nmachine    %u CPUs; best of %d runs\n\n", source.c_str(),
                std::thread::hardware_concurrency(), repeats);
    std::printf("%-22s %-52s %9s\n", "step", "input", "seconds");
    for (const Timing& t : timings)
        std::printf("%-22s %-52s %9.3f\n", t.step.c_str(), t.detail.c_str(), t.seconds);

    if (!jsonPath.empty()) {
        nlohmann::json json = {{"machine", {{"cpus", std::thread::hardware_concurrency()}}},
                               {"labels", source},
                               {"rows", nlohmann::json::array()}};
        for (const Timing& t : timings)
            json["rows"].push_back({{"step", t.step}, {"input", t.detail}, {"seconds", t.seconds}});
        writeJsonFile(jsonPath, json);
    }
    return 0;
}

} // namespace volclip::app
