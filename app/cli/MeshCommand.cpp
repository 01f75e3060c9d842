#include "Commands.h"
#include "LabelOptions.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Surface.h"
#include "volclip/segmentation/SurfaceLabels.h"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <memory>

namespace volclip::app {

namespace {

/// A part per selected label, named and coloured from the table (else "label N" and the
/// palette), each triangle and vertex coloured by the label just inside it.
void colourByLabel(io::Mesh& mesh, const SelectedLabels& selected,
                   const std::optional<io::LabelTable>& table)
{
    const segmentation::SurfaceLabels inside =
        segmentation::labelsInsideSurface(mesh, selected.labels, selected.ids);
    std::vector<std::uint32_t> partOf(65536, 0);
    for (std::size_t i = 0; i < selected.ids.size(); ++i) {
        const std::uint16_t id = selected.ids[i];
        io::Mesh::Part part;
        part.name = "label " + std::to_string(id);
        part.colour = glm::u8vec3(glm::round(io::paletteColour(id) * 255.0f));
        if (table) {
            const auto entry = table->entries.find(id);
            if (entry != table->entries.end()) {
                if (!entry->second.name.empty()) part.name = entry->second.name;
                if (entry->second.hasColour) part.colour = entry->second.colour;
            }
        }
        partOf[id] = std::uint32_t(i);
        mesh.parts.push_back(part);
    }
    mesh.trianglePart.clear();
    for (std::uint16_t label : inside.triangle) mesh.trianglePart.push_back(partOf[label]);
    mesh.vertexColours.clear();
    for (std::uint16_t label : inside.vertex)
        mesh.vertexColours.push_back(mesh.parts[partOf[label]].colour);
}

} // namespace

CommandRunner addMeshCommand(CLI::App& root)
{
    struct Options {
        LabelOptions labels;
        std::string output;
        int smooth = 20;
        double decimate = 1.0;
        std::string colours = "on";
    };
    auto options = std::make_shared<Options>();
    CLI::App* command =
        root.add_subcommand("mesh", "Closed, outward surface of the union of labels, in world mm");
    addLabelOptions(*command, options->labels, true);
    command->add_option("--output", options->output, "mesh file (.stl, .obj, .ply, .off)")
        ->required();
    command->add_option("--smooth", options->smooth, "smoothing iterations (default 20)")
        ->check(CLI::Range(0, 1000));
    command->add_option("--decimate", options->decimate, "fraction of triangles kept (default 1)")
        ->check(CLI::Range(0.001, 1.0));
    command
        ->add_option("--colours", options->colours,
                     "per-label colours from the label table (or a palette) where the format "
                     "has them: PLY vertex and face colours, STL facet colours (VisCAM/SolidView), "
                     "OBJ materials in FILE.mtl, OFF as COFF (on|off, default on)")
        ->check(CLI::IsMember({"on", "off"}));
    return [options] {
        io::checkOutputPath(options->output, {".stl", ".obj", ".ply", ".off"}, "--output");
        std::vector<std::filesystem::path> outputs{options->output};
        const std::filesystem::path output = options->output;
        std::string extension = output.extension().string();
        for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (extension == ".obj") outputs.push_back(io::objMaterialsPath(output));
        io::refuseOverwritingInputs(outputs, labelInputs(options->labels));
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
        if (options->colours == "on")
            colourByLabel(mesh, selected,
                          labelTableFor(options->labels.labelsPath, options->labels.labelTable));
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
