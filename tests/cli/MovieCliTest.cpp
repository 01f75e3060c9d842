// `volclip movie` as users script it: MP4, AVI and PNG frames decoded again (OpenCV's
// VideoCapture) and held to `volclip render` of each frame's scene, for a turntable, a plane
// sweep, keyframes and tags fading in; presets' movies; bad input (exit 2, one line, no file).

#include "CliRun.h"
#include "ImageCompare.h"
#include "TestData.h"

#include "volclip/io/Image.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;

namespace {

using test::CliRun;
using test::runVolclip;

/// Every frame of a movie file, as RGBA pictures.
std::vector<io::Image> decodedFrames(const fs::path& file)
{
    cv::VideoCapture capture(file.string(), cv::CAP_FFMPEG);
    std::vector<io::Image> frames;
    if (!capture.isOpened()) return frames;
    cv::Mat bgr;
    while (capture.read(bgr)) {
        cv::Mat rgba;
        cv::cvtColor(bgr, rgba, cv::COLOR_BGR2RGBA);
        io::Image image(rgba.cols, rgba.rows);
        std::copy(rgba.datastart, rgba.dataend, image.rgba.begin());
        frames.push_back(std::move(image));
    }
    return frames;
}

std::string frameName(int k)
{
    char name[32];
    std::snprintf(name, sizeof name, "frame-%05d.png", k);
    return name;
}

/// `volclip render` of `scene` (flags) into `dir/name`, read back.
io::Image rendered(const fs::path& dir, const std::string& scene, const std::string& name)
{
    const CliRun run = runVolclip(dir, "render " + scene + " --output " + name);
    EXPECT_EQ(run.exitCode, 0) << run.err;
    return io::readPng(dir / name);
}

/// The PSNR over the head (background left out) of a decoded frame against its render.
double psnrOver(const io::Image& frame, const io::Image& render)
{
    return test::compareImages(frame, render).psnrDb;
}

/// A decoded MP4 or AVI frame against its render: PSNR >= 35 dB over the whole frame, as video
/// quality is measured (background included), and >= 28 dB over the head alone. OpenCV's
/// FFmpeg writer encodes H.264 at x264's default quality (CRF 23) and MJPEG at about one bit per
/// pixel, neither of which it lets a caller raise; measured at 384 x 384 on Colin27: H.264
/// 38.1-39.1 dB whole and 29.8-33.4 dB over the head (the least on a B-frame of the plane
/// sweep), MJPEG 41.8-43.9 and 36.4-38.2 dB. A wrong frame is below 30 dB whole.
void expectEncodedFrameClose(const io::Image& frame, const io::Image& render)
{
    const test::ImageDifference difference = test::compareImages(frame, render);
    EXPECT_GE(difference.framePsnrDb, 35.0);
    EXPECT_GE(difference.psnrDb, 28.0);
}

/// The names in a folder.
std::set<std::string> namesIn(const fs::path& folder)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
}

constexpr const char* kScene = "--size 96x96 --elevation 15";
/// Encoded movies at a size whose frames compress as a movie's do (at 96 x 96 every pixel is
/// detail, and H.264 at CRF 23 keeps 28 dB of it).
constexpr const char* kEncodedScene = "--size 384x384 --elevation 15";

TEST(MovieCliTest, ATurntableIsFramesOfRenderAtEachAzimuthInEveryContainer)
{
    const fs::path dir = test::scratchDir("movie-turntable");
    // 0.4 s at 20 fps: 8 frames, frame k at azimuth k * 360 / 8.
    const std::string length = " --duration 0.4 --fps 20 --quiet --output ";
    for (const std::string output : {"turn.mp4", "turn.avi"}) {
        const CliRun run = runVolclip(dir, std::string("movie ") + kEncodedScene + length + output);
        ASSERT_EQ(run.exitCode, 0) << output << ": " << run.err;
        EXPECT_EQ(run.err, "") << "--quiet: no progress";
        EXPECT_EQ(run.out, output + "\n");
    }
    const CliRun frames = runVolclip(dir, std::string("movie ") + kScene + length + "frames/");
    ASSERT_EQ(frames.exitCode, 0) << frames.err;
    const std::vector<io::Image> mp4 = decodedFrames(dir / "turn.mp4");
    const std::vector<io::Image> avi = decodedFrames(dir / "turn.avi");
    ASSERT_EQ(mp4.size(), 8u);
    ASSERT_EQ(avi.size(), 8u);
    std::set<std::string> expectedNames;
    for (int k = 0; k < 8; ++k) expectedNames.insert(frameName(k));
    EXPECT_EQ(namesIn(dir / "frames"), expectedNames);
    for (const int k : {0, 2, 4}) { // frames 0, N/4 and N/2
        SCOPED_TRACE(k);
        const std::string azimuth = " --azimuth " + std::to_string(k * 45);
        const io::Image encoded =
            rendered(dir, kEncodedScene + azimuth, "encoded-" + std::to_string(k) + ".png");
        ASSERT_EQ(mp4[std::size_t(k)].width, 384);
        ASSERT_EQ(mp4[std::size_t(k)].height, 384);
        expectEncodedFrameClose(mp4[std::size_t(k)], encoded);
        expectEncodedFrameClose(avi[std::size_t(k)], encoded);
        const io::Image render =
            rendered(dir, kScene + azimuth, "render-" + std::to_string(k) + ".png");
        EXPECT_GE(psnrOver(io::readPng(dir / "frames" / frameName(k)), render), 60.0);
        // A wrong frame (the next one) is far off: the checks can fail.
        EXPECT_LT(psnrOver(io::readPng(dir / "frames" / frameName(k + 1)), render), 30.0);
        EXPECT_LT(test::compareImages(mp4[std::size_t(k) + 1], encoded).framePsnrDb, 30.0);
    }
    // Written again over the folder: its frames replaced, nothing else there touched; progress
    // as plain lines when stderr is not a terminal.
    std::ofstream(dir / "frames" / "notes.txt") << "mine";
    const CliRun again = runVolclip(dir, std::string("movie ") + kScene +
                                             " --duration 0.2 --fps 20 --output frames/");
    ASSERT_EQ(again.exitCode, 0) << again.err;
    EXPECT_EQ(namesIn(dir / "frames"),
              (std::set<std::string>{"frame-00000.png", "frame-00001.png", "frame-00002.png",
                                     "frame-00003.png", "notes.txt"}));
    EXPECT_NE(again.err.find("movie: 4/4 frames"), std::string::npos) << again.err;
}

TEST(MovieCliTest, APlaneSweepFrameIsRenderWithThePlaneWhereItIsThen)
{
    const fs::path dir = test::scratchDir("movie-sweep");
    // 5 frames from -30 to +30 mm along x: frame 1 at -15, frame 2 at 0.
    const std::string sweep = " --azimuth 60 --sweep-clip-plane 0,0,0,1,0,0 --sweep-range -30:30 "
                              "--duration 0.25 --fps 20 --quiet --output ";
    ASSERT_EQ(runVolclip(dir, std::string("movie ") + kScene + sweep + "sweep/").exitCode, 0);
    ASSERT_EQ(runVolclip(dir, std::string("movie ") + kEncodedScene + sweep + "sweep.mp4").exitCode,
              0);
    const std::vector<io::Image> mp4 = decodedFrames(dir / "sweep.mp4");
    ASSERT_EQ(mp4.size(), 5u);
    const std::string plane = " --azimuth 60 --clip-plane -15,0,0,1,0,0";
    const io::Image render = rendered(dir, kScene + plane, "r1.png");
    EXPECT_GE(psnrOver(io::readPng(dir / "sweep" / frameName(1)), render), 60.0);
    expectEncodedFrameClose(mp4[1], rendered(dir, kEncodedScene + plane, "r1-encoded.png"));
    EXPECT_LT(psnrOver(io::readPng(dir / "sweep" / frameName(3)), render), 30.0)
        << "the plane moves";
}

TEST(MovieCliTest, AKeyframedFrameAtAKeyframesTimeIsRenderOfThatKeyframe)
{
    const fs::path dir = test::scratchDir("movie-keyframes");
    std::ofstream(dir / "keys.json") << R"([
        {"t": 0, "camera": {"azimuth": 0, "elevation": 0, "zoom": 1}, "clip": {"translate": [0, 0, 0]}},
        {"t": 0.5, "camera": {"azimuth": 100, "elevation": 30, "zoom": 1.4},
         "clip": {"translate": [20, 0, 10]}},
        {"t": 1, "camera": {"azimuth": 200, "elevation": 0, "zoom": 1}}])";
    const std::string clip = " --clip-shape sphere:0,0,0,35 --clip-mode cut";
    for (const std::string interpolation : {"smooth", "linear"}) {
        SCOPED_TRACE(interpolation);
        const fs::path frames = "keyed-" + interpolation + "/";
        // fps 10: frame 5 is at t = 0.5; up to the last keyframe: 11 frames.
        const CliRun run =
            runVolclip(dir, "movie --size 96x96 --fps 10 --keyframes keys.json "
                            "--quiet --interpolation " +
                                interpolation + clip + " --output " + frames.string());
        ASSERT_EQ(run.exitCode, 0) << run.err;
        EXPECT_TRUE(fs::exists(dir / frames / frameName(10)));
        EXPECT_FALSE(fs::exists(dir / frames / frameName(11)));
        const io::Image render = rendered(dir,
                                          "--size 96x96 --azimuth 100 --elevation 30 --zoom 1.4 "
                                          "--clip-translate 20,0,10" +
                                              clip,
                                          "key-" + interpolation + ".png");
        EXPECT_GE(psnrOver(io::readPng(dir / frames / frameName(5)), render), 60.0);
        EXPECT_LT(psnrOver(io::readPng(dir / frames / frameName(4)), render), 35.0);
    }
}

TEST(MovieCliTest, TagsFadeInAndAPresetCarriesItsMovie)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("movie-fade-in");
    // 5 frames: the tags at 0, 1/4, 1/2, 3/4 and all of their opacity.
    const std::string scene = "--size 96x96 --labels " + aal.string() +
                              " --tags on --tag-labels 37,38 --untagged hidden --zoom 1.6";
    std::ofstream(dir / "movie.json") << R"({"volclip_preset": 1, "movie": {"duration": 0.25,
        "fps": 20, "fade_in_tags": true}})";
    const CliRun run =
        runVolclip(dir, "movie --preset movie.json " + scene + " --quiet --output fade/");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const io::Image half = rendered(dir, scene + " --tag-opacity 0.5", "half.png");
    EXPECT_GE(psnrOver(io::readPng(dir / "fade" / frameName(2)), half), 60.0);
    const io::Image first = io::readPng(dir / "fade" / frameName(0));
    EXPECT_LT(test::coverage(first), 0.001) << "the only tags shown start transparent";
}

TEST(MovieCliTest, AnnotationsAreOnEveryFrameAsRenderBurnsThemIn)
{
    const fs::path dir = test::scratchDir("movie-annotate");
    const std::string scene = std::string(kScene) + " --annotate on";
    const CliRun run =
        runVolclip(dir, "movie " + scene + " --duration 0.1 --fps 20 --quiet --output a/");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const io::Image annotated = rendered(dir, scene + " --azimuth 180", "annotated.png");
    EXPECT_GE(psnrOver(io::readPng(dir / "a" / frameName(1)), annotated), 60.0);
    EXPECT_LT(psnrOver(io::readPng(dir / "a" / frameName(1)),
                       rendered(dir, std::string(kScene) + " --azimuth 180", "bare.png")),
              40.0)
        << "the annotations are there";
}

TEST(MovieCliTest, BadMoviesAreOneLineExit2AndLeaveNoFile)
{
    const fs::path dir = test::scratchDir("movie-bad");
    std::ofstream(dir / "backwards.json") << R"([{"t": 1}, {"t": 0.5}])";
    std::ofstream(dir / "nan.json") << R"([{"t": 0, "camera": {"azimuth": NaN}}])";
    std::ofstream(dir / "afile") << "x";
    std::ofstream(dir / "tagged.json") << R"([{"t": 0, "tag_opacity": 0.5}])";
    std::ofstream(dir / "backwards-preset.json")
        << R"({"volclip_preset": 1, "movie": {"keyframes": [{"t": 1}, {"t": 0.5}]}})";
    const std::set<std::string> before = namesIn(dir);
    const std::string movie = "movie --quiet ";
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--output nowhere/m.mp4", "--output nowhere/m.mp4: folder nowhere does not exist"},
        {"--output afile/m.mp4", "--output afile/m.mp4: afile is not a folder"},
        {"--output /proc/m.mp4", "--output /proc/m.mp4: cannot write there"},
        {"--output m.mkv", "--output m.mkv: expected FILE.mp4 (H.264), FILE.avi (MJPEG) or a "
                           "folder DIR/ (PNG frames)"},
        {"--output afile/", "--output afile/: is a file, not a folder"},
        {"--size 33x32 --output m.mp4", "--output m.mp4: H.264 needs an even width and height"},
        {"--keyframes backwards.json --output m.mp4",
         "backwards.json: keyframes[1].t: 0.5 s: keyframe times must increase"},
        {"--keyframes nan.json --output m.mp4", "nan.json: keyframes hold NaN or Infinity"},
        {"--keyframes absent.json --output m.mp4", "absent.json"},
        {"--keyframes tagged.json --output m.mp4",
         "tagged.json: keyframes[0].tag_opacity: the scene has no tags"},
        {"--preset backwards-preset.json --output m.mp4",
         "backwards-preset.json: movie.keyframes[1].t: 0.5 s: keyframe times must increase"},
        {"--sweep-clip-plane 0,0,0,1,0,0 --sweep-range 5:5 --output m.mp4",
         "--sweep-range: from 5 to 5 mm is empty"},
        {"--sweep-clip-plane 0,0,0,1,0,0 --output m.mp4", "--sweep-clip-plane needs --sweep-range"},
        {"--sweep-range 1:2 --output m.mp4", "--sweep-range needs --sweep-clip-plane"},
        {"--sweep-clip-plane 0,0,0,1,0,0 --sweep-range 1-2 --output m.mp4",
         "--sweep-range 1-2: expected A:B"},
        {"--duration 0 --output m.mp4", "--duration"},
        {"--fps 0 --output m.mp4", "--fps"},
        {"--fade-in-tags --output m.mp4", "--fade-in-tags: the scene has no tags"},
    };
    for (const auto& [arguments, message] : cases) {
        SCOPED_TRACE(arguments);
        const CliRun run = runVolclip(dir, movie + arguments);
        EXPECT_EQ(run.exitCode, 2) << run.err;
        EXPECT_NE(run.err.find(message), std::string::npos) << run.err;
        EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
        EXPECT_EQ(namesIn(dir), before) << "nothing written, no temporary left";
    }
}

} // namespace

namespace {

#define VOLCLIP_REQUIRE_XVFB()                                                                     \
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,                       \
                    "xvfb-run (Debian package xvfb)")

nlohmann::json readJson(const fs::path& path)
{
    return nlohmann::json::parse(test::readText(path));
}

TEST(MovieCliTest, TheViewersMovieIsTheCommandLinesAndCanBeCancelled)
{
    VOLCLIP_REQUIRE_XVFB();
    const fs::path dir = test::scratchDir("movie-viewer");
    std::ofstream(dir / "s.txt") << R"(movie-size 96x96
movie-mode turntable 90
movie-length 0.3 10
scrub 0.2
scrub 0.2
movie-state scrubbed-turn.json
movie turn/
reset
keyframe 0
orbit 60 0
keyframe 1
movie-state keys.json
movie-length 1 4
scrub 0.5
movie-state scrubbed.json
movie keyed/
movie-start long.mp4 60
movie-cancel
movie-wait
movie-state cancelled.json
save-preset saved.json
quit
)";
    const CliRun run = runVolclip(dir, "view --size 128x128 --annotate off --script s.txt",
                                  "xvfb-run -a -s '-screen 0 1280x800x24'");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_NE(run.out.find("turn/\n"), std::string::npos) << run.out;
    // The turntable: 3 frames of 30 degrees, each what `volclip render` makes.
    EXPECT_EQ(namesIn(dir / "turn"),
              (std::set<std::string>{"frame-00000.png", "frame-00001.png", "frame-00002.png"}));
    const io::Image turned = rendered(dir, "--size 96x96 --azimuth 30", "turned.png");
    EXPECT_GE(psnrOver(io::readPng(dir / "turn" / frameName(1)), turned), 60.0);
    // The preview shows a frame of the movie from where it starts, however often it is moved
    // there, and the movie starts there too (frame 1 above is at 30 degrees, not 90).
    EXPECT_DOUBLE_EQ(readJson(dir / "scrubbed-turn.json")["camera"]["azimuth"].get<double>(), 60.0);
    // Keyframes of the camera as it was, and the scrub slider between them.
    const nlohmann::json keys = readJson(dir / "keys.json");
    EXPECT_EQ(keys["mode"], "keyframes");
    ASSERT_EQ(keys["keyframes"].size(), 2u) << keys.dump();
    const double first = keys["keyframes"][0]["azimuth"].get<double>();
    const double second = keys["keyframes"][1]["azimuth"].get<double>();
    EXPECT_DOUBLE_EQ(first, 0.0);
    EXPECT_GT(std::abs(second - first), 5.0) << "the orbit turned the camera";
    const nlohmann::json scrubbed = readJson(dir / "scrubbed.json");
    EXPECT_NEAR(scrubbed["camera"]["azimuth"].get<double>(), 0.5 * (first + second), 0.5)
        << "half way between the two keyframes (two keyframes: a straight line)";
    // The keyframed movie: 4 frames, the first the first keyframe's view.
    EXPECT_EQ(namesIn(dir / "keyed").size(), 4u);
    const io::Image front = rendered(dir, "--size 96x96", "front.png");
    EXPECT_GE(psnrOver(io::readPng(dir / "keyed" / frameName(0)), front), 60.0);
    // Cancelled: nothing of it left.
    const nlohmann::json cancelled = readJson(dir / "cancelled.json");
    EXPECT_EQ(cancelled["outcome"], "cancelled") << cancelled.dump();
    EXPECT_FALSE(cancelled["running"].get<bool>());
    for (const std::string& name : namesIn(dir))
        EXPECT_EQ(name.find("long"), std::string::npos) << name;
    // The movie is the scene's: saved in the preset, which `volclip movie` takes.
    const nlohmann::json saved = readJson(dir / "saved.json");
    EXPECT_EQ(saved["movie"]["keyframes"].size(), 2u) << saved.dump();
    const CliRun again =
        runVolclip(dir, "movie --preset saved.json --size 96x96 --quiet --output again/");
    ASSERT_EQ(again.exitCode, 0) << again.err;
    EXPECT_GE(psnrOver(io::readPng(dir / "again" / frameName(2)),
                       io::readPng(dir / "keyed" / frameName(2))),
              60.0);
}

} // namespace
