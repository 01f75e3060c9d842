#include "Commands.h"
#include "SceneFlags.h"
#include "LabelOptions.h"

#include "volclip/core/Error.h"
#include "volclip/io/Mesh.h"
#include "volclip/core/Message.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/io/RawImage.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/MeshCheck.h"
#include "volclip/segmentation/Resample.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>

namespace volclip::app {

CommandRunner addVoxelizeCommand(CLI::App& root)
{
    struct Options {
        std::string mesh;
        LabelOptions labels;
        std::string like;
        int resolution = 0;
        std::string kind = "distance";
        float bandMm = 0.0f;
        std::string output;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand(
        "voxelize", "Clip field (binary or signed distance) of a mesh or labels on a grid");
    command->add_option("--mesh", options->mesh,
                        "closed mesh in world mm (.stl .obj .ply .off .gii, FreeSurfer surface)");
    addLabelOptions(*command, options->labels, false);
    command->add_option("--like", options->like, "image whose grid the field takes")->required();
    command
        ->add_option("--resolution", options->resolution,
                     "voxels along the longest side instead of --like's own grid")
        ->check(CLI::Range(2, 2048));
    command->add_option("--kind", options->kind, "binary or distance (default)")
        ->check(CLI::IsMember({"binary", "distance"}));
    command
        ->add_option("--band", options->bandMm,
                     "distance band in mm (default: 4 voxels of the output grid)")
        ->check(positiveNumber());
    command
        ->add_option("--output", options->output,
                     "NIfTI, NRRD or MGH file (.nii, .nii.gz, .nrrd, .nhdr, .mgz, .mgh)")
        ->required();
    return [options] {
        const std::string output = options->output;
        io::checkOutputPath(output, io::kImageWriteExtensions, "--output");
        if (options->mesh.empty() == options->labels.labelsPath.empty())
            throw Error("voxelize: give either --mesh or --labels");
        std::vector<io::CommandInput> inputs = labelInputs(options->labels);
        inputs.push_back({"--mesh", options->mesh});
        inputs.push_back({"--like", options->like});
        io::refuseOverwritingInputs(io::imageFilesWritten(output), inputs);
        const auto start = std::chrono::steady_clock::now();
        io::Grid grid = gridOfImage(options->like);
        // An MGH/MGZ --like places a FreeSurfer surface that has no volume-info footer.
        io::MeshReadOptions meshOptions;
        if (io::isFreeSurferVolumePath(options->like))
            meshOptions.surfaceCentreRas = io::freeSurferCentreRas(grid);
        if (options->resolution > 0)
            grid = segmentation::gridWithResolution(grid, options->resolution);
        const glm::dvec3 spacing = grid.spacingMm();
        const float band = options->bandMm > 0.0f
                               ? options->bandMm
                               : float(4.0 * std::min({spacing.x, spacing.y, spacing.z}));
        segmentation::DistanceField field;
        if (!options->mesh.empty()) {
            const io::Mesh mesh = io::readMesh(options->mesh, meshOptions);
            // The refusal of an open surface first: its space does not matter then, and the
            // warning is held until the command succeeds.
            segmentation::requireClosedManifold(mesh, options->mesh);
            if (!mesh.spaceWarning.empty()) warn(mesh.spaceWarning);
            field = segmentation::distanceFromMesh(mesh, grid, band);
        } else {
            const SelectedLabels selected = loadSelectedLabels(options->labels);
            const io::LabelMap onGrid = segmentation::resampleNearest(selected.labels, grid);
            field = segmentation::distanceFromMask(segmentation::maskOfLabels(onGrid, selected.ids),
                                                   band);
        }
        const io::ClipVolume clip = segmentation::clipFieldFrom(
            field, options->kind == "binary" ? segmentation::ClipFieldKind::Binary
                                             : segmentation::ClipFieldKind::Distance);
        io::RawImage image;
        image.grid = clip.grid;
        image.type = io::ScalarType::UInt8;
        image.bytes = clip.values;
        io::writeImage(image, output);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::size_t inside = 0;
        for (float d : field.distanceMm) inside += d < 0.0f;
        std::printf("%s\n  grid        %d x %d x %d, %.3g mm\n  kind        %s, band %.3g mm\n"
                    "  inside      %zu voxels\n  time        %.3f s\n",
                    output.c_str(), grid.dims.x, grid.dims.y, grid.dims.z, spacing.x,
                    options->kind.c_str(), band, inside, seconds);
        return 0;
    };
}

} // namespace volclip::app
