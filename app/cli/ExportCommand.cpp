// volclip export labels|tags: label maps resampled onto a grid, and the renderer's tag volume,
// as NIfTI, NRRD or 3D Slicer segmentations, with their names and colours in a colour table.

#include "Commands.h"
#include "LabelOptions.h"
#include "SceneFlags.h"

#include "volclip/core/Error.h"
#include "volclip/io/ImageWriter.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Resample.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <set>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::app {

namespace {

bool endsWith(const std::string& text, const std::string& end)
{
    return text.size() >= end.size() &&
           text.compare(text.size() - end.size(), end.size(), end) == 0;
}

/// X.nii.gz, X.nii, X.nrrd, X.nhdr, X.mgz, X.mgh -> X.ctbl: where io::findLabelTableBeside
/// looks.
fs::path colourTableBeside(const fs::path& image)
{
    std::string name = image.filename().string();
    for (const char* extension : {".nii.gz", ".nii", ".nrrd", ".nhdr", ".mgh.gz", ".mgz", ".mgh"})
        if (endsWith(name, extension)) {
            name.resize(name.size() - std::strlen(extension));
            break;
        }
    return image.parent_path() / (name + ".ctbl");
}

/// The labels as the smallest unsigned type that holds them.
io::RawImage rawFromLabels(const io::LabelMap& labels)
{
    io::RawImage image;
    image.grid = labels.grid;
    std::uint16_t largest = 0;
    for (std::uint16_t label : labels.labels) largest = std::max(largest, label);
    image.type = largest <= 255 ? io::ScalarType::UInt8 : io::ScalarType::UInt16;
    image.bytes.resize(labels.labels.size() * io::scalarTypeSize(image.type));
    if (image.type == io::ScalarType::UInt8) {
        for (std::size_t i = 0; i < labels.labels.size(); ++i)
            image.bytes[i] = std::uint8_t(labels.labels[i]);
    } else {
        std::memcpy(image.bytes.data(), labels.labels.data(), image.bytes.size());
    }
    return image;
}

/// The files writeImageWithTable writes for `output`: the image's (a .nhdr's data file too) and
/// the colour table beside it.
std::vector<fs::path> filesWritten(const fs::path& output)
{
    if (endsWith(output.filename().string(), ".seg.nrrd")) return {output};
    std::vector<fs::path> files = io::imageFilesWritten(output);
    files.push_back(colourTableBeside(output));
    return files;
}

/// The image, then its colour table beside it; when the table cannot be written, the image's
/// files (a .nhdr's data file too) that were not there before are removed again, so nothing is
/// left half done.
fs::path writeImageWithTable(const io::LabelMap& labels, const io::LabelTable& table,
                             const fs::path& output)
{
    if (endsWith(output.filename().string(), ".seg.nrrd")) {
        io::writeSlicerSegmentation(labels, table, output);
        return {};
    }
    const fs::path tablePath = colourTableBeside(output);
    std::error_code error;
    // The one failure of the table that is known before anything is written.
    if (fs::is_directory(tablePath, error))
        throw Error(tablePath.string() + ": cannot write the colour table: is a directory");
    const std::vector<fs::path> imageFiles = io::imageFilesWritten(output);
    std::vector<bool> existed;
    for (const fs::path& file : imageFiles)
        existed.push_back(fs::exists(fs::symlink_status(file, error)));
    io::writeImage(rawFromLabels(labels), output);
    try {
        io::writeColourTable(table, tablePath);
    } catch (...) {
        for (std::size_t i = 0; i < imageFiles.size(); ++i)
            if (!existed[i]) fs::remove(imageFiles[i], error);
        throw;
    }
    return tablePath;
}

void printWritten(const fs::path& output, const fs::path& table, const io::LabelMap& labels,
                  std::size_t entries)
{
    const glm::dvec3 spacing = labels.grid.spacingMm();
    std::printf("%s\n", output.c_str());
    std::printf("  grid        %d x %d x %d, %.4g x %.4g x %.4g mm\n", labels.grid.dims.x,
                labels.grid.dims.y, labels.grid.dims.z, spacing.x, spacing.y, spacing.z);
    std::printf("  labels      %zu distinct non-zero values\n", labels.distinctLabels().size());
    if (!table.empty()) std::printf("  table       %s (%zu entries)\n", table.c_str(), entries);
}

const char* kOutputHelp =
    "output image: .nii, .nii.gz, .nrrd, .nhdr, .mgz, .mgh (names and colours in X.ctbl beside "
    "it)";

CommandRunner addExportLabels(CLI::App& parent)
{
    struct Options {
        LabelOptions labels;
        std::string like;
        int resolution = 0;
        std::string output;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = parent.add_subcommand(
        "labels", "A label map resampled (nearest neighbour) onto another grid, in another format");
    addLabelOptions(*command, options->labels, true);
    command->add_option("--like", options->like,
                        "image whose grid the labels take (default: the label map's own)");
    command
        ->add_option("--resolution", options->resolution,
                     "voxels along the longest side of the grid (of --like, or the label map's)")
        ->check(CLI::Range(2, 2048));
    command
        ->add_option("--output", options->output,
                     std::string(kOutputHelp) + ", or .seg.nrrd (a 3D Slicer segmentation)")
        ->required();
    command->footer("With --ids or --names only those labels are kept (the others become 0).");
    return [options] {
        const fs::path output = options->output;
        io::checkOutputPath(output, io::kImageWriteExtensions, "--output");
        const LabelOptions& labelOptions = options->labels;
        std::vector<io::CommandInput> inputs = labelInputs(labelOptions);
        inputs.push_back({"--like", options->like});
        io::refuseOverwritingInputs(filesWritten(output), inputs);
        io::LabelMap labels;
        if (labelOptions.ids.empty() && labelOptions.names.empty()) {
            labels = io::readLabelMap(labelOptions.labelsPath);
        } else {
            const SelectedLabels selected = loadSelectedLabels(labelOptions);
            labels = selected.labels;
            const std::set<std::uint16_t> keep(selected.ids.begin(), selected.ids.end());
            for (std::uint16_t& label : labels.labels)
                if (label != 0 && !keep.count(label)) label = 0;
        }
        io::Grid grid = options->like.empty() ? labels.grid : gridOfImage(options->like);
        if (options->resolution > 0)
            grid = segmentation::gridWithResolution(grid, options->resolution);
        if (!segmentation::sameGrid(grid, labels.grid))
            labels = segmentation::resampleNearest(labels, grid);

        const std::optional<io::LabelTable> given =
            labelTableFor(labelOptions.labelsPath, labelOptions.labelTable);
        io::LabelTable table;
        for (std::uint16_t id : labels.distinctLabels()) {
            io::LabelEntry entry;
            entry.name = "label " + std::to_string(id);
            entry.colour = glm::u8vec3(glm::round(io::paletteColour(id) * 255.0f));
            entry.hasColour = true;
            if (given) {
                const auto found = given->entries.find(id);
                if (found != given->entries.end()) {
                    if (!found->second.name.empty()) entry.name = found->second.name;
                    if (found->second.hasColour) entry.colour = found->second.colour;
                }
            }
            table.entries[id] = entry;
        }
        const fs::path tablePath = writeImageWithTable(labels, table, output);
        printWritten(output, tablePath, labels, table.entries.size());
        return 0;
    };
}

CommandRunner addExportTags(CLI::App& parent)
{
    struct Options {
        SceneFlags scene;
        std::string output;
    };
    auto options = std::make_shared<Options>();
    options->scene.spec.tags.enabled = true;
    CLI::App* command = parent.add_subcommand(
        "tags", "The tag volume the renderer uses (paper §7): per voxel of the volume's grid, 0 "
                "untagged or the tag index i, tag i's name and colour in X.ctbl beside it");
    addSceneFlags(*command, options->scene);
    command->add_option("--output", options->output, kOutputHelp)->required();
    command->footer(
        "Takes render's scene flags (--volume, --labels, --label-table, --tag-labels, "
        "--tag-colour, --preset, ...); --tags is on. The grid is the rendered "
        "volume's (downsampled as render does for a volume too large for a 3D texture).");
    return [options] {
        const fs::path output = options->output;
        io::checkOutputPath(output, io::kImageWriteExtensions, "--output");
        if (endsWith(output.filename().string(), ".seg.nrrd"))
            throw Error("--output " + output.string() +
                        ": a tag volume is written as .nii, .nii.gz, .nrrd, .nhdr, .mgz or .mgh");
        const SceneFlags& given = options->scene;
        if (!given.spec.tags.enabled)
            throw Error("export tags: --tags off leaves no tag volume to export");
        const scene::SceneSpec spec = given.finish();
        LabelOptions sceneLabels;
        sceneLabels.labelsPath = spec.labels.string();
        sceneLabels.labelTable = spec.labelTable.string();
        std::vector<io::CommandInput> inputs = labelInputs(sceneLabels);
        inputs.push_back({"--volume", spec.volume.string()});
        for (const fs::path& path : spec.moreLabels) {
            inputs.push_back({"--add-labels", path.string()});
            for (const fs::path& table : io::labelTableFilesBeside(path))
                inputs.push_back({"--add-labels", table.string()});
        }
        inputs.push_back({"--preset", given.presetPath});
        for (const std::string& mesh : given.clipMeshes) inputs.push_back({"--clip-mesh", mesh});
        io::refuseOverwritingInputs(filesWritten(output), inputs);
        const Scene scene = buildScene(spec, &options->scene);
        VOLCLIP_CHECK(!scene.tags.empty());
        io::LabelTable table;
        for (std::size_t i = 0; i < scene.tags.styles.size(); ++i) {
            const render::TagStyle& style = scene.tags.styles[i];
            io::LabelEntry entry;
            entry.name = style.name;
            entry.colour = glm::u8vec3(glm::round(glm::clamp(style.colour, 0.0f, 1.0f) * 255.0f));
            entry.hasColour = true;
            table.entries[std::uint16_t(i + 1)] = entry;
        }
        const fs::path tablePath = writeImageWithTable(*scene.tags.tags, table, output);
        printWritten(output, tablePath, *scene.tags.tags, table.entries.size());
        return 0;
    };
}

} // namespace

CommandRunner addExportCommand(CLI::App& root)
{
    CLI::App* command = root.add_subcommand(
        "export", "Write label maps and tag volumes as NIfTI, NRRD or 3D Slicer segmentations");
    command->require_subcommand(1);
    const CommandRunner labels = addExportLabels(*command);
    const CommandRunner tags = addExportTags(*command);
    CLI::App* labelsCommand = command->get_subcommand("labels");
    return [labels, tags, labelsCommand] { return labelsCommand->parsed() ? labels() : tags(); };
}

} // namespace volclip::app
