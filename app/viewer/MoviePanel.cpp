// The Movie panel: the session's movie (SceneSpec::movie) as a turntable, a clip plane sweep or
// keyframes, a scrub slider that shows a frame's camera and clip transform, and the export that
// the viewer runs (MovieExport) with its progress.

#include "PanelActions.h"
#include "ViewerPanels.h"

#include "volclip/scene/Movie.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace volclip::app {

namespace {

/// A plane through the volume's centre across x, swept over the volume's width, for a sweep
/// chosen before any was set.
scene::PlaneSweepSpec defaultSweep(const scene::Scene& scene)
{
    const io::Grid& grid = scene.volume->grid;
    glm::dvec3 lo(1e300), hi(-1e300);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 voxel((corner & 1) ? grid.dims.x - 1 : 0,
                               (corner & 2) ? grid.dims.y - 1 : 0,
                               (corner & 4) ? grid.dims.z - 1 : 0);
        const glm::dvec3 world = glm::dvec3(grid.worldFromVoxel * glm::dvec4(voxel, 1.0));
        lo = glm::min(lo, world);
        hi = glm::max(hi, world);
    }
    scene::PlaneSweepSpec sweep;
    sweep.plane.pointWorld = 0.5 * (lo + hi);
    sweep.plane.normalWorld = {1.0, 0.0, 0.0};
    sweep.fromMm = -0.5 * (hi.x - lo.x);
    sweep.toMm = 0.5 * (hi.x - lo.x);
    return sweep;
}

const char* modeName(MovieMode mode)
{
    switch (mode) {
    case MovieMode::Turntable: return "turntable";
    case MovieMode::Sweep: return "sweep";
    case MovieMode::Keyframes: return "keyframes";
    }
    return "?";
}

std::string keyframeText(const scene::KeyframeSpec& k)
{
    char text[160];
    std::snprintf(text, sizeof text, "%.2f s: azimuth %.0f, elevation %.0f, zoom %.2f", k.timeS,
                  k.azimuthDeg.value_or(0.0), k.elevationDeg.value_or(0.0), k.zoom.value_or(1.0));
    std::string out = text;
    if (k.translateMm) {
        std::snprintf(text, sizeof text, ", clip at %.0f,%.0f,%.0f", k.translateMm->x,
                      k.translateMm->y, k.translateMm->z);
        out += text;
    }
    return out;
}

} // namespace

MovieMode movieModeOf(const scene::MovieSpec& movie)
{
    if (!movie.keyframes.empty()) return MovieMode::Keyframes;
    if (movie.sweepPlane) return MovieMode::Sweep;
    return MovieMode::Turntable;
}

void setMovieMode(ViewerSession& session, PanelState& panel, MovieMode mode)
{
    scene::MovieSpec movie = session.movie();
    if (!movie.keyframes.empty()) panel.keptKeyframes = movie.keyframes;
    if (movie.sweepPlane) panel.sweep = *movie.sweepPlane;
    movie.keyframes.clear();
    movie.turntableDeg.reset();
    movie.sweepPlane.reset();
    movie.sweepTranslateMm.reset();
    switch (mode) {
    case MovieMode::Turntable: movie.turntableDeg = double(panel.turntableDeg); break;
    case MovieMode::Sweep:
        if (glm::length(panel.sweep.plane.normalWorld) == 0.0 ||
            panel.sweep.fromMm == panel.sweep.toMm)
            panel.sweep = defaultSweep(session.scene());
        movie.sweepPlane = panel.sweep;
        break;
    case MovieMode::Keyframes: movie.keyframes = panel.keptKeyframes; break;
    }
    session.setMovie(std::move(movie));
    // Keyframes mode with none yet: the first is the view as it is.
    if (mode == MovieMode::Keyframes && session.movie().keyframes.empty()) session.addKeyframe();
}

glm::ivec2 movieSizeOf(const PanelState& panel, glm::ivec2 viewSize)
{
    if (panel.movieSize.x > 0 && panel.movieSize.y > 0) return panel.movieSize;
    // H.264 takes pixels in pairs.
    return glm::max(viewSize / 2 * 2, glm::ivec2(2));
}

void moviePanel(ViewerSession& session, PanelState& panel, glm::ivec2 viewSize)
{
    const MovieMode shown = movieModeOf(session.movie());
    for (const MovieMode choice : {MovieMode::Turntable, MovieMode::Sweep, MovieMode::Keyframes}) {
        if (choice != MovieMode::Turntable) ImGui::SameLine();
        if (ImGui::RadioButton(modeName(choice), shown == choice))
            attempt(panel, [&] { setMovieMode(session, panel, choice); });
    }
    // The mode as a button may just have made it.
    const scene::MovieSpec& movie = session.movie();
    const MovieMode mode = movieModeOf(movie);
    if (mode == MovieMode::Turntable) {
        float degrees = float(movie.turntableDeg.value_or(360.0));
        if (ImGui::DragFloat("degrees", &degrees, 1.0f, -3600.0f, 3600.0f, "%.0f"))
            attemptField(panel, "movie-degrees", [&] {
                scene::MovieSpec next = session.movie();
                next.turntableDeg = double(degrees);
                session.setMovie(next);
                panel.turntableDeg = degrees;
            });
        fieldNote(panel, "movie-degrees");
    } else if (mode == MovieMode::Sweep) {
        scene::PlaneSweepSpec sweep = *movie.sweepPlane;
        float point[3] = {float(sweep.plane.pointWorld.x), float(sweep.plane.pointWorld.y),
                          float(sweep.plane.pointWorld.z)};
        float normal[3] = {float(sweep.plane.normalWorld.x), float(sweep.plane.normalWorld.y),
                           float(sweep.plane.normalWorld.z)};
        float range[2] = {float(sweep.fromMm), float(sweep.toMm)};
        bool edited = ImGui::DragFloat3("plane point (mm)", point, 0.5f);
        edited |= ImGui::DragFloat3("normal", normal, 0.01f, -1.0f, 1.0f);
        edited |= ImGui::DragFloat2("from, to (mm)", range, 0.5f);
        if (edited)
            attemptField(panel, "movie-sweep", [&] {
                sweep.plane.pointWorld = glm::dvec3(point[0], point[1], point[2]);
                sweep.plane.normalWorld = glm::dvec3(normal[0], normal[1], normal[2]);
                sweep.fromMm = range[0];
                sweep.toMm = range[1];
                scene::MovieSpec next = session.movie();
                next.sweepPlane = sweep;
                session.setMovie(next);
                panel.sweep = sweep;
            });
        fieldNote(panel, "movie-sweep");
    } else {
        if (ImGui::Button("add keyframe")) attempt(panel, [&] { session.addKeyframe(); });
        ImGui::SameLine();
        ImGui::TextDisabled("(the camera and clip transform now)");
        for (std::size_t i = 0; i < movie.keyframes.size(); ++i) {
            ImGui::PushID(int(i));
            if (ImGui::SmallButton("x")) {
                attempt(panel, [&] { session.removeKeyframe(i); });
                ImGui::PopID();
                break;
            }
            ImGui::SameLine();
            ImGui::TextUnformatted(keyframeText(movie.keyframes[i]).c_str());
            ImGui::PopID();
        }
        int smooth = movie.interpolation == scene::Interpolation::Smooth ? 1 : 0;
        if (ImGui::Combo("between", &smooth, "linear\0smooth (Catmull-Rom)\0"))
            attempt(panel, [&] {
                scene::MovieSpec next = session.movie();
                next.interpolation =
                    smooth ? scene::Interpolation::Smooth : scene::Interpolation::Linear;
                session.setMovie(next);
            });
    }
    float duration = float(scene::movieDuration(movie));
    int fps = movie.fps;
    if (ImGui::DragFloat("seconds", &duration, 0.1f, 0.1f, 3600.0f, "%.1f"))
        attemptField(panel, "movie-seconds", [&] {
            scene::MovieSpec next = session.movie();
            next.durationS = double(duration);
            session.setMovie(next);
        });
    fieldNote(panel, "movie-seconds");
    if (ImGui::DragInt("fps", &fps, 0.2f, 1, 240))
        attemptField(panel, "movie-fps", [&] {
            scene::MovieSpec next = session.movie();
            next.fps = fps;
            session.setMovie(next);
        });
    fieldNote(panel, "movie-fps");
    const double length = scene::movieDuration(session.movie());
    float scrub = float(std::clamp(panel.scrubS, 0.0, length));
    if (ImGui::SliderFloat("preview (s)", &scrub, 0.0f, float(length), "%.2f")) {
        panel.scrubS = scrub;
        attempt(panel, [&] { session.showMovieFrame(scrub); });
    }
    ImGui::InputText("movie file", panel.movieFile, sizeof panel.movieFile);
    const glm::ivec2 size = movieSizeOf(panel, viewSize);
    ImGui::Text("%d frames of %d x %d (.mp4, .avi or a folder/)",
                scene::movieFrameCount(session.movie()), size.x, size.y);
    if (panel.movieRunning) {
        const float fraction =
            panel.movieFrames > 0 ? float(panel.movieDone) / float(panel.movieFrames) : 0.0f;
        char text[64];
        std::snprintf(text, sizeof text, "%d / %d frames", panel.movieDone, panel.movieFrames);
        ImGui::ProgressBar(fraction, ImVec2(-80.0f, 0.0f), text);
        ImGui::SameLine();
        if (ImGui::Button("cancel")) panel.movieCancelRequested = true;
    } else if (ImGui::Button("export movie")) {
        panel.movieExportRequested = true;
    }
    if (!panel.movieOutcome.empty()) ImGui::TextWrapped("%s", panel.movieOutcome.c_str());
}

nlohmann::json moviePanelState(const ViewerSession& session, const PanelState& panel)
{
    const scene::MovieSpec& movie = session.movie();
    nlohmann::json keyframes = nlohmann::json::array();
    for (const scene::KeyframeSpec& k : movie.keyframes) {
        nlohmann::json key = {{"t", k.timeS}};
        if (k.azimuthDeg) key["azimuth"] = *k.azimuthDeg;
        if (k.elevationDeg) key["elevation"] = *k.elevationDeg;
        if (k.zoom) key["zoom"] = *k.zoom;
        if (k.translateMm)
            key["translate"] = {k.translateMm->x, k.translateMm->y, k.translateMm->z};
        keyframes.push_back(key);
    }
    return {{"mode", modeName(movieModeOf(movie))},
            {"duration", scene::movieDuration(movie)},
            {"fps", movie.fps},
            {"frames", scene::movieFrameCount(movie)},
            {"keyframes", keyframes},
            {"running", panel.movieRunning},
            {"done", panel.movieDone},
            {"outcome", panel.movieOutcome},
            {"camera",
             {{"azimuth", session.currentSpec().camera.azimuthDeg},
              {"elevation", session.currentSpec().camera.elevationDeg},
              {"zoom", session.currentSpec().camera.zoom}}}};
}

} // namespace volclip::app
