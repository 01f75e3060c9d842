#include "volclip/batch/Cohort.h"

#include "volclip/batch/Report.h"
#include "volclip/core/Error.h"
#include "volclip/core/Text.h"
#include "volclip/io/AtomicFile.h"
#include "volclip/render/Overlay.h"
#include "volclip/scene/LabelSelection.h"
#include "volclip/segmentation/LabelSelection.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <set>

namespace volclip::batch {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------------------------
// Manifests

/// The fields of one CSV line (RFC 4180: a field may be quoted, "" a quote inside it).
std::vector<std::string> csvFields(const std::string& line)
{
    std::vector<std::string> fields(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
        const char c = line[i];
        if (quoted) {
            if (c == '"' && i + 1 < line.size() && line[i + 1] == '"')
                fields.back() += '"', ++i;
            else if (c == '"')
                quoted = false;
            else
                fields.back() += c;
        } else if (c == '"') {
            quoted = true;
        } else if (c == ',') {
            fields.emplace_back();
        } else {
            fields.back() += c;
        }
    }
    for (std::string& field : fields) field = trim(field);
    return fields;
}

/// A subject ID names a folder of the output: no separators, no "." or "..", nothing a shell
/// or a file system trips on.
std::string idProblem(const std::string& id)
{
    if (id.empty()) return "an empty subject ID";
    if (id == "." || id == "..") return "subject ID " + id + " names no folder";
    // The output folder's own files, and lists of IDs (--subjects) keep them apart.
    if (id == "batch.json" || id == "index.html")
        return "subject ID " + id + " is the name of a file of the output folder";
    if (id.size() > 200) return "subject ID " + id.substr(0, 40) + "...: longer than 200 bytes";
    for (const char c : id)
        if (c == '/' || c == '\\' || c == ',' || static_cast<unsigned char>(c) < 0x20)
            return "subject ID " + id +
                   " has a character a folder name or an ID list cannot (/, \\, comma, control)";
    return {};
}

fs::path fromFolder(const fs::path& folder, const std::string& path)
{
    if (path.empty()) return {};
    const fs::path given = path;
    return given.is_absolute() ? given : (folder / given).lexically_normal();
}

// ---------------------------------------------------------------------------------------------
// BIDS

bool endsWith(const std::string& text, const std::string& end)
{
    return text.size() >= end.size() &&
           text.compare(text.size() - end.size(), end.size(), end) == 0;
}

/// The `space-X` entity of a BIDS file name, "" for none.
std::string spaceOf(const std::string& name)
{
    const std::size_t at = name.find("space-");
    if (at == std::string::npos) return {};
    return name.substr(at, name.find('_', at) - at);
}

/// Files under `folder` (recursively, sorted) whose names end in one of `ends`.
std::vector<fs::path> filesEndingIn(const fs::path& folder, const std::vector<std::string>& ends)
{
    std::vector<fs::path> found;
    std::error_code error;
    for (auto it = fs::recursive_directory_iterator(folder, error);
         !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
        if (!it->is_regular_file(error)) continue;
        const std::string name = it->path().filename().string();
        for (const std::string& end : ends)
            if (endsWith(name, end)) found.push_back(it->path());
    }
    std::sort(found.begin(), found.end());
    return found;
}

/// The first of `files` in `space` ("" for none), else the first.
std::optional<fs::path> inSpace(const std::vector<fs::path>& files, const std::string& space)
{
    for (const fs::path& file : files)
        if (spaceOf(file.filename().string()) == space) return file;
    if (files.empty()) return std::nullopt;
    return files.front();
}

// ---------------------------------------------------------------------------------------------
// Hashes

/// FNV-1a, 64 bits: not for security, for "has this changed".
struct Fnv {
    std::uint64_t value = 0xcbf29ce484222325ull;
    void add(const char* data, std::size_t size)
    {
        // Eight bytes a step (FNV-1a over 64-bit words, then the tail's bytes): a cohort's
        // volumes are hashed on every run, at memory speed rather than a byte at a time.
        std::size_t i = 0;
        for (; i + 8 <= size; i += 8) {
            std::uint64_t word;
            std::memcpy(&word, data + i, 8);
            value ^= word;
            value *= 0x100000001b3ull;
            // The product carries a word's bits upwards only: its high half is folded back
            // down, so that a change in a word's top bits (a float's sign) reaches every bit.
            value ^= value >> 32;
        }
        for (; i < size; ++i) {
            value ^= static_cast<unsigned char>(data[i]);
            value *= 0x100000001b3ull;
        }
    }
    void add(const std::string& text)
    {
        add(text.data(), text.size());
        add("\0", 1);
    }
    void addFile(const fs::path& path)
    {
        add(path.string());
        std::ifstream in(path, std::ios::binary);
        if (!in) return add("(missing)");
        std::vector<char> buffer(1 << 20);
        while (in) {
            in.read(buffer.data(), std::streamsize(buffer.size()));
            add(buffer.data(), std::size_t(in.gcount()));
        }
    }
};

/// Every file of a volume that is a folder (a DICOM series), sorted.
void addPath(Fnv& hash, const fs::path& path)
{
    std::error_code error;
    if (!fs::is_directory(path, error)) return hash.addFile(path);
    std::vector<fs::path> files;
    for (auto it = fs::recursive_directory_iterator(path, error);
         !error && it != fs::recursive_directory_iterator(); it.increment(error))
        if (it->is_regular_file(error)) files.push_back(it->path());
    std::sort(files.begin(), files.end());
    for (const fs::path& file : files) hash.addFile(file);
}

// ---------------------------------------------------------------------------------------------
// Records

json optionalNumbers(const std::vector<std::optional<double>>& values)
{
    json out = json::array();
    for (const auto& value : values) out.push_back(value ? json(*value) : json(nullptr));
    return out;
}

std::vector<std::optional<double>> optionalNumbersOf(const json& values)
{
    std::vector<std::optional<double>> out;
    for (const json& value : values)
        out.push_back(value.is_number() ? std::optional<double>(value.get<double>())
                                        : std::nullopt);
    return out;
}

std::optional<json> readJson(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) return std::nullopt;
    try {
        return json::parse(in);
    } catch (const json::exception&) {
        return std::nullopt;
    }
}

/// "data:image/png;base64,..." of the picture scaled to `width` pixels wide; "" when it cannot
/// be read.
std::string thumbnailUri(const fs::path& picture, int width)
{
    const cv::Mat image = cv::imread(picture.string(), cv::IMREAD_COLOR);
    if (image.empty()) return {};
    cv::Mat small = image;
    if (image.cols > width) {
        const int height = std::max(1, int(std::lround(double(image.rows) * width / image.cols)));
        cv::resize(image, small, cv::Size(width, height), 0.0, 0.0, cv::INTER_AREA);
    }
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", small, png)) return {};
    return "data:image/png;base64," +
           base64(std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

/// Subject IDs in the order people expect: "sub-2" before "sub-10".
bool naturalLess(const std::string& a, const std::string& b)
{
    std::size_t i = 0;
    std::size_t j = 0;
    while (i < a.size() && j < b.size()) {
        if (std::isdigit(static_cast<unsigned char>(a[i])) &&
            std::isdigit(static_cast<unsigned char>(b[j]))) {
            std::size_t iEnd = i;
            std::size_t jEnd = j;
            while (iEnd < a.size() && std::isdigit(static_cast<unsigned char>(a[iEnd]))) ++iEnd;
            while (jEnd < b.size() && std::isdigit(static_cast<unsigned char>(b[jEnd]))) ++jEnd;
            const std::string x = a.substr(i, iEnd - i);
            const std::string y = b.substr(j, jEnd - j);
            const std::string xs = x.substr(std::min(x.find_first_not_of('0'), x.size()));
            const std::string ys = y.substr(std::min(y.find_first_not_of('0'), y.size()));
            if (xs.size() != ys.size()) return xs.size() < ys.size();
            if (xs != ys) return xs < ys;
            i = iEnd;
            j = jEnd;
        } else {
            if (a[i] != b[j]) return a[i] < b[j];
            ++i;
            ++j;
        }
    }
    if (a.size() - i != b.size() - j) return a.size() - i < b.size() - j;
    return a < b;
}

/// A BIDS segmentation's table given once for the dataset, by the inheritance principle: for
/// sub-01_desc-aseg_dseg.nii.gz with no sub-01_desc-aseg_dseg.tsv beside it, the dataset's
/// desc-aseg_dseg.tsv (the entities but sub- and ses-). Empty when there is none.
fs::path inheritedTable(const fs::path& dataset, const fs::path& dseg)
{
    std::string name = dseg.filename().string();
    name = name.substr(0, name.size() - std::string(".nii.gz").size()) + ".tsv";
    std::error_code error;
    if (fs::exists(dseg.parent_path() / name, error)) return {}; // beside: found by the reader
    std::string entities;
    for (const std::string& part : splitAt(name, '_'))
        if (part.rfind("sub-", 0) != 0 && part.rfind("ses-", 0) != 0)
            entities += (entities.empty() ? "" : "_") + part;
    const fs::path table = dataset / entities;
    return fs::is_regular_file(table, error) ? table : fs::path{};
}

} // namespace

std::vector<Subject> readManifest(const fs::path& csv)
{
    std::ifstream in(csv, std::ios::binary);
    if (!in) throw Error(csv.string() + ": cannot be read");
    const fs::path folder = csv.parent_path();
    std::string line;
    int number = 0;
    std::map<std::string, std::size_t> columns;
    std::vector<Subject> subjects;
    std::set<std::string> ids;
    const auto fail = [&](const std::string& problem) {
        throw Error(csv.string() + ":" + std::to_string(number) + ": " + problem);
    };
    while (std::getline(in, line)) {
        ++number;
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3); // a BOM
        if (trim(line).empty() || line[0] == '#') continue;
        const std::vector<std::string> fields = csvFields(line);
        if (columns.empty()) {
            static const std::set<std::string> known{"subject", "volume", "labels",
                                                     "overlay", "preset", "label_table"};
            for (std::size_t i = 0; i < fields.size(); ++i) {
                if (!known.count(fields[i]))
                    fail("unknown column \"" + fields[i] +
                         "\" (the header names subject, volume and optionally labels, overlay, "
                         "preset, label_table)");
                if (!columns.emplace(fields[i], i).second)
                    fail("column " + fields[i] + " given twice");
            }
            for (const char* required : {"subject", "volume"})
                if (!columns.count(required))
                    fail(std::string("the header has no ") + required +
                         " column (expected a header such as subject,volume,labels)");
            continue;
        }
        if (fields.size() != columns.size())
            fail(std::to_string(fields.size()) + " fields, the header has " +
                 std::to_string(columns.size()));
        const auto field = [&](const char* name) {
            const auto it = columns.find(name);
            return it == columns.end() ? std::string() : fields[it->second];
        };
        Subject subject;
        subject.id = field("subject");
        if (const std::string problem = idProblem(subject.id); !problem.empty()) fail(problem);
        if (!ids.insert(subject.id).second) fail("subject " + subject.id + " given twice");
        if (field("volume").empty()) fail("subject " + subject.id + " has no volume");
        subject.volume = fromFolder(folder, field("volume"));
        subject.labels = fromFolder(folder, field("labels"));
        subject.overlay = fromFolder(folder, field("overlay"));
        subject.preset = fromFolder(folder, field("preset"));
        subject.labelTable = fromFolder(folder, field("label_table"));
        subjects.push_back(std::move(subject));
    }
    if (columns.empty()) throw Error(csv.string() + ": empty (expected a header line)");
    if (subjects.empty()) throw Error(csv.string() + ": no subject after the header");
    return subjects;
}

std::vector<Subject> findBidsSubjects(const fs::path& folder)
{
    std::error_code error;
    if (!fs::is_directory(folder, error)) throw Error(folder.string() + ": not a folder");
    std::vector<fs::path> folders;
    for (const auto& entry : fs::directory_iterator(folder, error))
        if (entry.is_directory(error) && entry.path().filename().string().rfind("sub-", 0) == 0)
            folders.push_back(entry.path());
    if (folders.empty())
        throw Error(folder.string() + ": no sub-* folder (expected BIDS derivatives)");
    std::sort(folders.begin(), folders.end(), [](const fs::path& a, const fs::path& b) {
        return naturalLess(a.filename().string(), b.filename().string());
    });
    std::vector<Subject> subjects;
    for (const fs::path& subjectFolder : folders) {
        Subject subject;
        subject.id = subjectFolder.filename().string();
        const auto t1 = inSpace(filesEndingIn(subjectFolder, {"_T1w.nii.gz", "_T1w.nii"}), "");
        const std::string space = t1 ? spaceOf(t1->filename().string()) : "";
        if (t1) {
            subject.volume = *t1;
        } else {
            for (const char* name : {"T1.mgz", "orig.mgz"})
                if (fs::is_regular_file(subjectFolder / "mri" / name, error) &&
                    subject.volume.empty())
                    subject.volume = subjectFolder / "mri" / name;
        }
        if (const auto dseg = inSpace(filesEndingIn(subjectFolder, {"_dseg.nii.gz"}), space)) {
            subject.labels = *dseg;
            subject.labelTable = inheritedTable(folder, *dseg);
        } else if (const auto aseg = filesEndingIn(subjectFolder, {"aparc+aseg.mgz"});
                   !aseg.empty())
            subject.labels = aseg.front();
        if (subject.volume.empty())
            subject.problem = subjectFolder.string() +
                              ": no T1w image (*_T1w.nii.gz, or FreeSurfer's mri/T1.mgz)";
        else if (subject.labels.empty())
            subject.problem = subjectFolder.string() +
                              ": no segmentation (*_dseg.nii.gz, or FreeSurfer's aparc+aseg.mgz)";
        subjects.push_back(std::move(subject));
    }
    return subjects;
}

Shard parseShard(const std::string& text, const std::string& flag)
{
    const std::size_t slash = text.find('/');
    const auto number = [&](const std::string& part, int& out) {
        const auto result = std::from_chars(part.data(), part.data() + part.size(), out);
        return !part.empty() && result.ec == std::errc{} && result.ptr == part.data() + part.size();
    };
    Shard shard;
    if (slash == std::string::npos || !number(text.substr(0, slash), shard.index) ||
        !number(text.substr(slash + 1), shard.count) || shard.count < 1 || shard.index < 0 ||
        shard.index >= shard.count)
        throw Error(flag + " " + text + ": expected K/N with 0 <= K < N, for example 0/32");
    return shard;
}

std::vector<Subject> shardOf(const std::vector<Subject>& subjects, const Shard& shard)
{
    std::vector<Subject> taken;
    for (std::size_t i = std::size_t(shard.index); i < subjects.size();
         i += std::size_t(shard.count))
        taken.push_back(subjects[i]);
    return taken;
}

std::vector<std::string> viewNames()
{
    std::vector<std::string> names{"preset"};
    for (const std::string& side : scene::standardViewNames()) names.push_back(side);
    return names;
}

std::vector<View> parseViews(const std::string& views, int turntable, const std::string& flag)
{
    if (turntable < 0 || turntable > 3600)
        throw Error("--turntable " + std::to_string(turntable) + ": expected 0 .. 3600 steps");
    std::vector<View> out;
    std::set<std::string> seen;
    for (const std::string& item : splitAt(views, ',')) {
        const std::string name = trim(item);
        if (name.empty()) continue;
        if (!seen.insert(name).second) throw Error(flag + " " + views + ": " + name + " twice");
        View view;
        view.name = name;
        if (name != "preset") {
            const auto& sides = scene::standardViewNames();
            if (std::find(sides.begin(), sides.end(), name) == sides.end()) {
                std::string known;
                for (const std::string& n : viewNames()) known += (known.empty() ? "" : ", ") + n;
                throw Error(flag + " " + views + ": unknown view " + name + " (known: " + known +
                            ")");
            }
            view.side = scene::parseStandardView(name);
        }
        out.push_back(view);
    }
    for (int k = 0; k < turntable; ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "turntable-%03d", k);
        out.push_back({name, std::nullopt, 360.0 * k / turntable});
    }
    if (out.empty()) throw Error(flag + ": no view");
    return out;
}

scene::SceneSpec viewSpec(const scene::SceneSpec& spec, const View& view)
{
    scene::SceneSpec out = spec;
    if (view.side) scene::applyStandardView(out.camera, *view.side);
    out.camera.azimuthDeg += view.turnDeg;
    return out;
}

std::vector<std::string> structuresOf(const scene::SceneSpec& preset)
{
    std::vector<std::string> structures;
    const auto add = [&](const scene::LabelIds& ids, const std::vector<std::string>& names) {
        for (std::uint16_t id : ids) {
            const std::string text = std::to_string(id);
            if (std::find(structures.begin(), structures.end(), text) == structures.end())
                structures.push_back(text);
        }
        for (const std::string& name : names)
            if (std::find(structures.begin(), structures.end(), name) == structures.end())
                structures.push_back(name);
    };
    for (const scene::ClipObjectSpec& object : preset.clip.objects)
        if (object.source == scene::ClipSource::Labels) add(object.labels, object.labelNames);
    if (preset.tags.enabled) {
        add(preset.tags.labels, preset.tags.labelNames);
        add(preset.tags.unclipped, preset.tags.unclippedNames);
        for (const scene::TagStyleSpec& style : preset.tags.styles)
            add(style.labels, style.labelNames);
    }
    add(preset.fade.labels, preset.fade.labelNames);
    if (preset.camera.frame) add(preset.camera.frame->labels, preset.camera.frame->labelNames);
    return structures;
}

std::vector<std::optional<double>> structureVolumes(const std::vector<std::string>& structures,
                                                    const io::LabelMap& labels,
                                                    const io::LabelTable* table)
{
    std::map<std::uint16_t, double> millilitres;
    for (const io::LabelVolume& volume : io::labelVolumes(labels))
        millilitres[volume.id] = volume.millilitres;
    std::vector<std::optional<double>> out;
    for (const std::string& structure : structures) {
        std::optional<std::uint16_t> id;
        if (structure.find_first_not_of("0123456789") == std::string::npos) {
            id = std::uint16_t(std::stoi(structure));
        } else if (table) {
            id = segmentation::labelIdNamed(structure, *table);
        }
        if (!id) {
            out.push_back(std::nullopt);
            continue;
        }
        const auto found = millilitres.find(*id);
        out.push_back(found == millilitres.end() ? 0.0 : found->second);
    }
    return out;
}

std::string inputsHash(const scene::SceneSpec& spec, const fs::path& preset,
                       const std::string& options)
{
    Fnv hash;
    hash.add(VOLCLIP_VERSION);
    hash.add(options);
    hash.addFile(preset);
    std::vector<fs::path> files{spec.volume, spec.labels, spec.labelTable};
    files.insert(files.end(), spec.moreLabels.begin(), spec.moreLabels.end());
    for (const scene::ClipObjectSpec& object : spec.clip.objects)
        if (object.source == scene::ClipSource::Mesh) files.push_back(object.mesh);
    for (const scene::OverlaySpec& overlay : spec.overlays) {
        files.push_back(overlay.file);
        for (const std::string& colours : {overlay.colours, overlay.negativeColours})
            if (!valueNamed<render::ColourMapName>(colours)) files.push_back(colours);
    }
    for (const fs::path& path : files)
        if (!path.empty()) addPath(hash, path);
    for (const fs::path& labels : [&] {
             std::vector<fs::path> maps{spec.labels};
             maps.insert(maps.end(), spec.moreLabels.begin(), spec.moreLabels.end());
             return maps;
         }()) {
        if (labels.empty()) continue;
        // A table the readers refuse (outside the label map's folder) fails the subject when it
        // is rendered; here it is only what it is.
        try {
            for (const fs::path& table : io::labelTableFilesBeside(labels)) hash.addFile(table);
        } catch (const Error& e) {
            hash.add(e.what());
        }
    }
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash.value));
    return hex;
}

void writeRecord(const fs::path& outputFolder, const SubjectRecord& record)
{
    json out = {{"subject", record.subject},     {"status", record.ok ? "ok" : "failed"},
                {"transient", record.transient}, {"inputs_hash", record.inputsHash},
                {"views", record.views},         {"volumes_ml", optionalNumbers(record.volumesMl)},
                {"warnings", record.warnings},   {"rendered_at", record.renderedAt},
                {"prepare_s", record.prepareS},  {"render_s", record.renderS}};
    if (!record.ok) out["error"] = record.error;
    const fs::path folder = outputFolder / record.subject;
    fs::create_directories(folder);
    io::writeTextAtomically(folder / "subject.json", out.dump(2) + "\n");
}

std::optional<SubjectRecord> readRecord(const fs::path& outputFolder, const std::string& subject)
{
    const auto document = readJson(outputFolder / subject / "subject.json");
    if (!document || !document->is_object()) return std::nullopt;
    try {
        SubjectRecord record;
        const json& d = *document;
        record.subject = d.at("subject").get<std::string>();
        record.ok = d.at("status").get<std::string>() == "ok";
        record.error = d.value("error", std::string());
        record.transient = d.value("transient", false);
        record.inputsHash = d.at("inputs_hash").get<std::string>();
        record.views = d.at("views").get<std::vector<std::string>>();
        record.volumesMl = optionalNumbersOf(d.at("volumes_ml"));
        record.warnings = d.value("warnings", std::vector<std::string>());
        record.renderedAt = d.value("rendered_at", std::string());
        record.prepareS = d.value("prepare_s", 0.0);
        record.renderS = d.value("render_s", 0.0);
        if (record.subject != subject) return std::nullopt;
        return record;
    } catch (const json::exception&) {
        return std::nullopt;
    }
}

void writeBatchInfo(const fs::path& outputFolder, const BatchInfo& info)
{
    const json out = {
        {"preset", info.preset}, {"views", info.views}, {"structures", info.structures}};
    fs::create_directories(outputFolder);
    io::writeTextAtomically(outputFolder / "batch.json", out.dump(2) + "\n");
}

int writeCohortReport(const fs::path& outputFolder)
{
    const auto info = readJson(outputFolder / "batch.json");
    if (!info || !info->is_object())
        throw Error(outputFolder.string() +
                    ": no batch.json (not the output folder of volclip batch)");
    Report report;
    try {
        report.title = "volclip cohort: " + info->at("preset").get<std::string>();
        report.views = info->at("views").get<std::vector<std::string>>();
        report.structures = info->at("structures").get<std::vector<std::string>>();
    } catch (const json::exception& e) {
        throw Error((outputFolder / "batch.json").string() + ": " + e.what());
    }
    report.generated = utcNow() + ", volclip " + VOLCLIP_VERSION;
    std::vector<std::string> subjects;
    std::error_code error;
    for (const auto& entry : fs::directory_iterator(outputFolder, error))
        if (entry.is_directory(error) && fs::is_regular_file(entry.path() / "subject.json", error))
            subjects.push_back(entry.path().filename().string());
    std::sort(subjects.begin(), subjects.end(), naturalLess);
    for (const std::string& subject : subjects) {
        const auto record = readRecord(outputFolder, subject);
        if (!record) continue;
        ReportRow row;
        row.subject = subject;
        row.ok = record->ok;
        row.error = record->error;
        if (record->ok)
            for (const std::string& view : record->views)
                row.pictures.push_back(
                    {view, subject + "/" + view + ".png",
                     thumbnailUri(outputFolder / subject / (view + ".png"), 160)});
        row.volumesMl = record->volumesMl;
        row.volumesMl.resize(report.structures.size());
        report.rows.push_back(std::move(row));
    }
    io::writeTextAtomically(outputFolder / "index.html", reportHtml(report));
    return int(report.rows.size());
}

std::string utcNow()
{
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    char text[32];
    std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc);
    return text;
}

} // namespace volclip::batch
