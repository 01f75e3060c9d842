#include "volclip/scene/ImageInfo.h"

#include "JsonText.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <system_error>

namespace volclip::scene {

namespace {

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

void addScanProblems(nlohmann::json& json, const io::DicomScan& scan)
{
    nlohmann::json unreadable = nlohmann::json::array();
    for (const io::UnreadableDicomFile& file : scan.unreadable)
        unreadable.push_back({{"file", file.file.string()}, {"message", oneLine(file.message)}});
    json["unreadable"] = unreadable;
    json["scan_stopped"] = scan.stopped;
}

nlohmann::json volumesJson(const std::vector<NamedLabelVolume>& volumes)
{
    nlohmann::json rows = nlohmann::json::array();
    for (const NamedLabelVolume& volume : volumes)
        rows.push_back({{"id", volume.id},
                        {"name", volume.name},
                        {"voxels", volume.voxels},
                        {"ml", volume.millilitres}});
    return rows;
}

nlohmann::json seriesListObject(const std::filesystem::path& path, const io::DicomScan& scan)
{
    nlohmann::json all = nlohmann::json::array();
    for (const io::DicomSeries& series : scan.series) all.push_back(seriesJson(series));
    nlohmann::json json = {{"file", path.string()}, {"format", "DICOM"}, {"series", all}};
    addScanProblems(json, scan);
    return json;
}

nlohmann::json imageSummaryObject(const std::filesystem::path& path, const ImageSummary& summary)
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

nlohmann::json segmentationObject(const std::filesystem::path& path,
                                  const io::SlicerSegmentation& segmentation,
                                  const ImageSummary& summary)
{
    nlohmann::json out = imageSummaryObject(path, summary);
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

} // namespace

ImageSummary summarizeImage(const std::filesystem::path& path, const std::string& series)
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

std::string seriesListJson(const std::filesystem::path& path, const io::DicomScan& scan)
{
    return dumpJson(seriesListObject(path, scan));
}

bool listsSeries(const std::filesystem::path& path, const io::DicomScan& scan)
{
    std::error_code error;
    return scan.series.size() > 1 ||
           (!scan.series.front().notVolume.empty() && std::filesystem::is_directory(path, error));
}

std::string imageSummaryJson(const std::filesystem::path& path, const ImageSummary& summary,
                             const ImageJsonExtras& extras)
{
    nlohmann::json json = imageSummaryObject(path, summary);
    if (extras.scan) addScanProblems(json, *extras.scan);
    if (extras.volumes) json["volumes"] = volumesJson(*extras.volumes);
    if (!extras.volumesNotMeasured.empty())
        json["volumes_not_measured"] = extras.volumesNotMeasured;
    return dumpJson(json);
}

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

std::string segmentationJson(const std::filesystem::path& path,
                             const io::SlicerSegmentation& segmentation,
                             const ImageSummary& summary,
                             const std::vector<NamedLabelVolume>* volumes)
{
    nlohmann::json json = segmentationObject(path, segmentation, summary);
    if (volumes) json["volumes"] = volumesJson(*volumes);
    return dumpJson(json);
}

std::vector<NamedLabelVolume> namedLabelVolumes(const io::LabelMap& labels,
                                                const io::LabelTable* table)
{
    std::vector<NamedLabelVolume> rows;
    for (const io::LabelVolume& volume : io::labelVolumes(labels)) {
        std::string name;
        if (table) {
            const auto it = table->entries.find(volume.id);
            if (it != table->entries.end()) name = it->second.name;
        }
        rows.push_back({volume.id, name, volume.voxels, volume.millilitres});
    }
    return rows;
}

MeshSummary summarizeMesh(const io::Mesh& mesh)
{
    MeshSummary summary;
    summary.report = segmentation::checkMesh(mesh);
    summary.crossings = segmentation::countSelfIntersections(mesh);
    glm::dvec3 lo(std::numeric_limits<double>::infinity());
    glm::dvec3 hi = -lo;
    for (const glm::vec3& p : mesh.positions) {
        lo = glm::min(lo, glm::dvec3(p));
        hi = glm::max(hi, glm::dvec3(p));
    }
    summary.boundsMin = lo;
    summary.boundsMax = hi;
    summary.space = mesh.space.empty() ? "world mm (as stored)" : mesh.space;
    return summary;
}

std::string meshJson(const std::filesystem::path& path, const MeshSummary& summary)
{
    const segmentation::MeshReport& report = summary.report;
    const glm::dvec3& lo = summary.boundsMin;
    const glm::dvec3& hi = summary.boundsMax;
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
                           {"self_intersections_checked", summary.crossings.checked},
                           {"bounds", {{lo.x, lo.y, lo.z}, {hi.x, hi.y, hi.z}}},
                           {"space", summary.space}};
    // A surface too dense to check within the budget has no count: null, and why, rather than
    // a number a script could take for the answer.
    if (summary.crossings.checked)
        json["self_intersections"] = summary.crossings.pairs;
    else
        json["self_intersections_not_checked"] = summary.crossings.whyNotChecked;
    return dumpJson(json);
}

std::string imageInfoJson(const std::filesystem::path& file, const std::string& series)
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
    if (io::isMeshFile(file)) return meshJson(file, summarizeMesh(io::readMesh(file)));
    ImageJsonExtras extras;
    if (scan && std::filesystem::is_directory(file)) extras.scan = &*scan;
    return imageSummaryJson(file, summarizeImage(file, series), extras);
}

} // namespace volclip::scene
