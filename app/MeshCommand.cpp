#include "Commands.h"
#include "LabelOptions.h"
#include "OutputFiles.h"

#include "volclip/io/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Surface.h"

#include <chrono>
#include <cstdio>
#include <memory>

namespace volclip::app {

CommandRunner addMeshCommand(CLI::App& root)
{
    struct Options {
        LabelOptions labels;
        std::string output;
        int smooth = 20;
        double decimate = 1.0;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand(
        "mesh", "Closed, outward surface of the union of labels, in world mm");
    addLabelOptions(*command, options->labels, true);
    command->add_option("--output", options->output, "mesh file (.stl, .obj, .ply, .off)")->required();
    command->add_option("--smooth", options->smooth, "smoothing iterations (default 20)")
        ->check(CLI::Range(0, 1000));
    command->add_option("--decimate", options->decimate,
                        "fraction of triangles kept (default 1)")
        ->check(CLI::Range(0.001, 1.0));
    return [options] {
        checkOutputPath(options->output, {".stl", ".obj", ".ply", ".off"}, "--output");
        const auto start = std::chrono::steady_clock::now();
        const SelectedLabels selected = loadSelectedLabels(options->labels);
        const segmentation::Mask mask = segmentation::maskOfLabels(selected.labels, selected.ids);
        segmentation::SurfaceOptions surfaceOptions;
        surfaceOptions.smoothIterations = options->smooth;
        io::Mesh mesh = segmentation::surfaceFromMask(mask, surfaceOptions);
        if (options->decimate < 1.0) mesh = segmentation::decimateMesh(mesh, options->decimate);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const segmentation::MeshReport report = segmentation::checkMesh(mesh);
        const glm::dvec3 spacing = mask.grid.spacingMm();
        const double voxelVolume = double(mask.count()) * spacing.x * spacing.y * spacing.z;
        io::writeMesh(mesh, options->output);
        std::printf("%s\n", options->output.c_str());
        std::printf("  labels      %zu selected, %zu voxels\n", selected.ids.size(), mask.count());
        std::printf("  vertices    %zu\n  triangles   %zu\n", report.vertices, report.triangles);
        std::printf("  closed      %s\n  manifold    %s\n  outward     %s\n  components  %d\n",
                    report.closed ? "yes" : "no", report.manifold ? "yes" : "no",
                    report.outward ? "yes" : "no", report.components);
        std::printf("  volume      %.1f mm^3 (voxels x voxel volume: %.1f mm^3, %+.2f%%)\n",
                    report.volumeMm3, voxelVolume,
                    voxelVolume > 0 ? 100.0 * (report.volumeMm3 / voxelVolume - 1.0) : 0.0);
        std::printf("  time        %.3f s (read, mask, surface, smoothing, decimation)\n", seconds);
        return 0;
    };
}

} // namespace volclip::app
