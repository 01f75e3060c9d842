#include "SceneFlags.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/core/Text.h"
#include "volclip/io/LabelTable.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
        "--labels", [&flags](const std::string& path) { scene::replaceLabels(flags.spec, path); },
        "label map, or a 3D Slicer .seg.nrrd (for --clip-labels and --tags); over a preset's, it "
        "replaces the preset's label table and further label maps too");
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
            // Names wait for the label map's table: the scene builder resolves them.
            const scene::LabelSelection selection =
                scene::parseLabelSelection(text, "--tag-labels");
            flags.spec.tags.labels = selection.ids;
            flags.spec.tags.labelNames = selection.names;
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
            const scene::LabelSelection selection =
                scene::parseLabelSelection(text, "--tag-unclipped");
            flags.spec.tags.unclipped = selection.ids;
            flags.spec.tags.unclippedNames = selection.names;
            flags.tagUnclippedGiven = true;
        },
        "tagged labels the clip objects leave alone, e.g. 37,38, or names of the label table");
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
            const scene::LabelSelection selection =
                scene::parseLabelSelection(text, "--fade-labels");
            fade.labels = selection.ids;
            fade.labelNames = selection.names;
        },
        "focus + context: labels of --labels that keep their opacity while the rest fades with "
        "distance from them, e.g. 37,38, or names of the label table");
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

void addOverlayFlags(CLI::App& command, SceneFlags& flags)
{
    command.add_option("--overlay", flags.overlayFiles,
                       "an image shown in colour on the volume, on its own grid: a statistical "
                       "map, a second modality (repeatable, up to " +
                           std::to_string(render::kMaxOverlays) +
                           "; NaN voxels have no value). The --overlay-* options below are "
                           "given once for every overlay, or once for each");
    command.add_option("--overlay-colours", flags.overlayColours,
                       nameList<render::ColourMapName>("|") +
                           " or a colour table file (.lut, .csv): the colours of values at and "
                           "above 0 (default hot)");
    command.add_option("--overlay-negative-colours", flags.overlayNegativeColours,
                       "the same for values below 0 (default blue-green)");
    command.add_option("--overlay-threshold", flags.overlayThresholds,
                       "LO[,HI] or ,HI: |value| below LO is transparent, above HI saturates "
                       "(default: half the largest |value|, and the largest)");
    command.add_option("--overlay-opacity", flags.overlayOpacities,
                       "opacity per voxel's length, 0..1 (default 0.5)");
    command.add_option("--overlay-frame", flags.overlayFrames,
                       "of a 4D overlay, the frame to show, from 0 (required there)");
    command
        .add_option("--overlay-style", flags.overlayStyles,
                    "blend (mixed into the volume sample by sample, default) or on-top (seen "
                    "through the anatomy)")
        ->check(CLI::IsMember(namesOf<render::OverlayMode>()));
    command.add_flag("--overlay-unclipped", flags.overlayUnclipped,
                     "clip objects leave the overlays whole");
    command
        .add_option_function<std::string>(
            "--colour-bar",
            [&flags](const std::string& text) { flags.spec.render.colourBar = text == "on"; },
            "a colour bar of the overlays' maps and thresholds on the picture (on|off, default "
            "off)")
        ->check(CLI::IsMember({"on", "off"}));
}

/// `text` as one number (NaN and infinities included: validate names their flag), or an Error.
double overlayNumber(const std::string& text, const std::string& flag, const char* expected)
{
    double value = 0.0;
    const std::string part = trim(text);
    const char* end = part.data() + part.size();
    const auto result = std::from_chars(part.data(), end, value);
    if (part.empty() || result.ec != std::errc{} || result.ptr != end)
        throw Error(flag + " " + text + ": expected " + expected);
    return value;
}

/// A per-overlay option's values for `count` overlays: none given, one for every overlay, or one
/// for each; otherwise an Error naming the flag.
std::vector<std::string> perOverlay(const std::vector<std::string>& given, std::size_t count,
                                    const std::string& flag)
{
    if (given.empty()) return {};
    if (count == 0) throw Error(flag + " needs --overlay");
    if (given.size() == 1) return std::vector<std::string>(count, given.front());
    if (given.size() == count) return given;
    throw Error(flag + ": given " + std::to_string(given.size()) + " times for " +
                std::to_string(count) + " overlay" + (count == 1 ? "" : "s") +
                ": give it once (for every overlay) or once for each overlay");
}

/// The overlay options laid over `overlays` (the --overlay ones, else a preset's).
void applyOverlayOptions(const SceneFlags& flags, std::vector<scene::OverlaySpec>& overlays)
{
    const std::size_t n = overlays.size();
    if (flags.overlayUnclipped && n == 0) throw Error("--overlay-unclipped needs --overlay");
    // Every option is checked for its count before any is applied: the first flag at fault.
    const auto colours = perOverlay(flags.overlayColours, n, "--overlay-colours");
    const auto negative = perOverlay(flags.overlayNegativeColours, n, "--overlay-negative-colours");
    const auto thresholds = perOverlay(flags.overlayThresholds, n, "--overlay-threshold");
    const auto opacities = perOverlay(flags.overlayOpacities, n, "--overlay-opacity");
    const auto frames = perOverlay(flags.overlayFrames, n, "--overlay-frame");
    const auto styles = perOverlay(flags.overlayStyles, n, "--overlay-style");
    for (std::size_t i = 0; i < n; ++i) {
        scene::OverlaySpec& overlay = overlays[i];
        if (!colours.empty()) overlay.colours = colours[i];
        if (!negative.empty()) overlay.negativeColours = negative[i];
        if (!thresholds.empty()) {
            const std::vector<std::string> parts = splitAt(thresholds[i], ',');
            const char* expected = "LOW, LOW,HIGH or ,HIGH, thresholds of |value|";
            if (parts.size() > 2)
                throw Error("--overlay-threshold " + thresholds[i] + ": expected " + expected);
            // ",HIGH": the low threshold at its default (half the largest |value|).
            if (parts.size() == 2 && trim(parts[0]).empty())
                overlay.low.reset();
            else
                overlay.low = float(overlayNumber(parts[0], "--overlay-threshold", expected));
            overlay.high.reset();
            if (parts.size() == 2)
                overlay.high = float(overlayNumber(parts[1], "--overlay-threshold", expected));
        }
        if (!opacities.empty())
            overlay.opacity =
                float(overlayNumber(opacities[i], "--overlay-opacity", "a number 0..1"));
        if (!frames.empty()) {
            int frame = 0;
            const std::string& text = frames[i];
            const auto result = std::from_chars(text.data(), text.data() + text.size(), frame);
            if (text.empty() || result.ec != std::errc{} || result.ptr != text.data() + text.size())
                throw Error("--overlay-frame " + text + ": expected a frame number, from 0");
            overlay.frame = frame;
        }
        if (!styles.empty())
            overlay.mode = parseNamed<render::OverlayMode>(styles[i], "--overlay-style");
        if (flags.overlayUnclipped) overlay.clipped = false;
    }
}

} // namespace

void addSceneFlags(CLI::App& command, SceneFlags& flags)
{
    scene::SceneSpec& spec = flags.spec;
    flags.command = &command;
    command.add_option_function<std::string>(
        "--preset",
        [&flags](const std::string& value) {
            const std::filesystem::path file = scene::findPreset(value, "--preset");
            scene::applyPreset(file, flags.spec);
            flags.presetPath = file.string();
            flags.presetTagStyles = flags.spec.tags.styles.size();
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
    addParsed(
        command, "--camera-frame",
        [&spec](const std::string& text) {
            const double margin = spec.camera.frame ? spec.camera.frame->margin : 1.2;
            spec.camera.frame.emplace();
            spec.camera.frame->margin = margin;
            if (text == "volume") return;
            const scene::LabelSelection selection =
                scene::parseLabelSelection(text, "--camera-frame");
            spec.camera.frame->labels = selection.ids;
            spec.camera.frame->labelNames = selection.names;
        },
        "frame the camera on labels (IDs or names of the label table, a name's alternatives "
        "separated by |) or on the volume: the target and zoom that make their bounding box fill "
        "the view, at the azimuth and elevation given");
    command
        .add_option_function<double>(
            "--camera-frame-margin",
            [&spec](double margin) {
                // After --preset and --camera-frame (CLI11 calls back in the order added).
                if (!spec.camera.frame)
                    throw Error("--camera-frame-margin needs --camera-frame (or a preset's "
                                "camera.frame)");
                spec.camera.frame->margin = margin;
            },
            "of --camera-frame or a preset's frame: the bounding box times this fills the view "
            "(default 1.2)")
        ->check(CLI::Range(0.1, 100.0));
    addClipFlags(command, flags);
    addTagFlags(command, flags);
    addFadeFlags(command, flags);
    addOverlayFlags(command, flags);
}

scene::SceneSpec SceneFlags::finish(Checks checks) const
{
    scene::SceneSpec out = spec;
    // Clip objects of the flags replace the preset's: labels, then meshes, then shapes.
    std::vector<scene::ClipObjectSpec> objects;
    if (!clipLabels.empty()) {
        // IDs, ranges and names of the label table ("41-44,Left-Hippocampus"): the scene builder
        // resolves the names once it has read the table.
        const scene::LabelSelection selection =
            scene::parseLabelSelection(clipLabels, "--clip-labels");
        objects.push_back(scene::ClipObjectSpec::ofLabels(selection.ids));
        objects.back().labelNames = selection.names;
    }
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
    }
    // Overlays of the flags replace the preset's; the options lie over whichever there are.
    if (!overlayFiles.empty()) {
        out.overlays.clear();
        for (const std::string& file : overlayFiles) {
            scene::OverlaySpec overlay;
            overlay.file = file;
            out.overlays.push_back(overlay);
        }
    }
    applyOverlayOptions(*this, out.overlays);
    // What the spec itself must be (its values, and fields that need others: --fade-width needs
    // --fade-labels), checked where every front end's specs are.
    try {
        // bench builds its tag rows itself, on a label map of its own.
        scene::SceneSpec checked = out;
        if (checks == Checks::AllButTags) checked.tags.enabled = false;
        scene::validate(checked, !out.labels.empty());
    } catch (const scene::SpecError& e) {
        throw flagError(e, this);
    }
    return out;
}

bool SceneFlags::gave(const std::string& flags) const
{
    if (!command) return false;
    for (const std::string& flag : splitAt(flags, '/')) {
        const CLI::Option* option = command->get_option_no_throw(flag);
        if (option && option->count() > 0) return true;
    }
    return false;
}

std::string flagForField(const std::string& field)
{
    // Most specific first; indices ("clip.objects[1]") are left out of the match.
    static const std::pair<const char*, const char*> kFlags[] = {
        {"clip.objects.labels", "--clip-labels"},
        {"clip.objects.mesh", "--clip-mesh"},
        {"clip.objects.shape", "--clip-shape"},
        {"labels", "--labels"},
        {"label_table", "--label-table"},
        {"more_labels", "--add-labels"},
        {"transfer_function.window", "--window"},
        {"transfer_function.level", "--level"},
        {"transfer_function.preset", "--tf"},
        {"render.step", "--step"},
        {"camera.azimuth", "--azimuth"},
        {"camera.elevation", "--elevation"},
        {"camera.zoom", "--zoom"},
        {"camera.view_up", "--view-up"},
        {"camera.target", "--camera-target"},
        {"camera.frame.margin", "--camera-frame-margin"},
        {"camera.frame", "--camera-frame"},
        {"clip.planes", "--clip-plane"},
        {"clip.resolution", "--clip-resolution"},
        {"clip.decimate", "--clip-decimate"},
        {"clip.peel_layers", "--clip-peel-layers"},
        {"clip.objects", "--clip-labels/--clip-mesh/--clip-shape"},
        {"tags.labels", "--tag-labels"},
        {"tags.unclipped", "--tag-unclipped"},
        {"tags.styles", "--tag-tf/--tag-colour"},
        {"tags", "--tags"},
        {"fade.labels", "--fade-labels"},
        {"fade.width_mm", "--fade-width"},
        {"fade.context", "--fade-context"},
        {"fade.resolution", "--fade-resolution"},
        {"overlays.file", "--overlay"},
        {"overlays.data", "--overlay"},
        {"overlays.frame", "--overlay-frame"},
        {"overlays.colours", "--overlay-colours"},
        {"overlays.negative_colours", "--overlay-negative-colours"},
        {"overlays.threshold", "--overlay-threshold"},
        {"overlays.opacity", "--overlay-opacity"},
        {"overlays.style", "--overlay-style"},
        {"overlays.clipped", "--overlay-unclipped"},
        {"overlays", "--overlay"},
        {"render.colour_bar", "--colour-bar"},
    };
    std::string path;
    for (std::size_t i = 0; i < field.size(); ++i) {
        if (field[i] == '[')
            i = std::min(field.find(']', i), field.size() - 1);
        else
            path += field[i];
    }
    for (const auto& [prefix, flag] : kFlags) {
        const std::string p = prefix;
        if (path.compare(0, p.size(), p) == 0 && (path.size() == p.size() || path[p.size()] == '.'))
            return flag;
    }
    return field;
}

Error flagError(const scene::SpecError& e, const SceneFlags* flags)
{
    // A part no flag sets (measurements), or one whose flag was not given, came from the
    // preset: its file and key.
    const std::string flag = flagForField(e.field());
    const std::string needed = e.needed().empty() ? "" : " (" + flagForField(e.needed()) + ")";
    // The flags' tag styles come after the preset's: tags.styles[i] of a lower i is the preset's.
    const std::string styles = "tags.styles[";
    const bool presetStyle =
        flags && e.field().rfind(styles, 0) == 0 &&
        std::strtoul(e.field().c_str() + styles.size(), nullptr, 10) < flags->presetTagStyles;
    const bool fromPreset = flags && !flags->presetPath.empty() &&
                            (flag == e.field() || !flags->gave(flag) || presetStyle);
    if (fromPreset)
        return Error(flags->presetPath + ": " + e.field() + ": " + e.problem() + needed);
    return Error(flag + ": " + e.problem() + needed);
}

Scene buildScene(const scene::SceneSpec& spec, const SceneFlags* flags,
                 scene::SceneBuilder* builder)
{
    Scene built;
    try {
        built = builder ? builder->build(spec) : scene::build(spec);
    } catch (const scene::SpecError& e) {
        throw flagError(e, flags);
    }
    for (const std::string& warning : built.warnings) {
        // The flag that picks another frame of a 4D volume.
        const bool frame = warning.ends_with("showing frame 0");
        warn(warning + (frame ? " (--frame N picks another)" : ""));
    }
    return built;
}

} // namespace volclip::app
