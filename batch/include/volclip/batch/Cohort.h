#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/scene/SceneSpec.h"
#include "volclip/scene/StandardViews.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

/// A cohort of subjects rendered with one preset (`volclip batch`, docs/cohorts.md): who the
/// subjects are (a manifest, a BIDS folder), which of them a shard takes, the views, the
/// structures whose volumes the report shows, and what a run records of each subject, so that a
/// later run skips those whose inputs are unchanged and `--report` joins the shards' results.
namespace volclip::batch {

namespace fs = std::filesystem;

/// One subject: its files, and what it is called in the output folder and the report.
struct Subject {
    std::string id;
    fs::path volume;
    fs::path labels;     ///< empty: the preset's
    fs::path labelTable; ///< empty: the table beside the labels (the preset's when given)
    fs::path overlay;    ///< empty: the preset's overlays, if any
    fs::path preset;     ///< empty: the batch's
    /// Why the subject cannot be rendered, found before (no T1w in a BIDS folder): it fails
    /// with this.
    std::string problem;
};

/// A CSV manifest: a header naming the columns, in any order (`subject` and `volume` required;
/// `labels`, `overlay`, `preset` and `label_table` optional), then one subject per line.
/// Relative paths are taken from the manifest's folder. Throws Error "FILE:LINE: problem" for a
/// missing column, an empty or unsafe subject ID (it names a folder), or one given twice.
std::vector<Subject> readManifest(const fs::path& csv);

/// The subjects of a BIDS derivatives folder: each `sub-*` folder, its T1w image
/// (`*_T1w.nii.gz`, `*_T1w.nii`; FreeSurfer's `mri/T1.mgz` or `mri/orig.mgz`) and its
/// segmentation (`*_dseg.nii.gz` of the T1w's space, else FreeSurfer's `aparc+aseg.mgz`), the
/// image with no `space-` entity first. A subject missing one is kept, with its problem.
/// Throws Error when the folder has no `sub-*` folder.
std::vector<Subject> findBidsSubjects(const fs::path& folder);

/// `--shard K/N`: every N-th subject, starting at the K-th (from 0): Slurm array task K of N.
struct Shard {
    int index = 0;
    int count = 1;
};
Shard parseShard(const std::string& text, const std::string& flag);
std::vector<Subject> shardOf(const std::vector<Subject>& subjects, const Shard& shard);

/// A picture of each subject: the preset's camera, a standard side, or a turntable step; each
/// framed as the preset frames (its zoom, target or frame kept).
struct View {
    std::string name; ///< "preset", "left", "turntable-007": the picture is NAME.png
    std::optional<scene::StandardView> side;
    double turnDeg = 0.0; ///< added to the azimuth (a turntable's step)
};
/// "preset,left,superior" and a turntable of `turntable` steps (0: none) after them. Throws
/// Error naming `flag` for an unknown view or a view given twice.
std::vector<View> parseViews(const std::string& views, int turntable, const std::string& flag);
/// The names `parseViews` knows: preset and the standard sides.
std::vector<std::string> viewNames();
/// The spec of a view: the camera from that side.
scene::SceneSpec viewSpec(const scene::SceneSpec& spec, const View& view);

/// The structures whose volumes the report shows: every label item the preset names (clip
/// objects, tags, fading, the camera's frame), an ID or a name (with its alternatives), each
/// once, in the order the preset names them.
std::vector<std::string> structuresOf(const scene::SceneSpec& preset);
/// Each structure's volume in mL in `labels` (voxels times the voxel volume); unknown (nullopt)
/// for a name `table` lacks.
std::vector<std::optional<double>> structureVolumes(const std::vector<std::string>& structures,
                                                    const io::LabelMap& labels,
                                                    const io::LabelTable* table);

/// A hash (hex) of what a subject's pictures are made from: the bytes of every file its spec
/// names (volume, labels, label table, further label maps, clip meshes, overlays and their colour
/// tables) and of the label tables beside its labels, the preset's text, `options` (views, size)
/// and volclip's version. A file that is missing hashes as missing.
std::string inputsHash(const scene::SceneSpec& spec, const fs::path& preset,
                       const std::string& options);

/// What a run records of a subject, in DIR/<subject>/subject.json.
struct SubjectRecord {
    std::string subject;
    bool ok = false;
    std::string error; ///< one line, when !ok
    /// The failure was not the input's (memory, the GPU): a later run tries the subject again.
    bool transient = false;
    std::string inputsHash;
    std::vector<std::string> views;               ///< NAME.png beside the record, in order
    std::vector<std::optional<double>> volumesMl; ///< one per BatchInfo::structures
    std::vector<std::string> warnings;
    std::string renderedAt; ///< UTC, ISO 8601
    double prepareS = 0.0;  ///< reading, meshing, uploading
    double renderS = 0.0;   ///< every view
};
/// Written atomically; throws Error when it cannot be.
void writeRecord(const fs::path& outputFolder, const SubjectRecord& record);
/// The record of DIR/<subject>; none when there is none or it cannot be read.
std::optional<SubjectRecord> readRecord(const fs::path& outputFolder, const std::string& subject);

/// What the batch is, in DIR/batch.json: the preset's name, the views and the structures.
struct BatchInfo {
    std::string preset;
    std::vector<std::string> views;
    std::vector<std::string> structures;
};
void writeBatchInfo(const fs::path& outputFolder, const BatchInfo& info);

/// DIR/index.html (reportHtml) from DIR/batch.json and every DIR/*/subject.json, the rows by
/// subject; returns the number of subjects. Thumbnails are the pictures scaled to 160 pixels
/// wide, in the page. Throws Error when DIR has no batch.json.
int writeCohortReport(const fs::path& outputFolder);

/// The time now, UTC, ISO 8601 ("2026-12-25T10:42:07Z").
std::string utcNow();

} // namespace volclip::batch
