#include "Annotation.h"
#include "Commands.h"
#include "Interrupt.h"
#include "ProgressBar.h"
#include "SceneFlags.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/gl/Context.h"
#include "volclip/movie/MovieFrames.h"
#include "volclip/movie/MovieWriter.h"
#include "volclip/render/RayCaster.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/SceneGpu.h"
#include "volclip/scene/Text.h"

#include <csignal>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

namespace volclip::app {

namespace {

/// "120/360 frames  28.1 fps  8 s left".
std::string progressText(const movie::MovieProgress& progress)
{
    const double fps = progress.elapsedS > 0.0 ? progress.done / progress.elapsedS : 0.0;
    char line[128];
    std::snprintf(line, sizeof line, "%d/%d frames  %.1f fps  %.0f s left", progress.done,
                  progress.frames, fps,
                  std::ceil(secondsLeft(progress.done, progress.frames, progress.elapsedS)));
    return line;
}

/// "A:B" (mm) -> (A, B).
std::pair<double, double> parseRange(const std::string& text, const std::string& flag)
{
    const std::size_t colon = text.find(':');
    const auto number = [&](const std::string& part) {
        std::size_t used = 0;
        double value = 0.0;
        try {
            value = std::stod(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (part.empty() || used != part.size() || !std::isfinite(value))
            throw Error(flag + " " + text + ": expected A:B, two numbers (mm), for example -40:40");
        return value;
    };
    if (colon == std::string::npos)
        throw Error(flag + " " + text + ": expected A:B, two numbers (mm), for example -40:40");
    return {number(text.substr(0, colon)), number(text.substr(colon + 1))};
}

/// The movie's flags for a SpecError of `movie.*`, the scene's otherwise.
std::string movieFlagFor(const std::string& field)
{
    static const std::pair<const char*, const char*> kFlags[] = {
        {"movie.duration", "--duration"},
        {"movie.fps", "--fps"},
        {"movie.turntable", "--turntable"},
        {"movie.sweep_clip_plane.range", "--sweep-range"},
        {"movie.sweep_clip_plane", "--sweep-clip-plane"},
        {"movie.sweep_clip_translate", "--sweep-clip-translate"},
        {"movie.fade_in_tags", "--fade-in-tags"},
        {"movie.keyframes", "--keyframes"},
    };
    for (const auto& [prefix, flag] : kFlags)
        if (field.rfind(prefix, 0) == 0) return flag;
    return {};
}

} // namespace

CommandRunner addMovieCommand(CLI::App& root)
{
    struct Options {
        SceneFlags scene;
        std::string output;
        std::string compositor = "raycast";
        std::string annotate = "off";
        std::string keyframes;
        std::string sweepPlane;
        std::string sweepRange;
        bool quiet = false;
        bool interpolationGiven = false;
    };
    auto options = std::make_shared<Options>();
    CLI::App* command = root.add_subcommand(
        "movie", "Render a movie of a scene, headless: a turntable, clip sweeps, keyframes");
    addSceneFlags(*command, options->scene);
    scene::MovieSpec& movieFlags = options->scene.spec.movie;
    command
        ->add_option("--output", options->output,
                     "FILE.mp4 (H.264), FILE.avi (MJPEG) or DIR/ (frame-00000.png, ...)")
        ->required();
    command
        ->add_option_function<double>(
            "--duration", [&movieFlags](double seconds) { movieFlags.durationS = seconds; },
            "seconds (default 6, or up to the last keyframe)")
        ->check(positiveNumber());
    command->add_option("--fps", movieFlags.fps, "frames per second (default 30)")
        ->check(CLI::Range(1, 240));
    command->add_option_function<double>(
        "--turntable", [&movieFlags](double degrees) { movieFlags.turntableDeg = degrees; },
        "turn the camera by DEGREES over the movie (default 360 when no other motion is given)");
    command->add_option("--sweep-clip-plane", options->sweepPlane,
                        "X,Y,Z,NX,NY,NZ: a clip plane moved along its normal (with --sweep-range)");
    command->add_option("--sweep-range", options->sweepRange,
                        "A:B: the swept plane moves from A to B mm along its normal");
    command->add_option_function<std::string>(
        "--sweep-clip-translate",
        [&movieFlags](const std::string& text) {
            movieFlags.sweepTranslateMm = scene::parseVector(text, "--sweep-clip-translate");
        },
        "X,Y,Z: the clip objects move from their place by this vector (mm)");
    command->add_flag_callback(
        "--fade-in-tags", [&movieFlags] { movieFlags.fadeInTags = true; },
        "the tags' opacity rises from 0 to its value");
    command->add_option("--keyframes", options->keyframes,
                        "FILE.json: keyframes of the camera, clip transform and tag opacity");
    command
        ->add_option_function<std::string>(
            "--interpolation",
            [&movieFlags, given = &options->interpolationGiven](const std::string& text) {
                *given = true;
                movieFlags.interpolation =
                    scene::parseNamed<scene::Interpolation>(text, "--interpolation");
            },
            "between keyframes: smooth (Catmull-Rom, default) or linear")
        ->check(CLI::IsMember(namesOf<scene::Interpolation>()));
    command
        ->add_option("--compositor", options->compositor,
                     "raycast (default) or slices (the paper's view-aligned texture slicing)")
        ->check(CLI::IsMember({"raycast", "slices"}));
    command
        ->add_option("--annotate", options->annotate,
                     "off (default), on or anonymous: the annotations of `render --annotate` on "
                     "every frame")
        ->check(CLI::IsMember({"on", "off", "anonymous"}));
    command->add_flag("--quiet", options->quiet, "no progress on stderr");

    return [options, command] {
        scene::SceneSpec spec = options->scene.finish();
        scene::MovieSpec& motions = spec.movie;
        if (!options->sweepPlane.empty() || !options->sweepRange.empty()) {
            if (options->sweepPlane.empty()) throw Error("--sweep-range needs --sweep-clip-plane");
            if (options->sweepRange.empty())
                throw Error("--sweep-clip-plane needs --sweep-range A:B (mm along its normal)");
            scene::PlaneSweepSpec sweep;
            sweep.plane = scene::parseClipPlane(options->sweepPlane, "--sweep-clip-plane");
            std::tie(sweep.fromMm, sweep.toMm) = parseRange(options->sweepRange, "--sweep-range");
            motions.sweepPlane = sweep;
        }
        // Checked before anything is read or rendered.
        movie::checkMovieOutput(options->output, spec.render.size, "--output");
        if (!options->keyframes.empty()) {
            const scene::KeyframeList list = scene::readKeyframes(options->keyframes);
            motions.keyframes = list.keyframes;
            if (list.interpolation && !options->interpolationGiven)
                motions.interpolation = *list.interpolation;
        }
        // A movie field names its flag when the flag gave it, the keyframes file (and the
        // keyframe) when that did, else the preset's file and key; other fields as render's.
        const auto specError = [&](const scene::SpecError& e) {
            const std::string flag = movieFlagFor(e.field());
            if (flag.empty()) return flagError(e, &options->scene);
            const std::string field = e.field().substr(std::string("movie.").size());
            if (flag == "--keyframes" && !options->keyframes.empty())
                return Error(options->keyframes + ": " + field + ": " + e.problem());
            if (command->count(flag) == 0 && !options->scene.presetPath.empty())
                return Error(options->scene.presetPath + ": " + e.field() + ": " + e.problem());
            return Error(flag + ": " + e.problem());
        };
        scene::SceneSpec buildSpec;
        try {
            scene::validateMovie(motions, spec.tags.enabled);
            buildSpec = scene::movieBuildSpec(spec);
            scene::validate(buildSpec, !buildSpec.labels.empty());
        } catch (const scene::SpecError& e) {
            throw specError(e);
        }
        Scene built = buildScene(buildSpec, &options->scene);
        if (options->compositor == "slices") built.settings.compositor = render::Compositor::Slices;

        const auto context = gl::createHeadlessContext();
        render::RayCaster rayCaster(*built.volume);
        for (const std::string& warning : rayCaster.warnings()) warn(warning);
        scene::uploadScene(rayCaster, built);
        movie::MovieFrames frames(spec, built, rayCaster);

        movie::MovieOptions writing;
        const AnnotateMode annotate = annotateModeNamed(options->annotate, "--annotate");
        writing.decorate = [annotate](io::Image& image, const Scene& frameScene) {
            const ViewAnnotations annotations =
                sceneAnnotations(frameScene, frameScene.camera, annotate);
            if (annotate != AnnotateMode::Off || !annotations.colourBars.empty())
                annotateImage(image, annotations);
        };
        ProgressBar bar(stderr, "movie", options->quiet);
        writing.progress = [&bar](const movie::MovieProgress& progress) {
            bar.show(progress.done, progress.frames, progressText(progress));
            return interruptSignal() == 0;
        };
        try {
            InterruptGuard guard;
            movie::writeMovie(frames, options->output, writing);
        } catch (const scene::Cancelled&) {
            bar.end();
            std::fprintf(stderr, "volclip: movie: interrupted; no movie written\n");
            return 128 + interruptSignal();
        }
        bar.end();
        // After the last frame the movie is finished rather than thrown away.
        if (interruptSignal() != 0)
            warn("interrupted while the last frames were encoded: the movie is complete");
        if (rayCaster.clipPeelCapReached())
            warn("depth-peel stopped at its cap of " + std::to_string(built.clips.maxPeelLayers) +
                 " layers; raise --clip-peel-layers for exact clipping");
        std::cout << options->output << '\n';
        return 0;
    };
}

} // namespace volclip::app
