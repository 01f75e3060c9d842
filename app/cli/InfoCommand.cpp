#include "Commands.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/core/Message.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/scene/ImageInfo.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

namespace volclip::app {

namespace {

/// The files a scan could not read, one a line under "unreadable", and where it stopped.
void printScanProblems(const io::DicomScan& scan)
{
    const std::size_t count = scan.unreadable.size();
    if (count > 0) {
        std::printf("  unreadable  %zu %s (in no series)\n", count, count == 1 ? "file" : "files");
        for (const io::UnreadableDicomFile& file : scan.unreadable)
            std::printf("    %s\n", oneLine(file.message).c_str());
    }
    if (!scan.stopped.empty()) std::printf("  stopped     %s\n", oneLine(scan.stopped).c_str());
}

/// A DICOM folder with several series, or one that is not one volume: the tree of patients,
/// studies and series, for --series to choose from, and the files the scan could not read.
void printSeriesList(const std::filesystem::path& path, const io::DicomScan& scan, bool json)
{
    if (json) {
        std::cout << scene::seriesListJson(path, scan) << '\n';
        return;
    }
    std::printf("%s\n  format      DICOM, %zu series (pick one with --series N or UID)\n",
                escapedText(path.string()).c_str(), scan.series.size());
    const std::string tree = io::describeSeriesTree(scan.series);
    std::size_t start = 0;
    while (start < tree.size()) {
        const std::size_t end = tree.find('\n', start);
        std::printf("  %s\n", escapedText(tree.substr(start, end - start)).c_str());
        start = end == std::string::npos ? tree.size() : end + 1;
    }
    printScanProblems(scan);
}

/// A value as "%.4f" shows it, without "-0.0000" for the negative zeros (and round-offs) that
/// an LPS to RAS flip of a zero leaves.
double shownFixed4(double value)
{
    return std::abs(value) < 5e-5 ? 0.0 : value;
}

void printText(const std::filesystem::path& path, const scene::ImageSummary& summary)
{
    const io::RawImage& image = summary.image;
    const glm::dvec3 spacing = image.grid.spacingMm();
    std::printf("%s\n", escapedText(path.string()).c_str());
    std::printf("  format      %s\n", io::imageFormatName(image.format));
    if (image.series)
        std::printf("  series      %s\n", escapedText(io::describeSeries(*image.series)).c_str());
    std::printf(
        "  dims        %d x %d x %d%s\n", image.grid.dims.x, image.grid.dims.y, image.grid.dims.z,
        image.frames > 1 ? (" (" + std::to_string(image.frames) + " frames, first shown)").c_str()
                         : "");
    std::printf("  spacing     %.4g x %.4g x %.4g mm\n", spacing.x, spacing.y, spacing.z);
    std::printf("  type        %s\n", io::scalarTypeName(image.type));
    std::printf(
        "  range       %.6g .. %.6g%s\n", summary.minValue, summary.maxValue,
        summary.nonFinite
            ? (" (finite voxels; " + std::to_string(summary.nonFinite) + " NaN or Inf)").c_str()
            : "");
    std::printf("  worldFromVoxel (from %s)\n", image.geometrySource.c_str());
    for (int row = 0; row < 4; ++row)
        std::printf("    %10.4f %10.4f %10.4f %10.4f\n",
                    shownFixed4(image.grid.worldFromVoxel[0][row]),
                    shownFixed4(image.grid.worldFromVoxel[1][row]),
                    shownFixed4(image.grid.worldFromVoxel[2][row]),
                    shownFixed4(image.grid.worldFromVoxel[3][row]));
    if (!io::isIntegerType(image.type)) return;
    std::printf("  labels      %zu distinct non-zero values\n", summary.labels.size());
    if (!summary.table) return;
    std::printf("  label table %zu names\n", summary.table->entries.size());
    for (std::uint32_t id : summary.labels) {
        const auto it = summary.table->entries.find(std::uint16_t(id));
        if (id <= 65535 && it != summary.table->entries.end())
            std::printf("    %5u %s\n", id, escapedText(it->second.name).c_str());
    }
}

void printVolumes(const io::LabelMap& labels, const std::vector<scene::NamedLabelVolume>& rows)
{
    std::printf("  volumes     %zu labels, %.6g mL a voxel\n", rows.size(),
                labels.grid.voxelVolumeMm3() / 1000.0);
    std::printf("    %5s %-28s %12s %12s\n", "id", "name", "voxels", "mL");
    for (const scene::NamedLabelVolume& row : rows)
        std::printf("    %5u %-28s %12llu %12.4f\n", unsigned(row.id),
                    escapedText(row.name).c_str(), static_cast<unsigned long long>(row.voxels),
                    row.millilitres);
}

const io::LabelTable* tableOf(const scene::ImageSummary& summary)
{
    return summary.table ? &*summary.table : nullptr;
}

void describeSegmentation(const std::filesystem::path& path, bool json, bool volumes)
{
    const io::SlicerSegmentation segmentation = io::readSlicerSegmentation(path);
    const scene::ImageSummary summary = scene::summarizeSegmentation(segmentation);
    const std::vector<scene::NamedLabelVolume> volumeRows =
        volumes ? scene::namedLabelVolumes(segmentation.labels, tableOf(summary))
                : std::vector<scene::NamedLabelVolume>{};
    if (json) {
        std::cout << scene::segmentationJson(path, segmentation, summary,
                                             volumes ? &volumeRows : nullptr)
                  << '\n';
        return;
    }
    printText(path, summary);
    std::printf("  segments    %zu in %d layer(s)%s\n", segmentation.segments.size(),
                segmentation.layers,
                segmentation.overlapVoxels ? (", " + std::to_string(segmentation.overlapVoxels) +
                                              " voxels in several (the last segment wins)")
                                                 .c_str()
                                           : "");
    for (const io::SlicerSegment& segment : segmentation.segments) {
        const glm::u8vec3 colour = summary.table->entries.at(segment.label).colour;
        std::printf("    %5u %-24s #%02x%02x%02x  layer %d value %d (%s)\n",
                    unsigned(segment.label), escapedText(segment.name).c_str(), colour.r, colour.g,
                    colour.b, segment.layer, segment.labelValue, escapedText(segment.id).c_str());
    }
    if (volumes) printVolumes(segmentation.labels, volumeRows);
}

void describeMesh(const std::filesystem::path& path, bool json)
{
    const io::Mesh mesh = io::readMesh(path);
    const scene::MeshSummary summary = scene::summarizeMesh(mesh);
    if (json) {
        std::cout << scene::meshJson(path, summary) << '\n';
        return;
    }
    const segmentation::MeshReport& report = summary.report;
    const auto yes = [](bool value) { return value ? "yes" : "no"; };
    std::printf("%s\n  format      mesh\n  vertices    %zu\n  triangles   %zu\n",
                escapedText(path.string()).c_str(), mesh.positions.size(), mesh.triangles.size());
    std::printf("  closed      %s (%zu boundary edges)\n  manifold    %s (%zu edges with more than "
                "two triangles, %zu vertices where sheets touch, %zu degenerate triangles)\n",
                yes(report.closed), report.boundaryEdges, yes(report.manifold),
                report.nonManifoldEdges, report.nonManifoldVertices, report.degenerateTriangles);
    if (summary.crossings.checked)
        std::printf("  crossings   %zu pairs of triangles that meet without sharing a corner "
                    "(self-intersections)\n",
                    summary.crossings.pairs);
    else
        std::printf("  crossings   self-intersections: not checked (%s)\n",
                    summary.crossings.whyNotChecked.c_str());
    std::printf("  outward     %s\n  components  %d\n  volume      %.6g mm^3\n",
                yes(report.outward), report.components, report.volumeMm3);
    const glm::dvec3& lo = summary.boundsMin;
    const glm::dvec3& hi = summary.boundsMax;
    std::printf("  bounds      %.4g %.4g %.4g .. %.4g %.4g %.4g mm\n", lo.x, lo.y, lo.z, hi.x, hi.y,
                hi.z);
    std::printf("  space       %s\n", escapedText(summary.space).c_str());
    // Held (volclip::warn) until the command has done its work: no warning before an error.
    if (!mesh.spaceWarning.empty()) warn(mesh.spaceWarning);
}

} // namespace

CommandRunner addInfoCommand(CLI::App& root)
{
    struct Options {
        std::vector<std::string> files;
        std::vector<std::string> labelMaps;
        bool json = false;
        bool volumes = false;
        std::string series;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand("info", "Print grid, type, range and labels of images");
    command->add_option(
        "FILE", options->files,
        "images (NIfTI, NRRD, MetaImage, 3D Slicer .seg.nrrd, DICOM file, folder tree or "
        "DICOMDIR) and meshes (.stl .obj .ply .off .gii, FreeSurfer surfaces)");
    command->add_option("--labels", options->labelMaps,
                        "label maps to describe as such (refused when one is not): with "
                        "--volumes, each label's voxels and millilitres");
    command->add_flag("--volumes", options->volumes,
                      "the volume of each label of the label maps (--labels, and FILEs that are "
                      "label maps): voxels, and millilitres from the voxel volume of its grid");
    command->add_option("--series", options->series,
                        "of a DICOM folder with several series (listed without it), the one to "
                        "show: N (from 1, as the listing numbers them over the whole tree) or its "
                        "SeriesInstanceUID");
    command->add_flag("--json", options->json, "one JSON object per file");
    return [options] {
        if (options->files.empty() && options->labelMaps.empty())
            throw Error("info: give a FILE or --labels FILE");
        struct Item {
            std::string file;
            bool labelMap = false;
        };
        std::vector<Item> items;
        for (const std::string& file : options->files) items.push_back({file, false});
        for (const std::string& file : options->labelMaps) items.push_back({file, true});
        int exitCode = 0;
        for (const auto& [file, labelMap] : items) {
            // Each file's warnings go out after what is printed of it (those of the files listed
            // by `continue` below at the next file or the command's end), or, when it is
            // refused, go with it: none precedes an error.
            std::cout.flush();
            flushWarnings();
            try {
                std::optional<io::DicomScan> scan;
                if (io::isDicomPath(file) && std::filesystem::is_directory(file))
                    scan = io::scanDicomSeries(file);
                if (options->series.empty() && io::isDicomPath(file) && !labelMap) {
                    if (!scan) scan = io::scanDicomSeries(file);
                    if (scene::listsSeries(file, *scan)) {
                        printSeriesList(file, *scan, options->json);
                        continue;
                    }
                }
                if (io::isSlicerSegmentation(file)) {
                    describeSegmentation(file, options->json, options->volumes);
                    continue;
                }
                if (io::isMeshFile(file) && !labelMap) {
                    describeMesh(file, options->json);
                    continue;
                }
                const scene::ImageSummary summary = scene::summarizeImage(file, options->series);
                // A label map named by --labels, or any map whose volumes are asked for: refused
                // (as render refuses it) when its values are not labels.
                // A FILE whose values are not labels (a CT's negative HU) has no volumes: said
                // so, not refused.
                std::optional<io::LabelMap> labels;
                std::string notLabels;
                if (labelMap) {
                    labels = io::labelMapFromRaw(summary.image, file);
                } else if (options->volumes && io::isIntegerType(summary.image.type)) {
                    try {
                        labels = io::labelMapFromRaw(summary.image, file);
                    } catch (const Error& e) {
                        notLabels = oneLine(e.what());
                    }
                } else if (options->volumes) {
                    notLabels = file + ": not a label map (" +
                                io::scalarTypeName(summary.image.type) + " values)";
                }
                const bool measured = labels && options->volumes;
                const std::vector<scene::NamedLabelVolume> volumeRows =
                    measured ? scene::namedLabelVolumes(*labels, tableOf(summary))
                             : std::vector<scene::NamedLabelVolume>{};
                if (options->json) {
                    scene::ImageJsonExtras extras;
                    if (scan && std::filesystem::is_directory(file)) extras.scan = &*scan;
                    if (measured) extras.volumes = &volumeRows;
                    extras.volumesNotMeasured = notLabels;
                    std::cout << scene::imageSummaryJson(file, summary, extras) << '\n';
                } else {
                    printText(file, summary);
                    // The volume of a folder: what the scan could not read below it.
                    if (scan) printScanProblems(*scan);
                    if (measured) printVolumes(*labels, volumeRows);
                    if (!notLabels.empty())
                        std::printf("  volumes     none: %s\n", escapedText(notLabels).c_str());
                }
                std::cout.flush();
                flushWarnings();
            } catch (const Error& e) {
                std::cout.flush();
                discardWarnings();
                std::cerr << "volclip: " << oneLine(e.what()) << '\n';
                exitCode = 2;
            }
        }
        return exitCode;
    };
}

} // namespace volclip::app
