#include "Annotation.h"
#include "Commands.h"
#include "Interrupt.h"
#include "JsonFile.h"
#include "ProgressBar.h"
#include "Timing.h"

#include "volclip/batch/Cohort.h"
#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/core/Text.h"
#include "volclip/gl/Context.h"
#include "volclip/io/Image.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"
#include "volclip/scene/SceneGpu.h"
#include "volclip/scene/Text.h"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <new>
#include <set>

namespace volclip::app {

namespace {

namespace fs = std::filesystem;
using batch::Subject;
using batch::SubjectRecord;
using batch::View;

/// What every subject of a run is rendered with.
struct Batch {
    fs::path presetFile; ///< the batch's; a subject's own preset lies over it
    scene::SceneSpec preset;
    std::vector<View> views;
    std::vector<std::string> structures;
    std::optional<glm::ivec2> size;
    fs::path output;
    std::string options; ///< what besides the files changes the pictures (for the hash)
};

/// The spec of one subject: the preset's, with the subject's files, as `volclip render --preset
/// P --volume V --labels L [--label-table T] [--overlay O] [--size S]` makes it (renderCommand).
/// Throws Error when the preset names a label map and the subject gives none: the preset's
/// labels are another head's.
scene::SceneSpec subjectSpec(const Batch& run, const Subject& subject, const fs::path& presetFile)
{
    scene::SceneSpec spec =
        presetFile == run.presetFile ? run.preset : scene::loadPreset(presetFile);
    spec.volume = subject.volume;
    if (subject.labels.empty() && !spec.labels.empty())
        throw Error(subject.id + ": no labels (the preset " + presetFile.string() +
                    " names a label map, " + spec.labels.filename().string() +
                    ", of another head; give each subject's in the manifest's labels column)");
    if (!subject.labels.empty()) scene::replaceLabels(spec, subject.labels);
    if (!subject.labelTable.empty()) spec.labelTable = subject.labelTable;
    if (!subject.overlay.empty()) {
        // The preset's first overlay's look over the subject's file, as --overlay lays the
        // --overlay-* flags (renderCommand gives them).
        if (spec.overlays.empty()) spec.overlays.emplace_back();
        spec.overlays.resize(1);
        spec.overlays.front().file = subject.overlay;
    }
    if (run.size) spec.render.size = *run.size;
    return spec;
}

/// The shortest text that reads back as `value` (a float read as a double, then a float).
template <class Number>
std::string exactText(Number value)
{
    char text[32];
    const auto result = std::to_chars(text, text + sizeof text, value);
    return std::string(text, result.ptr);
}

/// The --overlay-* flags that give an overlay the look `overlay` has.
std::vector<std::string> overlayFlags(const scene::OverlaySpec& overlay)
{
    std::vector<std::string> flags{
        "--overlay-colours",     overlay.colours,     "--overlay-negative-colours",
        overlay.negativeColours, "--overlay-opacity", exactText(overlay.opacity),
        "--overlay-style",       nameOf(overlay.mode)};
    if (overlay.low || overlay.high)
        flags.insert(flags.end(),
                     {"--overlay-threshold",
                      (overlay.low ? exactText(*overlay.low) : std::string()) +
                          (overlay.high ? "," + exactText(*overlay.high) : std::string())});
    if (overlay.frame)
        flags.insert(flags.end(), {"--overlay-frame", std::to_string(*overlay.frame)});
    if (!overlay.clipped) flags.push_back("--overlay-unclipped");
    return flags;
}

/// `volclip render` of the same picture: for the sidecar, so that a picture can be made again.
std::vector<std::string> renderCommand(const Subject& subject, const fs::path& presetFile,
                                       const scene::SceneSpec& spec, const View& view)
{
    std::vector<std::string> command{"volclip",           "render",   "--preset",
                                     presetFile.string(), "--volume", subject.volume.string()};
    if (!subject.labels.empty())
        command.insert(command.end(), {"--labels", subject.labels.string()});
    if (!subject.labelTable.empty())
        command.insert(command.end(), {"--label-table", subject.labelTable.string()});
    if (!subject.overlay.empty()) {
        command.insert(command.end(), {"--overlay", subject.overlay.string()});
        const std::vector<std::string> flags = overlayFlags(spec.overlays.front());
        command.insert(command.end(), flags.begin(), flags.end());
    }
    command.insert(command.end(), {"--size", std::to_string(spec.render.size.x) + "x" +
                                                 std::to_string(spec.render.size.y)});
    if (view.side || view.turnDeg != 0.0)
        command.insert(command.end(), {"--azimuth", exactText(spec.camera.azimuthDeg),
                                       "--elevation", exactText(spec.camera.elevationDeg)});
    command.insert(command.end(), {"--output", view.name + ".png"});
    return command;
}

/// A SpecError of a subject's build: every part of the spec but its files is the preset's.
std::string subjectError(const scene::SpecError& e, const fs::path& presetFile)
{
    return presetFile.string() + ": " + e.field() + ": " + e.problem() +
           (e.needed().empty() ? "" : " (" + e.needed() + ")");
}

/// Render every view of a subject into DIR/<subject>/, each picture with its sidecar; the
/// record says how it went. Throws scene::Cancelled when interrupted between two views (the
/// subject then has no record, and a later run renders it again).
SubjectRecord renderSubject(const Batch& run, const Subject& subject, const std::string& hash)
{
    SubjectRecord record;
    record.subject = subject.id;
    record.inputsHash = hash;
    record.renderedAt = batch::utcNow();
    const fs::path presetFile = subject.preset.empty() ? run.presetFile : subject.preset;
    const fs::path folder = run.output / subject.id;
    try {
        if (!subject.problem.empty()) throw Error(subject.problem);
        const scene::SceneSpec spec = subjectSpec(run, subject, presetFile);
        const auto prepareStart = Clock::now();
        scene::SceneBuilder builder;
        const scene::Scene first = builder.build(batch::viewSpec(spec, run.views.front()));
        record.warnings = first.warnings;
        render::RayCaster rayCaster(*first.volume);
        for (const std::string& warning : rayCaster.warnings()) record.warnings.push_back(warning);
        scene::uploadScene(rayCaster, first);
        record.prepareS = secondsSince(prepareStart);
        fs::create_directories(folder);
        const auto renderStart = Clock::now();
        for (const View& view : run.views) {
            if (interruptSignal() != 0) throw scene::Cancelled();
            const scene::SceneSpec shown = batch::viewSpec(spec, view);
            // Only the camera differs from the first view's: nothing is rebuilt or uploaded.
            const scene::Scene scene = &view == &run.views.front() ? first : builder.build(shown);
            const auto viewStart = Clock::now();
            io::Image image = rayCaster.render(scene.camera, scene.settings);
            // As `volclip render` draws it: the colour bar when the spec asks for one.
            const ViewAnnotations annotations =
                sceneAnnotations(scene, scene.camera, AnnotateMode::Off);
            if (!annotations.colourBars.empty()) annotateImage(image, annotations);
            io::writePng(image, folder / (view.name + ".png"));
            writeJsonFile(
                folder / (view.name + ".json"),
                {{"subject", subject.id},
                 {"view", view.name},
                 {"picture", view.name + ".png"},
                 {"volume", subject.volume.string()},
                 {"labels", scene.spec.labels.string()},
                 {"overlay", subject.overlay.string()},
                 {"preset", presetFile.string()},
                 {"camera",
                  {{"azimuth", scene.camera.azimuthDeg},
                   {"elevation", scene.camera.elevationDeg},
                   {"zoom", scene.camera.zoom},
                   {"target",
                    {scene.camera.target.x, scene.camera.target.y, scene.camera.target.z}}}},
                 {"size", {scene.settings.size.x, scene.settings.size.y}},
                 {"inputs_hash", hash},
                 {"rendered_at", batch::utcNow()},
                 {"render_s", secondsSince(viewStart)},
                 {"command", renderCommand(subject, presetFile, shown, view)}});
            record.views.push_back(view.name);
        }
        record.renderS = secondsSince(renderStart);
        if (first.labelMap)
            record.volumesMl = batch::structureVolumes(
                run.structures, *first.labelMap, first.labelTable ? &*first.labelTable : nullptr);
        record.ok = true;
    } catch (const scene::SpecError& e) {
        record.error = subjectError(e, presetFile);
    } catch (const Error& e) {
        record.error = e.what();
    } catch (const std::bad_alloc&) {
        record.error = subject.volume.string() + ": out of memory while rendering it";
        record.transient = true;
    } catch (const std::exception& e) {
        // Not the input's fault (the GPU's memory, a file system): this subject fails, the
        // cohort goes on, and a later run tries it again.
        record.error = std::string("internal error: ") + e.what();
        record.transient = true;
    }
    record.error = oneLine(record.error);
    if (!record.ok) record.views.clear();
    return record;
}

/// The hash of every file the subject's pictures are made from (the subject's spec's), the
/// preset, the views and the size; for a spec that cannot be made, of the subject's files.
std::string subjectHash(const Batch& run, const Subject& subject, const fs::path& presetFile)
{
    try {
        if (subject.problem.empty())
            return batch::inputsHash(subjectSpec(run, subject, presetFile), presetFile,
                                     run.options);
    } catch (const Error&) {
        // Hashed as the subject's own files below; rendering it reports the problem.
    }
    scene::SceneSpec files;
    files.volume = subject.volume;
    files.labels = subject.labels;
    files.labelTable = subject.labelTable;
    if (!subject.overlay.empty()) {
        files.overlays.emplace_back();
        files.overlays.back().file = subject.overlay;
    }
    return batch::inputsHash(files, presetFile, run.options + ";problem=" + subject.problem);
}

/// Whether a record of an earlier run stands for this one: the same inputs, and its pictures
/// are there (a failure stands as it is: the same inputs fail the same way).
bool upToDate(const std::optional<SubjectRecord>& record, const std::string& hash,
              const fs::path& folder)
{
    if (!record || record->inputsHash != hash) return false;
    if (!record->ok) return !record->transient;
    std::error_code error;
    for (const std::string& view : record->views)
        if (!fs::is_regular_file(folder / (view + ".png"), error)) return false;
    return true;
}

std::string viewsText(const std::vector<View>& views)
{
    std::string text;
    for (const View& view : views) text += (text.empty() ? "" : ",") + view.name;
    return text;
}

std::string indexPath(const fs::path& output)
{
    return (output / "index.html").string();
}

} // namespace

CommandRunner addBatchCommand(CLI::App& root)
{
    struct Options {
        std::string manifest;
        std::string bids;
        std::string preset;
        std::string output;
        std::string views = "preset";
        int turntable = 0;
        std::string size;
        std::string shard;
        std::string subjects;
        std::string report;
        bool force = false;
        bool dryRun = false;
        bool quiet = false;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand(
        "batch", "Render a cohort of subjects with one preset, and an HTML report of them");
    command->add_option("manifest", options->manifest,
                        "CSV with a header: subject,volume[,labels][,overlay][,preset]"
                        "[,label_table]");
    command->add_option("--bids", options->bids,
                        "a BIDS derivatives folder instead of a manifest: each sub-* folder's "
                        "T1w and its segmentation (*_dseg.nii.gz or FreeSurfer's aparc+aseg.mgz)");
    command->add_option("--preset", options->preset,
                        "the preset every subject is rendered with (a file or a shipped name)");
    command->add_option("--output", options->output,
                        "the output folder: DIR/<subject>/<view>.png, sidecars, DIR/index.html");
    command->add_option("--views", options->views,
                        "comma-separated: preset (the preset's camera, default), anterior, "
                        "posterior, left, right, superior, inferior");
    command->add_option("--turntable", options->turntable,
                        "also N pictures turning about the volume, turntable-000.png ...");
    command->add_option("--size", options->size, "picture size WxH (default: the preset's)");
    command->add_option("--shard", options->shard,
                        "K/N: every N-th subject starting at the K-th (from 0), for job arrays; "
                        "join the shards with --report");
    command->add_option("--subjects", options->subjects,
                        "comma-separated subject IDs: only these (no report is written)");
    command->add_option("--report", options->report,
                        "only write DIR/index.html from the results in DIR (of every shard)");
    command->add_flag("--force", options->force, "render every subject again, up to date or not");
    command->add_flag("--dry-run", options->dryRun,
                      "list what would be rendered and what is up to date; render nothing");
    command->add_flag("--quiet", options->quiet, "no progress bar");

    return [options, command] {
        if (!options->report.empty()) {
            for (const char* flag :
                 {"manifest", "--bids", "--preset", "--output", "--views", "--turntable", "--size",
                  "--shard", "--subjects", "--force", "--dry-run"})
                if (command->count(flag) > 0)
                    throw Error(std::string("--report: only joins results; ") + flag +
                                " belongs to a run");
            const int rows = batch::writeCohortReport(options->report);
            std::cout << indexPath(options->report) << '\n';
            int failed = 0;
            for (const auto& entry : fs::directory_iterator(options->report)) {
                if (!entry.is_directory()) continue;
                const auto record =
                    batch::readRecord(options->report, entry.path().filename().string());
                if (record && !record->ok) ++failed;
            }
            if (!options->quiet)
                std::fprintf(stderr, "volclip batch: report of %d subjects, %d failed\n", rows,
                             failed);
            return failed > 0 ? 4 : 0;
        }
        if (options->manifest.empty() == options->bids.empty())
            throw Error("batch: give a manifest (CSV) or --bids DIR");
        if (options->preset.empty()) throw Error("batch: --preset is required");
        if (options->output.empty()) throw Error("batch: --output is required");

        Batch run;
        run.presetFile = scene::findPreset(options->preset, "--preset");
        run.preset = scene::loadPreset(run.presetFile);
        run.views = batch::parseViews(options->views, options->turntable, "--views");
        run.structures = batch::structuresOf(run.preset);
        if (!options->size.empty()) run.size = scene::parseSize(options->size, "--size");
        run.output = options->output;
        std::error_code error;
        if (fs::exists(run.output, error) && !fs::is_directory(run.output, error))
            throw Error("--output " + options->output + ": a file, not a folder");
        run.options = "views=" + viewsText(run.views) + ";size=" + options->size;

        std::vector<Subject> subjects = options->bids.empty()
                                            ? batch::readManifest(options->manifest)
                                            : batch::findBidsSubjects(options->bids);
        const bool partial = !options->shard.empty() || !options->subjects.empty();
        if (!options->shard.empty())
            subjects = batch::shardOf(subjects, batch::parseShard(options->shard, "--shard"));
        if (!options->subjects.empty()) {
            std::set<std::string> wanted;
            for (const std::string& id : splitAt(options->subjects, ',')) wanted.insert(trim(id));
            std::vector<Subject> taken;
            for (const Subject& subject : subjects)
                if (wanted.erase(subject.id)) taken.push_back(subject);
            if (!wanted.empty())
                throw Error("--subjects: no subject " + *wanted.begin() + " in " +
                            (options->bids.empty() ? options->manifest : options->bids));
            subjects = taken;
        }

        // What is up to date, before anything is written.
        std::vector<std::string> hashes;
        std::vector<bool> current;
        int toRender = 0;
        for (const Subject& subject : subjects) {
            const fs::path preset = subject.preset.empty() ? run.presetFile : subject.preset;
            hashes.push_back(subjectHash(run, subject, preset));
            current.push_back(!options->force && upToDate(batch::readRecord(run.output, subject.id),
                                                          hashes.back(), run.output / subject.id));
            toRender += current.back() ? 0 : 1;
        }
        if (options->dryRun) {
            for (std::size_t i = 0; i < subjects.size(); ++i)
                std::cout << (current[i] ? "up to date  " : "would render  ") << subjects[i].id
                          << '\n';
            std::fprintf(stderr, "volclip batch: %d of %zu subjects would be rendered\n", toRender,
                         subjects.size());
            return 0;
        }

        batch::writeBatchInfo(run.output, {run.presetFile.stem().string(),
                                           [&] {
                                               std::vector<std::string> names;
                                               for (const View& v : run.views)
                                                   names.push_back(v.name);
                                               return names;
                                           }(),
                                           run.structures});
        std::unique_ptr<gl::Context> context;
        ProgressBar bar(stderr, "batch", options->quiet);
        InterruptGuard guard;
        const auto start = Clock::now();
        int done = 0;
        int rendered = 0;
        std::vector<std::string> failures;
        for (std::size_t i = 0; i < subjects.size(); ++i) {
            const Subject& subject = subjects[i];
            if (interruptSignal() != 0) break;
            if (current[i]) {
                const auto record = batch::readRecord(run.output, subject.id);
                if (record && !record->ok) failures.push_back(subject.id + ": " + record->error);
                continue;
            }
            char text[256];
            std::snprintf(text, sizeof text, "%d/%d subjects  %s  %zu failed  %.0f s left", done,
                          toRender, subject.id.c_str(), failures.size(),
                          std::ceil(secondsLeft(done, toRender, secondsSince(start))));
            bar.show(done, toRender, text);
            if (!context) context = gl::createHeadlessContext();
            SubjectRecord record;
            try {
                record = renderSubject(run, subject, hashes[i]);
            } catch (const scene::Cancelled&) {
                break;
            }
            batch::writeRecord(run.output, record);
            ++done;
            if (record.ok) {
                ++rendered;
            } else {
                failures.push_back(subject.id + ": " + record.error);
            }
        }
        bar.end();
        if (interruptSignal() != 0) {
            std::fprintf(stderr,
                         "volclip batch: interrupted after %d of %d subjects; the same command "
                         "goes on from there\n",
                         done, toRender);
            return 128 + interruptSignal();
        }
        if (!partial) {
            batch::writeCohortReport(run.output);
            std::cout << indexPath(run.output) << '\n';
        }
        const int upToDateCount = int(subjects.size()) - toRender;
        std::fprintf(stderr,
                     "volclip batch: %zu subjects: %d rendered, %d up to date, %zu failed\n",
                     subjects.size(), rendered, upToDateCount, failures.size());
        for (const std::string& failure : failures) std::fprintf(stderr, "  %s\n", failure.c_str());
        if (partial && !options->quiet)
            std::fprintf(stderr,
                         "volclip batch: when every part is done, join them: volclip batch "
                         "--report %s\n",
                         run.output.string().c_str());
        return failures.empty() ? 0 : 4;
    };
}

} // namespace volclip::app
