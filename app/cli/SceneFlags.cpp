#include "SceneFlags.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/io/LabelTable.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace volclip::app {

namespace {

CLI::Validator numberCheck(const char* requirement, bool (*accepts)(double))
{
    return CLI::Validator(
        [requirement, accepts](std::string& text) -> std::string {
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value)) return "'" + text + "' is not a number";
            if (!accepts(value))
                return std::string("must be ") + requirement + " (got " + text + ")";
            return {};
        },
        requirement == std::string("positive") ? "POSITIVE" : "NONNEGATIVE");
}

} // namespace

CLI::Validator positiveNumber()
{
    return numberCheck("positive", [](double v) { return v > 0.0 && std::isfinite(v); });
}

CLI::Validator nonNegativeNumber()
{
    return numberCheck("0 or more", [](double v) { return v >= 0.0 && std::isfinite(v); });
}

namespace {

using scene::parseNamed;

/// "37,38=mr-brain" -> ("37,38", "mr-brain"); throws Error naming `flag`.
std::pair<std::string, std::string> splitAssignment(const std::string& text,
                                                    const std::string& flag, const char* valueName,
                                                    const char* example)
{
    const auto equals = text.find('=');
    if (equals == std::string::npos || equals == 0 || equals + 1 == text.size())
        throw Error(flag + " " + text + ": expected IDS=" + valueName +
                    ", for example 37,38=" + example);
    return {text.substr(0, equals), text.substr(equals + 1)};
}

/// A flag of the CLI whose text value is parsed into the spec when the flag is given.
template <class Parse>
CLI::Option* addParsed(CLI::App& command, const std::string& name, Parse parse,
                       const std::string& help)
{
    return command.add_option_function<std::string>(name, parse, help);
}

template <class Enum>
CLI::Option* addNamed(CLI::App& command, const std::string& name, Enum& target,
                      const std::string& help)
{
    return command
        .add_option_function<std::string>(
            name,
            [&target, name](const std::string& text) { target = parseNamed<Enum>(text, name); },
            help)
        ->check(CLI::IsMember(namesOf<Enum>()));
}

void addClipFlags(CLI::App& command, SceneFlags& flags)
{
    scene::ClipSpec& clip = flags.spec.clip;
    command.add_option_function<std::string>(
        "--labels", [&flags](const std::string& path) { flags.spec.labels = path; },
        "label map, or a 3D Slicer .seg.nrrd (for --clip-labels and --tags)");
    command.add_option_function<std::vector<std::string>>(
        "--add-labels",
        [&flags](const std::vector<std::string>& paths) {
            flags.spec.moreLabels.assign(paths.begin(), paths.end());
        },
        "a further label map merged into --labels' (repeatable): later maps over earlier ones, "
        "ids an earlier map has renumbered (a warning says to what)");
    command.add_option("--clip-labels", flags.clipLabels,
                       "clip object from these labels, e.g. 37,38 or 41-44, or names of the label "
                       "table, e.g. Left-Hippocampus");
    command.add_option("--clip-mesh", flags.clipMeshes,
                       "clip object from a closed mesh in world mm (.stl .obj .ply .off .gii, "
                       "FreeSurfer surface)");
    command.add_option("--clip-shape", flags.clipShapes,
                       "sphere:CX,CY,CZ,R | box:X0,Y0,Z0,X1,Y1,Z1 | cylinder:CX,CY,CZ,R,AXIS");
    command
        .add_option("--clip-op", flags.clipOperations,
                    "union|intersection|difference: how each further clip object joins the "
                    "region (CSG; default union)")
        ->check(CLI::IsMember(namesOf<render::ClipOperation>()));
    command
        .add_option_function<std::string>(
            "--clip-technique",
            [&clip](const std::string& name) {
                clip.technique = parseNamed<render::ClipTechnique>(name, "--clip-technique");
                for (scene::ClipObjectSpec& object : clip.objects) object.technique.reset();
            },
            nameList<render::ClipTechnique>("|") + " (for every clip object, a preset's too)")
        ->check(CLI::IsMember(namesOf<render::ClipTechnique>()));
    addNamed(command, "--clip-mode", clip.mode, "probe keeps the inside, cut removes it");
    addParsed(
        command, "--clip-translate",
        [&clip](const std::string& text) {
            clip.translateMm = scene::parseVector(text, "--clip-translate");
        },
        "move the clip object, mm X,Y,Z");
    addParsed(
        command, "--clip-rotate",
        [&clip](const std::string& text) {
            clip.rotateDeg = scene::parseVector(text, "--clip-rotate");
        },
        "turn the clip object, degrees AX,AY,AZ");
    command.add_option_function<std::vector<std::string>>(
        "--clip-plane",
        [&clip](const std::vector<std::string>& texts) {
            clip.planes.clear();
            for (const std::string& text : texts)
                clip.planes.push_back(scene::parseClipPlane(text, "--clip-plane"));
        },
        "X,Y,Z,NX,NY,NZ: a clip plane through the point (mm) keeping the side the normal points to "
        "(repeatable, on top of the clip objects)");
    command.add_option("--clip-scale", clip.scale, "scale the clip object about its centre")
        ->check(positiveNumber());
    command
        .add_option("--clip-resolution", clip.resolution,
                    "voxel techniques: voxels along the clip volume's longest side")
        ->check(CLI::Range(4, 1024));
    command
        .add_option(
            "--clip-decimate", clip.decimate,
            "fraction of a label surface's triangles kept for clipping (default: automatic)")
        ->check(CLI::Range(0.001, 1.0));
    command
        .add_option_function<std::string>(
            "--clip-shading",
            [&clip](const std::string& text) { clip.surfaceShading = text == "on"; },
            "light the cut face with the clip surface's normal (on, default) or the volume "
            "gradient (off)")
        ->check(CLI::IsMember({"on", "off"}));
    command
        .add_option_function<std::string>(
            "--clip-overlay",
            [&clip](const std::string& text) {
                // "on": translucent, as the viewer's checkbox says.
                clip.overlay = text == "on"
                                   ? scene::OverlayStyle::Translucent
                                   : parseNamed<scene::OverlayStyle>(text, "--clip-overlay");
            },
            "draw the clip mesh: translucent (or on), wireframe, or off (default)")
        ->check(CLI::IsMember({"on", "off", "translucent", "wireframe"}));
    command
        .add_option("--clip-overlay-opacity", clip.overlayOpacity,
                    "opacity of the clip overlay (default 0.3)")
        ->check(CLI::Range(0.01, 1.0));
    command
        .add_option("--clip-peel-layers", clip.peelLayers,
                    "depth-peel: most layers per pixel (default 16)")
        ->check(CLI::Range(2, 64));
}

void addTagFlags(CLI::App& command, SceneFlags& flags)
{
    scene::TagSpec& tags = flags.spec.tags;
    command
        .add_option_function<std::string>(
            "--tags", [&tags](const std::string& text) { tags.enabled = text == "on"; },
            "per-label transfer functions: each label of --labels tinted by its label table colour "
            "(on|off, default off)")
        ->check(CLI::IsMember({"on", "off"}));
    addParsed(
        command, "--tag-labels",
        [&flags](const std::string& text) {
            // Names wait for the label map's table (finish()).
            if (text.find_first_not_of("0123456789,- \t") == std::string::npos)
                flags.spec.tags.labels = segmentation::parseLabelIds(text, "--tag-labels");
            else
                flags.tagLabelNames = text;
            flags.tagLabelsGiven = true;
        },
        "labels to tag, e.g. 37,38,41-44, or names of the label table (default: every label in "
        "the map)");
    addNamed(command, "--untagged", tags.untagged,
             "voxels of no tag: shown with the base transfer function, or hidden");
    addNamed(command, "--tag-boundaries", tags.boundaries,
             "smooth (trilinear vote of the 8 neighbours, default) or nearest");
    addParsed(
        command, "--tag-unclipped",
        [&flags](const std::string& text) {
            flags.spec.tags.unclipped = segmentation::parseLabelIds(text, "--tag-unclipped");
            flags.tagUnclippedGiven = true;
        },
        "tagged labels the clip objects leave alone, e.g. 37,38");
    command.add_option("--tag-opacity", tags.opacity, "opacity scale of the tags (default 1)")
        ->check(CLI::Range(0.0, 10.0));
    command.add_option("--tag-tf", flags.tagTfs,
                       "a transfer function preset for some tags, IDS=NAME, e.g. 37,38=mr-brain "
                       "(repeatable; default: the base one tinted by the label colour)");
    command.add_option("--tag-colour", flags.tagColours,
                       "a colour for some tags, IDS=R,G,B or IDS=#rrggbb (repeatable)");
    command.add_option_function<std::string>(
        "--label-table", [&flags](const std::string& path) { flags.spec.labelTable = path; },
        "label names and colours (default: the table beside --labels)");
}

void addFadeFlags(CLI::App& command, SceneFlags& flags)
{
    scene::FadeSpec& fade = flags.spec.fade;
    addParsed(
        command, "--fade-labels",
        [&fade](const std::string& text) {
            fade.labels = segmentation::parseLabelIds(text, "--fade-labels");
        },
        "focus + context: labels of --labels that keep their opacity while the rest fades with "
        "distance from them, e.g. 37,38");
    command
        .add_option("--fade-width", fade.widthMm,
                    "distance (mm) over which the opacity falls to the context (default 15)")
        ->check(CLI::Range(0.1, 500.0));
    command
        .add_option("--fade-context", fade.context,
                    "opacity weight of the context far from the focus (default 0.15)")
        ->check(CLI::Range(0.0, 1.0));
    command
        .add_option("--fade-resolution", fade.resolution,
                    "voxels along the fade field's longest side (default 128)")
        ->check(CLI::Range(4, 1024));
}

} // namespace

void addSceneFlags(CLI::App& command, SceneFlags& flags)
{
    scene::SceneSpec& spec = flags.spec;
    command.add_option_function<std::string>(
        "--preset",
        [&flags](const std::string& value) {
            const std::filesystem::path file = scene::findPreset(value, "--preset");
            scene::applyPreset(file, flags.spec);
            flags.presetPath = file.string();
        },
        "a saved scene (JSON, docs/presets.md) or the name of a shipped one; flags given besides "
        "it override its values");
    command.add_option_function<std::string>(
        "--volume", [&spec](const std::string& path) { spec.volume = path; },
        "MR volume (NIfTI, NRRD, MetaImage, DICOM file or folder); default: the demo volume");
    command
        .add_option("--frame", spec.frame,
                    "of a 4D volume (time series, diffusion), the frame to show, from 0 (default "
                    "0, with a warning)")
        ->check(nonNegativeNumber());
    command.add_option("--series", spec.series,
                       "of a DICOM folder with several series, the one to show: N (from 1, as "
                       "`volclip info FOLDER` lists them) or its SeriesInstanceUID");
    command
        .add_option_function<std::string>(
            "--tf",
            [&spec](const std::string& name) {
                spec.tf.preset = parseNamed<render::TfPreset>(name, "--tf");
                spec.tf.points.reset(); // over a preset's control points too
            },
            "transfer function preset")
        ->check(CLI::IsMember(namesOf<render::TfPreset>()));
    command.add_option("--window", spec.tf.window, "intensity window width, scanner units")
        ->check(positiveNumber());
    command.add_option("--level", spec.tf.level, "intensity window centre, scanner units");
    addParsed(
        command, "--size",
        [&spec](const std::string& text) { spec.render.size = scene::parseSize(text, "--size"); },
        "image size WxH (default 512x512)");
    command.add_option("--azimuth", spec.camera.azimuthDeg, "camera azimuth, degrees");
    command.add_option("--elevation", spec.camera.elevationDeg, "camera elevation, degrees")
        ->check(CLI::Range(-90.0, 90.0));
    command.add_option("--zoom", spec.camera.zoom, "camera zoom factor")->check(positiveNumber());
    command.add_option("--step", spec.render.stepVoxels, "sample distance in voxels (default 0.5)")
        ->check(CLI::Range(0.01, 8.0));
    command
        .add_option_function<std::string>(
            "--shading", [&spec](const std::string& text) { spec.render.shading = text == "on"; },
            "gradient shading on|off")
        ->check(CLI::IsMember({"on", "off"}));
    addParsed(
        command, "--background",
        [&spec](const std::string& text) {
            spec.render.background = scene::parseColour(text, "--background");
        },
        "background colour R,G,B in 0..1 or #rrggbb (default black)");
    addParsed(
        command, "--camera-target",
        [&spec](const std::string& text) {
            spec.camera.targetMm = scene::parseVector(text, "--camera-target");
        },
        "the point the camera orbits and looks at, X,Y,Z world mm (default: the volume's centre)");
    addParsed(
        command, "--view-up",
        [&spec](const std::string& text) {
            spec.camera.viewUp = scene::parseVector(text, "--view-up");
        },
        "world direction shown up, X,Y,Z (default 0,0,1: superior)");
    addClipFlags(command, flags);
    addTagFlags(command, flags);
    addFadeFlags(command, flags);
}

namespace {

/// --clip-labels and --tag-labels: IDs and ranges ("37,38,41-44"), or names of the label map's
/// table ("Left-Hippocampus,Right-Hippocampus", FreeSurfer's names having dashes in them).
/// An item of a label list that is an ID or a range: digits, or digits, one dash, digits
/// (blanks around them allowed).
bool isNumericLabelItem(const std::string& item)
{
    const std::size_t begin = item.find_first_not_of(" \t");
    if (begin == std::string::npos) return false;
    const std::size_t end = item.find_last_not_of(" \t") + 1;
    const std::string core = item.substr(begin, end - begin);
    const auto digits = [](const std::string& part) {
        return !part.empty() && part.find_first_not_of("0123456789") == std::string::npos;
    };
    const std::size_t dash = core.find('-');
    if (dash == std::string::npos) return digits(core);
    const auto trimmed = [](const std::string& part) {
        const std::size_t b = part.find_first_not_of(" \t");
        return b == std::string::npos ? std::string()
                                      : part.substr(b, part.find_last_not_of(" \t") + 1 - b);
    };
    return digits(trimmed(core.substr(0, dash))) && digits(trimmed(core.substr(dash + 1)));
}

/// "41-44,Left-Hippocampus": each comma-separated item an ID or a range when it is numeric,
/// else a name of the label table.
std::vector<std::uint16_t> labelIdsOf(const std::string& text, const scene::SceneSpec& spec,
                                      const std::string& flag)
{
    const bool numeric = text.find_first_not_of("0123456789,- \t") == std::string::npos;
    if (numeric || spec.labels.empty()) return segmentation::parseLabelIds(text, flag);
    std::vector<std::uint16_t> ids;
    std::string names;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        const std::string item =
            text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
        if (isNumericLabelItem(item)) {
            for (std::uint16_t id : segmentation::parseLabelIds(item, flag)) ids.push_back(id);
        } else {
            if (item.find_first_not_of(" \t") == std::string::npos)
                throw Error(flag + " " + text + ": empty name");
            names += (names.empty() ? "" : ",") + item;
        }
        if (comma == std::string::npos) break;
        start = comma + 1;
    }
    if (!names.empty()) {
        const std::optional<io::LabelTable> table = spec.labelTable.empty()
                                                        ? io::findLabelTableBeside(spec.labels)
                                                        : io::readLabelTable(spec.labelTable);
        if (!table)
            throw Error(flag + " " + text +
                        ": names need a label table, and there is none "
                        "beside " +
                        spec.labels.filename().string() + "; give one with --label-table");
        for (std::uint16_t id : segmentation::labelIdsByName(names, *table, flag))
            ids.push_back(id);
    }
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    return ids;
}

} // namespace

scene::SceneSpec SceneFlags::finish(Checks checks) const
{
    scene::SceneSpec out = spec;
    // Clip objects of the flags replace the preset's: labels, then meshes, then shapes.
    std::vector<scene::ClipObjectSpec> objects;
    if (!clipLabels.empty())
        objects.push_back(
            scene::ClipObjectSpec::ofLabels(labelIdsOf(clipLabels, out, "--clip-labels")));
    for (const std::string& path : clipMeshes)
        objects.push_back(scene::ClipObjectSpec::ofMesh(path));
    for (const std::string& text : clipShapes)
        objects.push_back(
            scene::ClipObjectSpec::ofShape(segmentation::Shape::parse(text, "--clip-shape")));
    if (objects.empty()) {
        // With no clip object at all, --clip-op has nothing to join and is ignored.
        if (!clipOperations.empty() && !out.clip.objects.empty())
            throw Error(
                "--clip-op needs --clip-labels, --clip-mesh or --clip-shape (a preset's clip "
                "objects carry their own operations)");
    } else {
        if (!clipOperations.empty() && clipOperations.size() + 1 != objects.size())
            throw Error("--clip-op: give one operation for each clip object after the first (" +
                        std::to_string(objects.size() - 1) + ")");
        for (std::size_t i = 0; i < clipOperations.size(); ++i)
            objects[i + 1].operation =
                parseNamed<render::ClipOperation>(clipOperations[i], "--clip-op");
        out.clip.objects = objects;
    }
    if (int(out.clip.objects.size()) > render::kMaxClipObjects)
        throw Error("at most " + std::to_string(render::kMaxClipObjects) + " clip objects");
    const bool labelObjects =
        std::any_of(out.clip.objects.begin(), out.clip.objects.end(),
                    [](const auto& o) { return o.source == scene::ClipSource::Labels; });
    if (labelObjects && out.labels.empty()) throw Error("--clip-labels needs --labels FILE");
    if (!out.moreLabels.empty() && out.labels.empty())
        throw Error("--add-labels needs --labels FILE (the first label map, on whose grid the "
                    "others are merged)");

    if (!tagLabelNames.empty()) out.tags.labels = labelIdsOf(tagLabelNames, out, "--tag-labels");
    // Styles of the flags after the preset's: every --tag-tf, then every --tag-colour.
    for (const std::string& text : tagTfs) {
        const auto [which, name] = splitAssignment(text, "--tag-tf", "NAME", "mr-brain");
        scene::TagStyleSpec style;
        style.labels = segmentation::parseLabelIds(which, "--tag-tf");
        const auto preset = valueNamed<render::TfPreset>(name);
        if (!preset)
            throw Error("--tag-tf " + text + ": unknown transfer function " + name +
                        " (known: " + nameList<render::TfPreset>() + ")");
        style.tf.emplace();
        style.tf->preset = *preset;
        out.tags.styles.push_back(style);
    }
    for (const std::string& text : tagColours) {
        const auto [which, colour] = splitAssignment(text, "--tag-colour", "COLOUR", "#ffcc00");
        scene::TagStyleSpec style;
        style.labels = segmentation::parseLabelIds(which, "--tag-colour");
        style.colour = scene::parseColour(colour, "--tag-colour " + which + "=");
        out.tags.styles.push_back(style);
    }
    if (checks == Checks::AllButTags) {
        // bench builds its tag rows itself.
    } else if (!out.tags.enabled) {
        for (const auto& [given, flag] : {std::pair{tagLabelsGiven, "--tag-labels"},
                                          std::pair{tagUnclippedGiven, "--tag-unclipped"},
                                          std::pair{!tagTfs.empty(), "--tag-tf"},
                                          std::pair{!tagColours.empty(), "--tag-colour"}})
            if (given) throw Error(std::string(flag) + " needs --tags on");
    } else if (out.labels.empty()) {
        throw Error("--tags on needs --labels FILE");
    }

    if (out.fade.labels.empty()) {
        const scene::FadeSpec defaults;
        if (out.fade.widthMm != defaults.widthMm || out.fade.context != defaults.context ||
            out.fade.resolution != defaults.resolution)
            throw Error("--fade-width, --fade-context and --fade-resolution need --fade-labels");
    } else if (out.labels.empty()) {
        throw Error("--fade-labels needs --labels FILE");
    }
    if (out.tf.points && (out.tf.window || out.tf.level))
        throw Error("--window/--level: the preset's transfer function has control points in "
                    "scanner units; give --tf NAME too to lay a preset over a window");
    return out;
}

std::string flagForField(const std::string& field)
{
    static const std::pair<const char*, const char*> kFlags[] = {
        {"labels", "--labels"},
        {"label_table", "--label-table"},
        {"more_labels", "--add-labels"},
        {"transfer_function.window", "--window/--level"},
        {"camera.view_up", "--view-up"},
        {"camera.target", "--camera-target"},
        {"clip.planes", "--clip-plane"},
        {"clip.objects", "--clip-labels/--clip-mesh/--clip-shape"},
        {"tags.labels", "--tag-labels"},
        {"tags.unclipped", "--tag-unclipped"},
        {"tags.styles", "--tag-tf/--tag-colour"},
        {"tags", "--tags"},
        {"fade.labels", "--fade-labels"},
    };
    for (const auto& [prefix, flag] : kFlags) {
        const std::string p = prefix;
        if (field.compare(0, p.size(), p) == 0 &&
            (field.size() == p.size() || field[p.size()] == '.' || field[p.size()] == '['))
            return flag;
    }
    return field;
}

Scene buildScene(const scene::SceneSpec& spec, const std::string& presetPath)
{
    Scene built;
    try {
        built = scene::build(spec);
    } catch (const scene::SpecError& e) {
        // A part no flag sets (measurements) came from the preset: its file and key.
        const std::string flag = flagForField(e.field());
        if (flag == e.field() && !presetPath.empty())
            throw Error(presetPath + ": " + e.field() + ": " + e.problem());
        throw Error(flag + ": " + e.problem());
    }
    for (const std::string& warning : built.warnings) {
        // The flag that picks another frame of a 4D volume.
        const bool frame = warning.ends_with("showing frame 0");
        warn(warning + (frame ? " (--frame N picks another)" : ""));
    }
    return built;
}

} // namespace volclip::app
