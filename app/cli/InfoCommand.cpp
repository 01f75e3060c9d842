#include "Commands.h"
#include "ImageInfo.h"
#include "OutputFiles.h"

#include "volclip/io/DicomSeries.h"
#include "volclip/core/Error.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/core/Message.h"
#include "volclip/io/RawImage.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/segmentation/MeshCheck.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <system_error>

namespace volclip::app {

namespace {

struct ImageSummary {
    io::RawImage image;
    double minValue = 0.0;
    double maxValue = 0.0;
    std::uint64_t nonFinite = 0;       // NaN and Inf voxels, left out of the range
    std::vector<std::uint32_t> labels; // distinct non-zero values of an integer image
    std::optional<io::LabelTable> table;
};

ImageSummary summarize(const std::filesystem::path& path, const std::string& series)
{
    ImageSummary summary{
        io::readImage(path, io::ImageReadOptions{0, series}), 0.0, 0.0, 0, {}, std::nullopt};
    const io::RawImage& image = summary.image;
    const std::size_t count = image.grid.voxelCount();
    double lo = std::numeric_limits<double>::infinity();
    double hi = -lo;
    for (std::size_t i = 0; i < count; ++i) {
        const double v = image.value(i);
        if (!std::isfinite(v)) {
            ++summary.nonFinite;
            continue;
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    // As render refuses it (io::volumeFromRaw): an image without one finite intensity has no
    // range to print.
    if (count > 0 && summary.nonFinite == count)
        throw Error(path.string() + ": contains NaN or Inf intensities (no voxel is finite)");
    summary.minValue = count ? lo : 0.0;
    summary.maxValue = count ? hi : 0.0;
    if (io::isIntegerType(image.type)) {
        std::set<std::uint32_t> distinct;
        for (std::size_t i = 0; i < count && distinct.size() <= 65536; ++i) {
            const double v = image.storedValue(i);
            if (v != 0.0) distinct.insert(std::uint32_t(std::int64_t(v)));
        }
        summary.labels.assign(distinct.begin(), distinct.end());
        summary.table = io::findLabelTableBeside(path);
    }
    return summary;
}

nlohmann::json seriesJson(const io::DicomSeries& series)
{
    return {{"number", series.number},
            {"uid", series.uid},
            {"description", series.description},
            {"modality", series.modality},
            {"series_number", series.seriesNumber},
            {"slices", series.slices},
            {"columns", series.columns},
            {"rows", series.rows},
            {"series_date", series.seriesDate},
            {"patient_name", series.patientName},
            {"patient_id", series.patientId},
            {"study_uid", series.studyUid},
            {"study_description", series.studyDescription},
            {"study_date", series.studyDate},
            {"not_volume", series.notVolume},
            {"middle_file", series.middleFile.string()}};
}

/// What a DICOM scan could not read, and where it stopped: "unreadable" [{file, message}] and
/// "scan_stopped" ("" when it looked at everything).
void addScanProblems(nlohmann::json& json, const io::DicomScan& scan)
{
    nlohmann::json unreadable = nlohmann::json::array();
    for (const io::UnreadableDicomFile& file : scan.unreadable)
        unreadable.push_back({{"file", file.file.string()}, {"message", oneLine(file.message)}});
    json["unreadable"] = unreadable;
    json["scan_stopped"] = scan.stopped;
}

nlohmann::json seriesListJson(const std::filesystem::path& path, const io::DicomScan& scan)
{
    nlohmann::json all = nlohmann::json::array();
    for (const io::DicomSeries& series : scan.series) all.push_back(seriesJson(series));
    nlohmann::json json = {{"file", path.string()}, {"format", "DICOM"}, {"series", all}};
    addScanProblems(json, scan);
    return json;
}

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
        std::cout << dumpJson(seriesListJson(path, scan)) << '\n';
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

/// Whether `path` is listed as a tree of series rather than shown as one volume: several
/// series, or a folder whose one series is not one volume (one file that is not is refused,
/// naming its problem).
bool listsSeries(const std::filesystem::path& path, const io::DicomScan& scan)
{
    std::error_code error;
    return scan.series.size() > 1 ||
           (!scan.series.front().notVolume.empty() && std::filesystem::is_directory(path, error));
}

nlohmann::json toJson(const std::filesystem::path& path, const ImageSummary& summary)
{
    const io::RawImage& image = summary.image;
    const glm::dvec3 spacing = image.grid.spacingMm();
    nlohmann::json worldFromVoxel = nlohmann::json::array();
    for (int row = 0; row < 4; ++row)
        for (int column = 0; column < 4; ++column)
            worldFromVoxel.push_back(image.grid.worldFromVoxel[column][row] + 0.0); // no -0
    nlohmann::json json = {
        {"file", path.string()},
        {"format", io::imageFormatName(image.format)},
        {"dims", {image.grid.dims.x, image.grid.dims.y, image.grid.dims.z}},
        {"spacing", {spacing.x, spacing.y, spacing.z}},
        {"world_from_voxel", worldFromVoxel},
        {"geometry_source", image.geometrySource},
        {"type", io::scalarTypeName(image.type)},
        {"range", {summary.minValue, summary.maxValue}},
        {"non_finite", summary.nonFinite},
        {"frames", image.frames},
    };
    if (image.series) json["series"] = seriesJson(*image.series);
    if (io::isIntegerType(image.type)) {
        json["labels"] = summary.labels.size();
        if (summary.table) {
            nlohmann::json names = nlohmann::json::object();
            for (const auto& [id, entry] : summary.table->entries)
                names[std::to_string(id)] = entry.name;
            json["label_names"] = names;
        }
    }
    return json;
}

/// A value as "%.4f" shows it, without "-0.0000" for the negative zeros (and round-offs) that
/// an LPS to RAS flip of a zero leaves.
double shownFixed4(double value)
{
    return std::abs(value) < 5e-5 ? 0.0 : value;
}

void printText(const std::filesystem::path& path, const ImageSummary& summary)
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

/// A 3D Slicer segmentation: its flattened label map described like any label map, then its
/// segments (ID in volclip, name, colour, layer and LabelValue in the file).
ImageSummary summarizeSegmentation(const io::SlicerSegmentation& segmentation)
{
    ImageSummary summary;
    summary.image.format = io::ImageFormat::Nrrd;
    summary.image.grid = segmentation.labels.grid;
    summary.image.type = io::ScalarType::UInt16;
    summary.image.geometrySource = segmentation.geometrySource;
    summary.image.bytes.resize(segmentation.labels.labels.size() * 2);
    std::memcpy(summary.image.bytes.data(), segmentation.labels.labels.data(),
                summary.image.bytes.size());
    const auto& labels = segmentation.labels.labels;
    summary.minValue = labels.empty() ? 0.0 : *std::min_element(labels.begin(), labels.end());
    summary.maxValue = labels.empty() ? 0.0 : *std::max_element(labels.begin(), labels.end());
    for (std::uint16_t id : segmentation.labels.distinctLabels()) summary.labels.push_back(id);
    summary.table = segmentation.table();
    return summary;
}

nlohmann::json segmentationJson(const std::filesystem::path& path,
                                const io::SlicerSegmentation& segmentation,
                                const ImageSummary& summary)
{
    nlohmann::json out = toJson(path, summary);
    out["format"] = "NRRD (3D Slicer segmentation)";
    out["layers"] = segmentation.layers;
    out["overlap_voxels"] = segmentation.overlapVoxels;
    nlohmann::json segments = nlohmann::json::array();
    for (const io::SlicerSegment& segment : segmentation.segments) {
        const glm::u8vec3 colour = summary.table->entries.at(segment.label).colour;
        segments.push_back({{"id", segment.label},
                            {"segment_id", segment.id},
                            {"name", segment.name},
                            {"colour", {colour.r, colour.g, colour.b}},
                            {"layer", segment.layer},
                            {"label_value", segment.labelValue}});
    }
    out["segments"] = segments;
    return out;
}

/// The volume of each label of `labels`, named from `table` where it names them: for
/// `info --volumes`.
nlohmann::json volumesJson(const io::LabelMap& labels, const std::optional<io::LabelTable>& table)
{
    nlohmann::json rows = nlohmann::json::array();
    for (const io::LabelVolume& volume : io::labelVolumes(labels)) {
        std::string name;
        if (table) {
            const auto it = table->entries.find(volume.id);
            if (it != table->entries.end()) name = it->second.name;
        }
        rows.push_back({{"id", volume.id},
                        {"name", name},
                        {"voxels", volume.voxels},
                        {"ml", volume.millilitres}});
    }
    return rows;
}

void printVolumes(const io::LabelMap& labels, const nlohmann::json& rows)
{
    std::printf("  volumes     %zu labels, %.6g mL a voxel\n", rows.size(),
                labels.grid.voxelVolumeMm3() / 1000.0);
    std::printf("    %5s %-28s %12s %12s\n", "id", "name", "voxels", "mL");
    for (const nlohmann::json& row : rows)
        std::printf("    %5u %-28s %12llu %12.4f\n", row["id"].get<unsigned>(),
                    escapedText(row["name"].get<std::string>()).c_str(),
                    static_cast<unsigned long long>(row["voxels"].get<std::uint64_t>()),
                    row["ml"].get<double>());
}

void describeSegmentation(const std::filesystem::path& path, bool json, bool volumes)
{
    const io::SlicerSegmentation segmentation = io::readSlicerSegmentation(path);
    const ImageSummary summary = summarizeSegmentation(segmentation);
    const nlohmann::json volumeRows =
        volumes ? volumesJson(segmentation.labels, summary.table) : nlohmann::json();
    if (json) {
        nlohmann::json out = segmentationJson(path, segmentation, summary);
        if (volumes) out["volumes"] = volumeRows;
        std::cout << dumpJson(out) << '\n';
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

/// A mesh or surface: its counts, the checks the clip objects need, its bounds and the space
/// its coordinates were in.
nlohmann::json meshJson(const std::filesystem::path& path, const io::Mesh& mesh)
{
    const segmentation::MeshReport report = segmentation::checkMesh(mesh);
    const segmentation::SelfIntersections crossings = segmentation::countSelfIntersections(mesh);
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi = -lo;
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    nlohmann::json json = {{"file", path.string()},
                           {"format", "mesh"},
                           {"vertices", report.vertices},
                           {"triangles", report.triangles},
                           {"closed", report.closed},
                           {"manifold", report.manifold},
                           {"outward", report.outward},
                           {"components", report.components},
                           {"volume_mm3", report.volumeMm3},
                           {"boundary_edges", report.boundaryEdges},
                           {"non_manifold_edges", report.nonManifoldEdges},
                           {"non_manifold_vertices", report.nonManifoldVertices},
                           {"degenerate_triangles", report.degenerateTriangles},
                           {"self_intersections", nullptr},
                           {"self_intersections_checked", crossings.checked},
                           {"bounds", {{lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z}}},
                           {"space", mesh.space.empty() ? "world mm (as stored)" : mesh.space}};
    // A surface too dense to check within the budget has no count: null, and why, rather than
    // a number a script could take for the answer.
    if (crossings.checked)
        json["self_intersections"] = crossings.pairs;
    else
        json["self_intersections_not_checked"] = crossings.whyNotChecked;
    return json;
}

void describeMesh(const std::filesystem::path& path, bool json)
{
    const io::Mesh mesh = io::readMesh(path);
    const nlohmann::json out = meshJson(path, mesh);
    if (json) {
        std::cout << dumpJson(out) << '\n';
        return;
    }
    const auto yes = [&](const char* key) { return out[key].get<bool>() ? "yes" : "no"; };
    std::printf("%s\n  format      mesh\n  vertices    %zu\n  triangles   %zu\n",
                escapedText(path.string()).c_str(), mesh.positions.size(), mesh.triangles.size());
    std::printf("  closed      %s (%zu boundary edges)\n  manifold    %s (%zu edges with more than "
                "two triangles, %zu vertices where sheets touch, %zu degenerate triangles)\n",
                yes("closed"), out["boundary_edges"].get<std::size_t>(), yes("manifold"),
                out["non_manifold_edges"].get<std::size_t>(),
                out["non_manifold_vertices"].get<std::size_t>(),
                out["degenerate_triangles"].get<std::size_t>());
    if (out["self_intersections_checked"].get<bool>())
        std::printf("  crossings   %zu pairs of triangles that meet without sharing a corner "
                    "(self-intersections)\n",
                    out["self_intersections"].get<std::size_t>());
    else
        std::printf("  crossings   self-intersections: not checked (%s)\n",
                    out["self_intersections_not_checked"].get<std::string>().c_str());
    std::printf("  outward     %s\n  components  %d\n  volume      %.6g mm^3\n", yes("outward"),
                out["components"].get<int>(), out["volume_mm3"].get<double>());
    const auto& b = out["bounds"];
    std::printf("  bounds      %.4g %.4g %.4g .. %.4g %.4g %.4g mm\n", b[0][0].get<double>(),
                b[0][1].get<double>(), b[0][2].get<double>(), b[1][0].get<double>(),
                b[1][1].get<double>(), b[1][2].get<double>());
    std::printf("  space       %s\n", escapedText(out["space"].get<std::string>()).c_str());
    // Held (volclip::warn) until the command has done its work: no warning before an error.
    if (!mesh.spaceWarning.empty()) warn(mesh.spaceWarning);
}

} // namespace

nlohmann::json imageInfoJson(const std::filesystem::path& file, const std::string& series)
{
    std::optional<io::DicomScan> scan;
    if (io::isDicomPath(file)) {
        scan = io::scanDicomSeries(file);
        if (series.empty() && listsSeries(file, *scan)) return seriesListJson(file, *scan);
    }
    if (io::isSlicerSegmentation(file)) {
        const io::SlicerSegmentation segmentation = io::readSlicerSegmentation(file);
        return segmentationJson(file, segmentation, summarizeSegmentation(segmentation));
    }
    if (io::isMeshFile(file)) return meshJson(file, io::readMesh(file));
    nlohmann::json json = toJson(file, summarize(file, series));
    if (scan && std::filesystem::is_directory(file)) addScanProblems(json, *scan);
    return json;
}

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
                    if (listsSeries(file, *scan)) {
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
                const ImageSummary summary = summarize(file, options->series);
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
                const nlohmann::json volumeRows = labels && options->volumes
                                                      ? volumesJson(*labels, summary.table)
                                                      : nlohmann::json();
                if (options->json) {
                    nlohmann::json json = toJson(file, summary);
                    if (scan && std::filesystem::is_directory(file)) addScanProblems(json, *scan);
                    if (!volumeRows.is_null()) json["volumes"] = volumeRows;
                    if (!notLabels.empty()) json["volumes_not_measured"] = notLabels;
                    std::cout << dumpJson(json) << '\n';
                } else {
                    printText(file, summary);
                    // The volume of a folder: what the scan could not read below it.
                    if (scan) printScanProblems(*scan);
                    if (!volumeRows.is_null()) printVolumes(*labels, volumeRows);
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
