// Movies without GL: the number of frames, each frame's scene for every motion (turntable,
// plane and clip sweeps, tags fading in, keyframes linear and smooth, angles the shorter way
// round), the checks of a movie spec, keyframe files and the preset's `movie` key.

#include "SceneTestData.h"

#include "volclip/core/Error.h"
#include "volclip/scene/Movie.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

scene::KeyframeSpec keyAt(double t)
{
    scene::KeyframeSpec k;
    k.timeS = t;
    return k;
}

/// The field a movie spec's check names, or "" when it accepts the spec.
std::string refusedField(const scene::MovieSpec& movie, bool tags = true)
{
    try {
        scene::validateMovie(movie, tags);
    } catch (const scene::SpecError& e) {
        return e.field();
    }
    return "";
}

TEST(MovieTest, FramesAreTheDurationTimesTheRate)
{
    scene::MovieSpec movie;
    EXPECT_EQ(scene::movieFrameCount(movie), 180) << "6 s at 30 fps by default";
    movie.durationS = 2.5;
    movie.fps = 24;
    EXPECT_EQ(scene::movieFrameCount(movie), 60);
    movie.durationS = 0.01;
    EXPECT_EQ(scene::movieFrameCount(movie), 1) << "at least one frame";
    // With keyframes and no duration: up to the last keyframe, which the last frame shows.
    scene::SceneSpec keyed;
    keyed.movie.fps = 10;
    keyed.movie.interpolation = scene::Interpolation::Linear;
    keyed.movie.keyframes = {keyAt(0.0), keyAt(2.0)};
    keyed.movie.keyframes[0].zoom = 1.0;
    keyed.movie.keyframes[1].zoom = 3.0;
    EXPECT_EQ(scene::movieFrameCount(keyed.movie), 21);
    EXPECT_DOUBLE_EQ(scene::movieFrame(keyed, 20).camera.zoom, 3.0);
    EXPECT_LT(scene::movieFrame(keyed, 19).camera.zoom, 3.0);
    // A last keyframe between two frames: the frame after it is the last.
    keyed.movie.keyframes[1].timeS = 0.24;
    EXPECT_EQ(scene::movieFrameCount(keyed.movie), 4) << "frames at 0, 0.1, 0.2 and 0.3 s";
    EXPECT_DOUBLE_EQ(scene::movieFrame(keyed, 3).camera.zoom, 3.0);
}

TEST(MovieTest, TheTurntableTurnsByDegreesOverFramesFromTheSpecsAzimuth)
{
    scene::SceneSpec spec;
    spec.camera.azimuthDeg = 30.0;
    spec.camera.elevationDeg = 12.0;
    spec.movie.durationS = 1.0;
    spec.movie.fps = 8;
    // No motion given: 360 degrees, frame k of N at start + k * 360 / N (frame N would be
    // frame 0 again).
    for (int k = 0; k < 8; ++k) {
        const scene::MovieFrame frame = scene::movieFrame(spec, k);
        EXPECT_DOUBLE_EQ(frame.camera.azimuthDeg, 30.0 + k * 45.0) << k;
        EXPECT_DOUBLE_EQ(frame.camera.elevationDeg, 12.0);
    }
    spec.movie.turntableDeg = -90.0;
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 4).camera.azimuthDeg, 30.0 - 45.0);
    // Another motion alone: no turn.
    spec.movie.turntableDeg.reset();
    spec.movie.sweepTranslateMm = glm::dvec3(1.0, 0.0, 0.0);
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 4).camera.azimuthDeg, 30.0);
}

TEST(MovieTest, SweepsGoFromTheirStartAtTheFirstFrameToTheirEndAtTheLast)
{
    scene::SceneSpec spec;
    spec.clip.planes = {{{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}};
    spec.clip.translateMm = {1.0, 2.0, 3.0};
    spec.movie.durationS = 1.0;
    spec.movie.fps = 11; // frames 0..10
    spec.movie.sweepPlane = scene::PlaneSweepSpec{{{5.0, 6.0, 7.0}, {0.0, 0.0, 2.0}}, -40.0, 60.0};
    spec.movie.sweepTranslateMm = glm::dvec3(10.0, 0.0, -20.0);
    const auto planeAt = [&](int k) { return scene::movieFrame(spec, k).clip.planes; };
    ASSERT_EQ(planeAt(0).size(), 2u) << "the swept plane comes after the spec's own";
    EXPECT_EQ(planeAt(0)[0], spec.clip.planes[0]);
    EXPECT_EQ(planeAt(0)[1].pointWorld, glm::dvec3(5.0, 6.0, 7.0 - 40.0))
        << "along the unit normal";
    EXPECT_EQ(planeAt(0)[1].normalWorld, glm::dvec3(0.0, 0.0, 2.0));
    EXPECT_NEAR(planeAt(5)[1].pointWorld.z, 7.0 + 10.0, 1e-9);
    EXPECT_NEAR(planeAt(10)[1].pointWorld.z, 7.0 + 60.0, 1e-9);
    EXPECT_EQ(scene::movieFrame(spec, 0).clip.translateMm, glm::dvec3(1.0, 2.0, 3.0));
    const glm::dvec3 last = scene::movieFrame(spec, 10).clip.translateMm;
    EXPECT_NEAR(last.x, 11.0, 1e-9);
    EXPECT_NEAR(last.z, -17.0, 1e-9);
    // The build spec is frame 0's: its planes are there to be moved.
    EXPECT_EQ(scene::movieBuildSpec(spec).clip.planes, planeAt(0));
    EXPECT_EQ(scene::movieBuildSpec(spec).movie, scene::MovieSpec{});
}

TEST(MovieTest, TagsFadeInFromNothingToTheirOwnOpacity)
{
    scene::SceneSpec spec;
    spec.tags.enabled = true;
    spec.tags.opacity = 0.8f;
    scene::TagStyleSpec style;
    style.labels = {4};
    style.opacity = 0.5f;
    spec.tags.styles = {style};
    spec.movie.fadeInTags = true;
    spec.movie.durationS = 1.0;
    spec.movie.fps = 5;
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 0).tagOpacity, 0.0);
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 2).tagOpacity, 0.5);
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 4).tagOpacity, 1.0);
    const scene::SceneSpec middle = scene::movieFrameSpec(spec, 2);
    EXPECT_FLOAT_EQ(middle.tags.opacity, 0.4f) << "every tag's opacity times the factor";
    EXPECT_FLOAT_EQ(*middle.tags.styles[0].opacity, 0.25f);
    EXPECT_EQ(middle.movie, scene::MovieSpec{}) << "a frame's spec is a still";
    EXPECT_FLOAT_EQ(scene::movieBuildSpec(spec).tags.opacity, 0.8f)
        << "built at the tags' own opacity, faded per frame";
}

TEST(MovieTest, KeyframesAreLinearOrPassThroughEveryKeyframeWhenSmooth)
{
    scene::SceneSpec spec;
    spec.camera.zoom = 1.0;
    spec.movie.fps = 10;
    scene::KeyframeSpec a = keyAt(0.0), b = keyAt(1.0), c = keyAt(3.0);
    a.zoom = 1.0;
    b.zoom = 2.0;
    c.zoom = 1.5;
    a.elevationDeg = 10.0;
    c.elevationDeg = 30.0; // b leaves the elevation to a and c
    spec.movie.keyframes = {a, b, c};
    spec.movie.interpolation = scene::Interpolation::Linear;
    EXPECT_NEAR(scene::movieFrame(spec, 5).camera.zoom, 1.5, 1e-12);
    EXPECT_NEAR(scene::movieFrame(spec, 20).camera.zoom, 1.75, 1e-12);
    EXPECT_NEAR(scene::movieFrame(spec, 15).camera.elevationDeg, 20.0, 1e-12)
        << "each value follows the keyframes that give it";
    for (const auto interpolation : {scene::Interpolation::Linear, scene::Interpolation::Smooth}) {
        spec.movie.interpolation = interpolation;
        EXPECT_NEAR(scene::movieFrame(spec, 0).camera.zoom, 1.0, 1e-12);
        EXPECT_NEAR(scene::movieFrame(spec, 10).camera.zoom, 2.0, 1e-12);
        EXPECT_NEAR(scene::movieFrame(spec, 30).camera.zoom, 1.5, 1e-12);
        EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 10).camera.azimuthDeg, 0.0)
            << "no keyframe gives the azimuth: the spec's";
    }
    // Smooth between keyframes at uneven times: the cubic Hermite whose slope at each keyframe
    // is the chord between its neighbours (one-sided at the ends), written out here.
    spec.movie.interpolation = scene::Interpolation::Smooth;
    const double slopeA = (2.0 - 1.0) / (1.0 - 0.0); // one-sided at a
    const double slopeB = (1.5 - 1.0) / (3.0 - 0.0); // the chord from a to c
    const double slopeC = (1.5 - 2.0) / (3.0 - 1.0); // one-sided at c
    const auto hermite = [](double p0, double p1, double m0, double m1, double h, double s) {
        return (2 * s * s * s - 3 * s * s + 1) * p0 + (s * s * s - 2 * s * s + s) * h * m0 +
               (-2 * s * s * s + 3 * s * s) * p1 + (s * s * s - s * s) * h * m1;
    };
    EXPECT_NEAR(scene::movieFrame(spec, 5).camera.zoom, hermite(1.0, 2.0, slopeA, slopeB, 1.0, 0.5),
                1e-12);
    EXPECT_NEAR(scene::movieFrame(spec, 25).camera.zoom,
                hermite(2.0, 1.5, slopeB, slopeC, 2.0, 0.75), 1e-12);
    EXPECT_GT(std::abs(scene::movieFrame(spec, 5).camera.zoom - 1.5), 0.01) << "not linear";
}

TEST(MovieTest, SmoothKeyframesAtEvenTimesAreTheTextbookCatmullRomSpline)
{
    // Uniform Catmull-Rom between p1 and p2 (Catmull and Rom 1974, tension 1/2):
    // p(s) = 0.5 * (2 p1 + (p2 - p0) s + (2 p0 - 5 p1 + 4 p2 - p3) s^2 + (3 p1 - p0 - 3 p2 + p3)
    // s^3)
    const double p[] = {0.0, 2.0, 1.0, 4.0};
    scene::SceneSpec spec;
    spec.movie.fps = 10;
    for (int i = 0; i < 4; ++i) {
        scene::KeyframeSpec k = keyAt(double(i));
        k.zoom = 1.0 + p[i];
        spec.movie.keyframes.push_back(k);
    }
    for (int step = 0; step <= 10; ++step) {
        const double s = step / 10.0;
        const double expected = 1.0 + 0.5 * (2.0 * p[1] + (p[2] - p[0]) * s +
                                             (2.0 * p[0] - 5.0 * p[1] + 4.0 * p[2] - p[3]) * s * s +
                                             (3.0 * p[1] - p[0] - 3.0 * p[2] + p[3]) * s * s * s);
        EXPECT_NEAR(scene::movieFrame(spec, 10 + step).camera.zoom, expected, 1e-9) << s;
    }
}

TEST(MovieTest, AnglesTakeTheShorterWayRoundAndValuesHoldOutsideTheKeyframes)
{
    scene::SceneSpec spec;
    spec.movie.fps = 4;
    spec.movie.interpolation = scene::Interpolation::Linear;
    scene::KeyframeSpec a = keyAt(1.0), b = keyAt(2.0);
    a.azimuthDeg = 350.0;
    b.azimuthDeg = 10.0;
    a.rotateDeg = glm::dvec3(0.0, -170.0, 0.0);
    b.rotateDeg = glm::dvec3(0.0, 170.0, 0.0);
    spec.movie.keyframes = {a, b};
    const scene::MovieFrame middle = scene::movieFrame(spec, 6); // t = 1.5
    EXPECT_NEAR(std::fmod(middle.camera.azimuthDeg + 360.0, 360.0), 0.0, 1e-9)
        << "350 -> 10 passes 0, not 180: " << middle.camera.azimuthDeg;
    EXPECT_NEAR(std::abs(middle.clip.rotateDeg.y), 180.0, 1e-9);
    EXPECT_DOUBLE_EQ(scene::movieFrame(spec, 0).camera.azimuthDeg, 350.0) << "held before";
    EXPECT_NEAR(std::fmod(scene::movieFrame(spec, 8).camera.azimuthDeg, 360.0), 10.0, 1e-9)
        << "the last keyframe";
}

TEST(MovieTest, AMovieSpecIsCheckedFieldByField)
{
    EXPECT_EQ(refusedField({}), "");
    scene::MovieSpec movie;
    movie.fps = 0;
    EXPECT_EQ(refusedField(movie), "movie.fps");
    movie = {};
    movie.durationS = 0.0;
    EXPECT_EQ(refusedField(movie), "movie.duration");
    movie.durationS = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(refusedField(movie), "movie.duration");
    movie = {};
    movie.sweepPlane = scene::PlaneSweepSpec{{{0.0, 0.0, 0.0}, {0.0, 0.0, 1.0}}, 5.0, 5.0};
    EXPECT_EQ(refusedField(movie), "movie.sweep_clip_plane.range") << "an empty range";
    movie.sweepPlane->toMm = 6.0;
    movie.sweepPlane->plane.normalWorld = glm::dvec3(0.0);
    EXPECT_EQ(refusedField(movie), "movie.sweep_clip_plane");
    movie = {};
    movie.keyframes = {keyAt(0.0), keyAt(1.0), keyAt(1.0)};
    EXPECT_EQ(refusedField(movie), "movie.keyframes[2].t") << "times must increase";
    movie.keyframes = {keyAt(0.0), keyAt(std::numeric_limits<double>::quiet_NaN())};
    EXPECT_EQ(refusedField(movie), "movie.keyframes[1].t");
    movie.keyframes = {keyAt(0.0)};
    movie.keyframes[0].zoom = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(refusedField(movie), "movie.keyframes[0].camera.zoom");
    movie.keyframes[0].zoom.reset();
    movie.keyframes[0].tagOpacity = 0.5;
    EXPECT_EQ(refusedField(movie, false), "movie.keyframes[0].tag_opacity") << "without tags";
    movie = {};
    movie.fadeInTags = true;
    EXPECT_EQ(refusedField(movie, false), "movie.fade_in_tags");
    EXPECT_EQ(refusedField(movie, true), "");
    movie = {};
    movie.durationS = 3600.0;
    movie.fps = 240;
    EXPECT_EQ(refusedField(movie), "movie.duration") << "more than 100 000 frames";
}

TEST(MovieTest, KeyframeFilesAreAListOrAnObjectAndNameTheirFileWhenBad)
{
    const fs::path dir = test::scratchDir("MovieTest-keyframes");
    std::ofstream(dir / "list.json") << R"([
        {"t": 0, "camera": {"azimuth": 0, "elevation": 10, "zoom": 1.2, "target": [1, 2, 3]},
         "clip": {"translate": [0, 0, 5], "rotate": [0, 0, 90], "scale": 2}, "tag_opacity": 0},
        {"t": 2.5, "camera": {"azimuth": 180}}])";
    const scene::KeyframeList list = scene::readKeyframes(dir / "list.json");
    ASSERT_EQ(list.keyframes.size(), 2u);
    EXPECT_FALSE(list.interpolation);
    const scene::KeyframeSpec& first = list.keyframes[0];
    EXPECT_EQ(first.elevationDeg, 10.0);
    EXPECT_EQ(first.targetMm, glm::dvec3(1.0, 2.0, 3.0));
    EXPECT_EQ(first.rotateDeg, glm::dvec3(0.0, 0.0, 90.0));
    EXPECT_EQ(first.scale, 2.0);
    EXPECT_EQ(first.tagOpacity, 0.0);
    EXPECT_EQ(list.keyframes[1].timeS, 2.5);
    EXPECT_FALSE(list.keyframes[1].zoom);
    const scene::KeyframeList object = scene::parseKeyframes(
        R"({"interpolation": "linear", "keyframes": [{"t": 1}]})", "object.json");
    EXPECT_EQ(object.interpolation, scene::Interpolation::Linear);

    const auto message = [](const std::string& text) {
        try {
            scene::parseKeyframes(text, "keys.json");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_EQ(message(R"([{"t": 1}, {"t": 0.5}])"),
              "keys.json: keyframes[1].t: 0.5 s: keyframe times must increase (the keyframe "
              "before is at 1 s)");
    EXPECT_EQ(message(R"([{"t": 0, "camera": {"zoom": NaN}}])"),
              "keys.json: keyframes hold NaN or Infinity, which are not numbers JSON holds");
    EXPECT_EQ(message(R"([{"t": 0, "camera": {"zom": 2}}])"),
              "keys.json: keyframes[0].camera.zom: unknown key");
    EXPECT_EQ(message(R"([{"camera": {"zoom": 2}}])"),
              "keys.json: keyframes[0].t: missing (required here)");
    EXPECT_EQ(message(R"([{"t": 0, "camera": {"elevation": 120}}])"),
              "keys.json: keyframes[0].camera.elevation: 120 is outside -90 .. 90");
    EXPECT_NE(message("[{"), "accepted");
    EXPECT_EQ(message("7"), "keys.json: expected a list of keyframes [{\"t\": 0, ...}, ...] or an "
                            "object {\"keyframes\": [...]}");
}

TEST(MovieTest, APresetKeepsItsMovieAndPresetsWithoutOneHaveNone)
{
    const fs::path dir = test::scratchDir("MovieTest-preset");
    std::ofstream(dir / "movie.json") << R"({"volclip_preset": 1, "movie": {
        "duration": 3, "fps": 25, "interpolation": "linear",
        "sweep_clip_plane": {"point": [0, 0, 0], "normal": [0, 0, 1], "range": [-30, 30]},
        "keyframes": [{"t": 0, "camera": {"azimuth": 10}}, {"t": 2, "camera": {"azimuth": 50}}]}})";
    const scene::SceneSpec spec = scene::loadPreset(dir / "movie.json");
    EXPECT_EQ(spec.movie.durationS, 3.0);
    EXPECT_EQ(spec.movie.fps, 25);
    ASSERT_TRUE(spec.movie.sweepPlane);
    EXPECT_EQ(spec.movie.sweepPlane->toMm, 30.0);
    ASSERT_EQ(spec.movie.keyframes.size(), 2u);
    scene::savePreset(spec, dir / "saved.json");
    EXPECT_EQ(scene::loadPreset(dir / "saved.json"), spec);
    // A preset without a movie saves none, and every shipped preset loads with none.
    EXPECT_FALSE(nlohmann::json::parse(scene::presetText({}, dir / "none.json")).contains("movie"));
    for (const std::string& name : scene::shippedPresetNames())
        EXPECT_EQ(scene::loadPreset(scene::findPreset(name)).movie, scene::MovieSpec{}) << name;
    std::ofstream(dir / "bad.json") << R"({"volclip_preset": 1, "movie": {"fps": 0}})";
    try {
        scene::loadPreset(dir / "bad.json");
        ADD_FAILURE() << "fps 0 accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("movie.fps: 0 is outside 1 .. 240"), std::string::npos)
            << e.what();
    }
}

} // namespace
