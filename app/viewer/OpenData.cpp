#include "OpenData.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Message.h"
#include "volclip/io/DicomSeries.h"
#include "volclip/core/Error.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/SlicerSegmentation.h"
#include "volclip/scene/Preset.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace fs = std::filesystem;

namespace volclip::app {

namespace {

std::string lower(std::string text)
{
    for (char& c : text) c = char(std::tolower(static_cast<unsigned char>(c)));
    return text;
}

bool endsWith(const std::string& text, const std::string& end)
{
    return text.size() >= end.size() &&
           text.compare(text.size() - end.size(), end.size(), end) == 0;
}

bool endsWithAny(const std::string& name, std::initializer_list<const char*> ends)
{
    return std::any_of(ends.begin(), ends.end(),
                       [&](const char* end) { return endsWith(name, end); });
}

[[noreturn]] void fail(const fs::path& path, const std::string& problem)
{
    throw Error(path.string() + ": " + problem);
}

} // namespace

const char* dataKindName(DataKind kind)
{
    switch (kind) {
    case DataKind::Volume: return "volume";
    case DataKind::LabelMap: return "label map";
    case DataKind::Mesh: return "mesh";
    case DataKind::Preset: return "preset";
    case DataKind::Dicom: return "DICOM folder";
    }
    return "?";
}

bool looksLikeLabelMap(const io::RawImage& image)
{
    if (!io::isIntegerType(image.type) || image.slope != 1.0 || image.intercept != 0.0)
        return false;
    const glm::ivec3 dims = image.grid.dims;
    std::size_t nonZero = 0, sameAsNext = 0;
    for (std::size_t row = 0; row < std::size_t(dims.y) * std::size_t(dims.z); ++row) {
        const std::size_t first = row * std::size_t(dims.x);
        for (int x = 0; x < dims.x; ++x) {
            const double value = image.storedValue(first + std::size_t(x));
            if (value < 0.0 || value > 65535.0) return false;
            if (value == 0.0) continue;
            ++nonZero;
            if (x + 1 < dims.x && image.storedValue(first + std::size_t(x) + 1) == value)
                ++sameAsNext;
        }
    }
    return nonZero > 0 && 2 * sameAsNext >= nonZero;
}

DataFile classifyData(const fs::path& path)
{
    std::error_code error;
    const fs::file_status status = fs::status(path, error);
    if (error || status.type() == fs::file_type::not_found) fail(path, "no such file or folder");
    if (status.type() == fs::file_type::directory) return {path, DataKind::Dicom};
    if (status.type() != fs::file_type::regular) fail(path, "not a file or a folder");
    const std::string name = lower(path.filename().string());
    // A DICOMDIR, or one file of a series: the folder it is in is what the user means.
    const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (name == "dicomdir") return {folder, DataKind::Dicom};
    if (endsWith(name, ".json")) return {path, DataKind::Preset};
    // .surf.gii ends with .gii; a FreeSurfer surface (lh.pial) goes by its magic bytes.
    if (endsWithAny(name, {".stl", ".obj", ".ply", ".off", ".gii"}) || io::isMeshFile(path))
        return {path, DataKind::Mesh};
    if (endsWithAny(name, {".nrrd", ".nhdr"}) && io::isSlicerSegmentation(path))
        return {path, DataKind::LabelMap};
    const bool image = endsWithAny(name, {".nii", ".nii.gz", ".hdr", ".hdr.gz", ".nrrd", ".nhdr",
                                          ".mha", ".mhd", ".mgh", ".mgz", ".mgh.gz"});
    if (!image) {
        if (io::isDicomPath(path)) return {folder, DataKind::Dicom};
        fail(path,
             "unknown kind of file: the viewer opens volumes and label maps (.nii, "
             ".nii.gz, .hdr, .nrrd, .nhdr, .seg.nrrd, .mha, .mhd, .mgh, .mgz), DICOM files and "
             "folders, "
             "meshes (.stl, .obj, .ply, .off, .gii, .surf.gii, FreeSurfer surfaces) and "
             "presets (.json)");
    }
    if (!io::labelTableFilesBeside(path).empty()) return {path, DataKind::LabelMap};
    const io::RawImage raw = io::readImage(path);
    return {path, looksLikeLabelMap(raw) ? DataKind::LabelMap : DataKind::Volume};
}

scene::SceneSpec specWithData(const scene::SceneSpec& shown, const std::vector<DataFile>& files)
{
    const auto named = [&](DataKind kind) {
        std::vector<const DataFile*> found;
        for (const DataFile& file : files)
            if (file.kind == kind) found.push_back(&file);
        return found;
    };
    const auto list = [](const std::vector<const DataFile*>& found) {
        std::string text;
        for (const DataFile* file : found) text += (text.empty() ? "" : ", ") + file->path.string();
        return text;
    };
    if (!named(DataKind::Dicom).empty())
        throw InternalError("specWithData: a DICOM folder is opened by choosing a series");
    const auto presets = named(DataKind::Preset);
    const auto volumes = named(DataKind::Volume);
    if (presets.size() > 1)
        throw Error("several presets at once (" + list(presets) + "): open one");
    if (volumes.size() > 1)
        throw Error("several volumes at once (" + list(volumes) +
                    "): open one volume, with label maps and meshes if you like");
    scene::SceneSpec spec = presets.empty() ? shown : scene::loadPreset(presets.front()->path);
    if (!volumes.empty()) {
        scene::SceneSpec fresh;
        fresh.render.size = spec.render.size;
        fresh.render.background = spec.render.background;
        fresh.volume = volumes.front()->path;
        fresh.series = volumes.front()->series;
        spec = std::move(fresh);
    }
    for (const DataFile* labels : named(DataKind::LabelMap)) {
        if (spec.labels.empty())
            spec.labels = labels->path;
        else if (labels->path != spec.labels &&
                 std::find(spec.moreLabels.begin(), spec.moreLabels.end(), labels->path) ==
                     spec.moreLabels.end())
            spec.moreLabels.push_back(labels->path);
    }
    for (const DataFile* mesh : named(DataKind::Mesh))
        spec.clip.objects.push_back(scene::ClipObjectSpec::ofMesh(mesh->path));
    return spec;
}

fs::path recentFilesPath()
{
    const char* config = std::getenv("XDG_CONFIG_HOME");
    if (config && *config) return fs::path(config) / "volclip" / "recent.txt";
    const char* home = std::getenv("HOME");
    return fs::path(home && *home ? home : ".") / ".config" / "volclip" / "recent.txt";
}

std::vector<fs::path> readRecentFiles()
{
    std::vector<fs::path> paths;
    std::ifstream in(recentFilesPath());
    for (std::string line; std::getline(in, line) && paths.size() < kRecentFiles;)
        if (!line.empty()) paths.emplace_back(line);
    return paths;
}

std::vector<fs::path> rememberRecentFiles(const std::vector<fs::path>& opened)
{
    std::vector<fs::path> paths;
    for (const fs::path& path : opened) {
        std::error_code error;
        const fs::path absolute = fs::absolute(path, error);
        const fs::path normal = error ? path : absolute.lexically_normal();
        if (std::find(paths.begin(), paths.end(), normal) == paths.end()) paths.push_back(normal);
    }
    for (const fs::path& path : readRecentFiles())
        if (std::find(paths.begin(), paths.end(), path) == paths.end()) paths.push_back(path);
    if (paths.size() > kRecentFiles) paths.resize(kRecentFiles);
    const fs::path file = recentFilesPath();
    try {
        std::error_code error;
        fs::create_directories(file.parent_path(), error);
        io::writeAtomically(file, [&](const fs::path& temporary) {
            std::ofstream out(temporary);
            for (const fs::path& path : paths) out << path.string() << '\n';
            if (!out.flush()) throw Error(file.string() + ": cannot be written");
        });
    } catch (const std::exception& e) {
        warn(std::string("recent files not kept: ") + e.what());
    }
    return paths;
}

} // namespace volclip::app
