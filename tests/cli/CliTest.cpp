#include "CliRun.h"
#include "DicomWriter.h"
#include "ImageCompare.h"
#include "Tolerances.h"
#include "TestData.h"

#include "volclip/io/Image.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;

namespace {

using test::CliRun;
using test::readText;
using test::runVolclip;

bool contains(const std::string& text, const std::string& part)
{
    return text.find(part) != std::string::npos;
}

/// One line on stderr, exit code 2.
void expectCleanError(const CliRun& run, const std::string& mention)
{
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_TRUE(contains(run.err, mention)) << "stderr: " << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
}

} // namespace

TEST(CliTest, MissingVolumeIsExit2AndWritesNothing)
{
    const fs::path dir = test::scratchDir("cli-missing");
    const CliRun run = runVolclip(dir, "render --volume nothere.nii.gz --output out.png");
    expectCleanError(run, "nothere.nii.gz");
    EXPECT_FALSE(fs::exists(dir / "out.png"));
}

TEST(CliTest, TruncatedVolumeIsExit2AndWritesNothing)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("cli-truncated");
    {
        std::ifstream in(ch2, std::ios::binary);
        std::string bytes((std::istreambuf_iterator<char>(in)), {});
        std::ofstream(dir / "cut.nii.gz", std::ios::binary)
            .write(bytes.data(), long(bytes.size() / 2));
    }
    const CliRun run = runVolclip(dir, "render --volume cut.nii.gz --output out.png");
    expectCleanError(run, "cut.nii.gz");
    EXPECT_FALSE(fs::exists(dir / "out.png"));
    const CliRun info = runVolclip(dir, "info cut.nii.gz");
    expectCleanError(info, "cut.nii.gz");
}

TEST(CliTest, GarbageFileIsExit2)
{
    const fs::path dir = test::scratchDir("cli-garbage");
    std::ofstream(dir / "junk.nii") << "this is not a NIfTI header at all";
    expectCleanError(runVolclip(dir, "info junk.nii"), "junk.nii");
    std::ofstream(dir / "picture.jpg") << "jpeg";
    expectCleanError(runVolclip(dir, "info picture.jpg"), "picture.jpg");
}

TEST(CliTest, BadFlagsAreExit2WithTheFlagNamed)
{
    const fs::path dir = test::scratchDir("cli-flags");
    expectCleanError(runVolclip(dir, "render --output a.png --frobnicate 3"), "--frobnicate");
    expectCleanError(runVolclip(dir, "render --output a.png --size 12"), "--size");
    expectCleanError(runVolclip(dir, "render --output a.png --size 0x100"), "--size");
    expectCleanError(runVolclip(dir, "render --output a.png --tf ct-lung"), "--tf");
    expectCleanError(runVolclip(dir, "render --output a.png --shading maybe"), "--shading");
    expectCleanError(runVolclip(dir, "render --output a.png --step -1"), "--step");
    expectCleanError(runVolclip(dir, "render --output a.png --background 1,2"), "--background");
    expectCleanError(runVolclip(dir, "render --output a.png --background '#12345z'"),
                     "--background");
    expectCleanError(runVolclip(dir, "render --output a.png --view-up 0,2,0"), "--view-up");
    expectCleanError(runVolclip(dir, "render --output a.jpg"), "a.jpg");
    expectCleanError(runVolclip(dir, "render --output nofolder/a.png"), "nofolder");
    expectCleanError(runVolclip(dir, "frobnicate"), "frobnicate");
    EXPECT_FALSE(fs::exists(dir / "a.png"));
}

TEST(CliTest, EverySubcommandPrintsHelp)
{
    const fs::path dir = test::scratchDir("cli-help");
    for (const std::string command :
         {"info", "render", "mesh", "voxelize", "export", "demo", "bench", "view"}) {
        const CliRun run = runVolclip(dir, command + " --help");
        EXPECT_EQ(run.exitCode, 0) << command;
        EXPECT_TRUE(contains(run.out, "Usage")) << command << ": " << run.out;
    }
}

TEST(CliTest, InfoJsonGivesTheGridOfColin27)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("cli-info");
    const CliRun run = runVolclip(dir, "info --json " + ch2.string());
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto json = nlohmann::json::parse(run.out);
    EXPECT_EQ(json["dims"], nlohmann::json({181, 217, 181}));
    EXPECT_EQ(json["spacing"][0].get<double>(), 1.0);
    ASSERT_EQ(json["world_from_voxel"].size(), 16u);
    EXPECT_EQ(json["world_from_voxel"][3].get<double>(), -90.0);
    EXPECT_EQ(json["type"], "uint8");
    EXPECT_GT(json["range"][1].get<double>(), json["range"][0].get<double>());
}

TEST(CliTest, InfoCountsAalLabelsAndNamesThem)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-info-aal");
    const CliRun json = runVolclip(dir, "info --json " + aal.string());
    ASSERT_EQ(json.exitCode, 0) << json.err;
    EXPECT_EQ(nlohmann::json::parse(json.out)["labels"], 116);
    const CliRun text = runVolclip(dir, "info " + aal.string());
    EXPECT_TRUE(contains(text.out, "Hippocampus_L")) << text.out;
}

TEST(CliTest, RenderWritesAHeadWithoutADisplay)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("cli-render");
    const CliRun run = runVolclip(dir, "render --volume " + ch2.string() +
                                           " --size 96x80 --azimuth 30 --background '#336699'"
                                           " --output head.png --stats stats.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const io::Image image = io::readPng(dir / "head.png");
    EXPECT_EQ(image.width, 96);
    EXPECT_EQ(image.height, 80);
    EXPECT_EQ(int(image.pixel(0, 0)[2]), 0x99) << "the corner shows the background";
    // The camera frames the whole 181x217x181 box, so the head covers about a fifth.
    EXPECT_GT(test::coverage(image), 0.15) << "a head fills a good part of the frame";
    const auto stats = nlohmann::json::parse(readText(dir / "stats.json"));
    EXPECT_EQ(stats["size"], nlohmann::json({96, 80}));
    EXPECT_GT(stats["render_s"].get<double>(), 0.0);
    EXPECT_NEAR(stats["background"][2].get<double>(), 0.6, 1e-6);
}

TEST(CliTest, ReferenceRendererAgreesWithTheGpuThroughTheCli)
{
    const fs::path dir = test::scratchDir("cli-reference");
    const std::string scene = "render --size 64x64 --azimuth 20 --elevation 10 ";
    ASSERT_EQ(runVolclip(dir, scene + "--output gpu.png").exitCode, 0);
    ASSERT_EQ(runVolclip(dir, scene + "--renderer reference --output cpu.png").exitCode, 0);
    const io::Image gpu = io::readPng(dir / "gpu.png");
    const io::Image cpu = io::readPng(dir / "cpu.png");
    EXPECT_GT(test::coverage(cpu), 0.2);
    VOLCLIP_EXPECT_IMAGES_CLOSE("cli-gpu-vs-reference", gpu, cpu, test::kRoundingOnly);
}

TEST(CliTest, DemoWithoutDisplayWritesPictures)
{
    const fs::path dir = test::scratchDir("cli-demo");
    const CliRun run = runVolclip(dir, "demo");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    std::istringstream lines(run.out);
    std::string line;
    int pictures = 0;
    int presets = 0;
    while (std::getline(lines, line)) {
        const io::Image image = io::readPng(dir / line);
        // A preset may show a small structure alone (the hippocampi probed out).
        const bool preset = contains(line, "preset-");
        EXPECT_GT(test::coverage(image), preset ? 0.01 : 0.1) << line;
        ++pictures;
        presets += preset;
    }
    EXPECT_GE(pictures, 4);
    if (fs::exists(test::kMricronTemplates / "aal.nii.gz")) {
        EXPECT_GE(presets, 4);
    }
    EXPECT_TRUE(fs::exists(dir / "out"));
}

TEST(CliTest, BenchHasATagRowWithoutALabelMapOfItsOwn)
{
    // bench tags AAL (or the phantom's labels) when --labels is not given, as render cannot.
    const fs::path dir = test::scratchDir("cli-bench-tags");
    const CliRun run =
        runVolclip(dir, "bench --tags on --frames 1 --size 32x32 --no-vtk --json bench.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto json = nlohmann::json::parse(readText(dir / "bench.json"));
    ASSERT_EQ(json["rows"].size(), 2u);
    EXPECT_EQ(json["rows"][1]["scene"].get<std::string>().rfind("tags-", 0), 0u)
        << json["rows"][1]["scene"];
    expectCleanError(runVolclip(dir, "render --tags on --size 32x32 --output t.png"), "--labels");
}

TEST(CliTest, BenchWritesItsJsonTable)
{
    const fs::path dir = test::scratchDir("cli-bench");
    const CliRun run = runVolclip(dir, "bench --frames 2 --size 48x48 --no-vtk --json bench.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto json = nlohmann::json::parse(readText(dir / "bench.json"));
    ASSERT_EQ(json["rows"].size(), 1u);
    EXPECT_EQ(json["rows"][0]["scene"], "no-clip");
    EXPECT_EQ(json["rows"][0]["renderer"], "volclip");
    EXPECT_GT(json["rows"][0]["fps"].get<double>(), 0.0);
    EXPECT_FALSE(json["machine"]["gl_renderer"].get<std::string>().empty());
}

TEST(CliTest, BenchTable1HasThePapersRowsForBothCompositors)
{
    // The paper's sizes are 512^2 and 1024^2; --size picks one smaller, to keep the test short.
    const fs::path dir = test::scratchDir("cli-bench-table1");
    const CliRun run = runVolclip(dir, "bench --table1 --size 64x64 --frames 1 --json t1.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_TRUE(contains(run.out, "resampled to 256 x 256 x 256")) << run.out;
    const auto json = nlohmann::json::parse(readText(dir / "t1.json"));
    ASSERT_EQ(json["rows"].size(), 14u);
    std::map<std::string, int> rows;
    for (const auto& row : json["rows"]) {
        rows[row["compositor"].get<std::string>() + " " + row["scene"].get<std::string>()] += 1;
        EXPECT_GT(row["fps"].get<double>(), 0.0) << row.dump();
        EXPECT_EQ(row["size"][0], 64) << row.dump();
        if (row["scene"] != "no-clip") {
            EXPECT_GT(row["ratio"].get<double>(), 0.0) << row.dump();
            EXPECT_GT(row["build_s"].get<double>(), 0.0) << row.dump(); // pipeline timing
            // The hippocampi cover part of the picture: only there runs the clip program.
            EXPECT_GT(row["clip_pixels"].get<double>(), 0.0) << row.dump();
            EXPECT_LT(row["clip_pixels"].get<double>(), 0.8) << row.dump();
        }
    }
    for (const char* compositor : {"slices", "raycast"})
        for (const char* scene : {"no-clip", "voxel-binary-cut", "depth-pair-probe",
                                  "depth-pair-cut", "depth-peel-cut"})
            EXPECT_EQ(rows[std::string(compositor) + " " + scene], 1) << compositor << " " << scene;
    expectCleanError(
        runVolclip(dir, "render --compositor slices --renderer reference --output a.png"),
        "--compositor slices");
}

TEST(CliTest, BenchVsVtkRendersEachSceneBothWays)
{
    VOLCLIP_REQUIRE(std::system("command -v Xvfb >/dev/null 2>&1") == 0,
                    "Xvfb (Debian package xvfb)");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-bench-vs-vtk");
    fs::create_directories(dir / "frames");
    const CliRun run = runVolclip(
        dir, "bench --vs-vtk --frames 1 --size 64x64 --json vs.json --save-frames frames");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const auto json = nlohmann::json::parse(readText(dir / "vs.json"));
    std::set<std::string> scenes;
    for (const auto& row : json["rows"]) scenes.insert(row["scene"].get<std::string>());
    for (const char* scene :
         {"no-clip", "vtk-no-clip", "clip-plane", "vtk-clip-plane", "tags-116", "vtk-tags-116"})
        EXPECT_TRUE(scenes.count(scene)) << scene;
    ASSERT_EQ(json["vs_vtk"].size(), 3u);
    for (const auto& row : json["vs_vtk"]) {
        EXPECT_GT(row["ratio"].get<double>(), 0.0) << row.dump();
        EXPECT_NEAR(row["ratio"].get<double>(),
                    row["volclip_fps"].get<double>() / row["vtk_fps"].get<double>(), 1e-9);
    }
    // Both cut the same half away: from the front, the patient's right (the picture's left).
    const auto covered = [](const io::Image& image, int x0, int x1) {
        int count = 0;
        for (int y = 0; y < image.height; ++y)
            for (int x = x0; x < x1; ++x) {
                const std::uint8_t* p = image.pixel(x, y);
                count += std::max({p[0], p[1], p[2]}) > 16;
            }
        return double(count) / double((x1 - x0) * image.height);
    };
    for (const char* frame :
         {"volclip-clip-plane-last-frame.png", "vtk-clip-plane-last-frame.png"}) {
        const io::Image image = io::readPng(dir / "frames" / frame);
        EXPECT_LT(covered(image, 0, 28), 0.01) << frame;
        EXPECT_GT(covered(image, 34, 64), 0.15) << frame; // the kept half of the head
    }
}

TEST(CliTest, ViewerOpensAWindowUnderXvfbAndSavesAScreenshot)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    const fs::path dir = test::scratchDir("cli-view");
    const CliRun run =
        runVolclip(dir, "view --size 96x96 --frames 3 --annotate off --screenshot shot.png",
                   "xvfb-run -a -s '-screen 0 640x480x24'");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const io::Image image = io::readPng(dir / "shot.png");
    EXPECT_EQ(image.width, 96);
    EXPECT_GT(test::coverage(image), 0.1);
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    // The viewer loads a preset and saves the scene as one on quit; it renders the same.
    const CliRun presetRun =
        runVolclip(dir,
                   "view --preset left-hemisphere-cut --size 64x64 --frames 2 "
                   "--azimuth 75 --screenshot viewed.png --save-preset viewed.json",
                   "xvfb-run -a -s '-screen 0 640x480x24'");
    ASSERT_EQ(presetRun.exitCode, 0) << presetRun.err;
    const auto saved = nlohmann::json::parse(readText(dir / "viewed.json"));
    EXPECT_EQ(saved["camera"]["azimuth"], 75.0);
    EXPECT_EQ(saved["clip"]["objects"][0]["shape"], "box:-120,-160,-100,0,120,140");
    // The viewer's screenshots carry its annotations (on by default), as render --annotate on.
    ASSERT_EQ(
        runVolclip(dir, "render --preset viewed.json --annotate on --output rendered.png").exitCode,
        0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("viewer-preset", io::readPng(dir / "viewed.png"),
                                io::readPng(dir / "rendered.png"), test::kSameScene);
}

TEST(CliTest, AScriptedViewerSessionUnderXvfbSwitchesDragsAndSavesScreenshots)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-view-script");
    std::ofstream(dir / "session.txt") << "# a clinician's session, as the viewer's own actions\n"
                                          "frames 2\n"
                                          "screenshot 1-peel.png\n"
                                          "technique voxel-distance\n"
                                          "screenshot 2-voxel.png\n"
                                          "drag-clip 60 0   # Ctrl+left drag in the 3D view\n"
                                          "screenshot 3-dragged.png\n"
                                          "preset hippocampi-probe\n"
                                          "screenshot 4-hippocampi.png 2\n"
                                          "view left\n"
                                          "screenshot 5-left.png\n"
                                          "window-screenshot window.png\n"
                                          "quit\n";
    const std::string display = "xvfb-run -a -s '-screen 0 1280x800x24'";
    const CliRun run = runVolclip(
        dir, "view --preset left-hemisphere-cut --size 200x200 --annotate off --script session.txt",
        display);
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_FALSE(contains(run.err, "warning")) << run.err;
    std::map<std::string, io::Image> shots;
    for (const std::string name : {"1-peel", "2-voxel", "3-dragged", "4-hippocampi", "5-left"}) {
        ASSERT_TRUE(fs::exists(dir / (name + ".png"))) << name;
        shots[name] = io::readPng(dir / (name + ".png"));
        // Each shows the volume (the probed hippocampi cover about 2 % of the picture), and
        // carries the scene it shows.
        EXPECT_GT(test::coverage(shots[name]), 0.01) << name;
        const auto sidecar = nlohmann::json::parse(readText(dir / (name + ".json")));
        EXPECT_EQ(sidecar["image"], name + ".png");
        EXPECT_TRUE(sidecar["scene"].contains("clip")) << name;
    }
    EXPECT_EQ(shots["1-peel"].width, 200);
    EXPECT_EQ(shots["4-hippocampi"].width, 400); // resolution multiplier 2
    const auto scene = [&](const std::string& name) {
        return nlohmann::json::parse(readText(dir / (name + ".json")))["scene"];
    };
    EXPECT_EQ(scene("1-peel")["clip"]["technique"], "depth-peel");
    EXPECT_EQ(scene("2-voxel")["clip"]["technique"], "voxel-distance");
    // Another technique cuts the same box: the same pixels covered, and nearly the same picture
    // (the distance field lights the cut face with its own gradient and rounds the box's
    // edges). Measured: overlap 0.993; max delta 117, 0.73 % of the object's pixels off by more
    // than 24, 34.1 dB.
    EXPECT_GT(test::coverageOverlap(shots["2-voxel"], shots["1-peel"]), 0.97);
    VOLCLIP_EXPECT_IMAGES_CLOSE(
        "viewer-script-technique", shots["2-voxel"], shots["1-peel"],
        {.maxChannelDelta = 160, .maxFailingFraction = 0.015, .minPsnrDb = 31.0, .pixelDelta = 24});
    // The drag moved the cut: the picture and the clip translation change.
    EXPECT_GT(test::compareImages(shots["3-dragged"], shots["2-voxel"], 16).failingFraction,
              0.5); // measured 0.79
    EXPECT_NE(scene("3-dragged")["clip"]["transform"]["translate"],
              scene("2-voxel")["clip"]["transform"]["translate"]);
    // The preset replaced the scene; the standard view turned the camera.
    EXPECT_EQ(scene("4-hippocampi")["clip"]["mode"], "probe");
    const io::Image hippocampiAtOne = io::readPng(dir / "4-hippocampi.png");
    EXPECT_LT(test::coverage(hippocampiAtOne), test::coverage(shots["3-dragged"]));
    EXPECT_EQ(scene("5-left")["camera"]["azimuth"], 90.0);
    // The window shows the panels and the views around the 3D view.
    const io::Image window = io::readPng(dir / "window.png");
    EXPECT_GT(window.width, 200 + 300);
    EXPECT_GT(test::coverage(window), 0.2);

    // A bad script is refused before any window opens: file, line and what is wrong.
    std::ofstream(dir / "bad.txt") << "frames 1\ntechnique\n";
    expectCleanError(runVolclip(dir, "view --script bad.txt"),
                     "bad.txt:2: technique: expected 1 values, got 0");
    std::ofstream(dir / "bad2.txt") << "fly-to 3\n";
    expectCleanError(runVolclip(dir, "view --script bad2.txt"),
                     "bad2.txt:1: unknown action 'fly-to'");
    // An action the session refuses names its line, and exits 2.
    std::ofstream(dir / "bad3.txt") << "frames 1\ntechnique voxel-magic\nscreenshot never.png\n";
    const CliRun refused = runVolclip(dir, "view --size 64x64 --script bad3.txt", display);
    EXPECT_EQ(refused.exitCode, 2) << refused.err;
    EXPECT_TRUE(contains(refused.err, "bad3.txt:2:")) << refused.err;
    EXPECT_FALSE(fs::exists(dir / "never.png"));
}

TEST(CliTest, TheViewerAnswersRealMouseAndKeysUnderXvfb)
{
    VOLCLIP_REQUIRE(
        std::string(VOLCLIP_XINPUT) != "",
        "tests/volclip-xinput, built when CMake finds XTest (Debian package libxtst-dev)");
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    const fs::path dir = test::scratchDir("cli-view-input");
    // Window: the panel (360 px), the 3D view (200 x 360) from x = 360, the slices (120 px)
    // from x = 560, axial on top. A user drags the 3D view, clicks the axial slice, saves a
    // screenshot (S) and a preset (P), and quits (Q). The first event waits 8 s after the window
    // appears: with 3 s, a run that started beside other tests on 2 cores had its drag land
    // before the viewer's first frame had laid the window out, and it moved a panel slider.
    std::ofstream(dir / "session.sh")
        << "timeout 300 '" VOLCLIP_BINARY
           "' view --size 200x200 --azimuth 0 --annotate off >viewer.out 2>viewer.err &\n"
           "viewer=$!\n"
           "'" VOLCLIP_XINPUT
           "' wait-window volclip 120 sleep 8000 drag 400 180 480 180 1 8 sleep 3000 "
           "click 590 30 1 sleep 1500 key s sleep 3000 key p sleep 1500 key q >xinput.out 2>&1\n"
           "injected=$?\n"
           "if [ $injected -ne 0 ]; then kill $viewer; fi\n"
           "wait $viewer\n"
           "echo \"$? $injected\" >codes.txt\n";
    const std::string command =
        "cd '" + dir.string() +
        "' && env -u DISPLAY xvfb-run -a -s '-screen 0 1280x800x24' sh session.sh";
    ASSERT_EQ(std::system(command.c_str()), 0);
    EXPECT_EQ(readText(dir / "codes.txt"), "0 0\n")
        << readText(dir / "viewer.err") << readText(dir / "xinput.out");
    // The drag orbited the camera: half a degree per pixel, 80 px to the right, -40 degrees.
    ASSERT_TRUE(fs::exists(dir / "volclip-preset-1.json")) << readText(dir / "viewer.err");
    const auto preset = nlohmann::json::parse(readText(dir / "volclip-preset-1.json"));
    // (ImGui reads the cursor once a frame: on a machine slow enough that the last step lands
    // in the release's frame, that step's 5 degrees are not applied, hence the range.)
    EXPECT_GE(preset["camera"]["azimuth"].get<double>(), -41.0) << preset["camera"].dump();
    EXPECT_LE(preset["camera"]["azimuth"].get<double>(), -30.0) << preset["camera"].dump();
    // The screenshot shows the orbited volume; its sidecar says so.
    ASSERT_TRUE(fs::exists(dir / "volclip-screenshot-1.png"));
    EXPECT_GT(test::coverage(io::readPng(dir / "volclip-screenshot-1.png")), 0.05);
    const auto sidecar = nlohmann::json::parse(readText(dir / "volclip-screenshot-1.json"));
    EXPECT_EQ(sidecar["scene"]["camera"]["azimuth"], preset["camera"]["azimuth"]);
    // The click near the axial slice's top-left corner moved the crosshair there: radiological
    // orientation puts the patient's right (+x) on the left and anterior (+y) on top.
    const auto crosshair = sidecar["crosshair_mm"];
    EXPECT_GT(crosshair[0].get<double>(), 20.0) << crosshair.dump();
    EXPECT_GT(crosshair[1].get<double>(), 20.0) << crosshair.dump();
}

TEST(CliTest, MeshOfTheHippocampiIsClosedAndMatchesTheVoxelVolume)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-mesh");
    const CliRun run =
        runVolclip(dir, "mesh --labels " + aal.string() +
                            " --names Hippocampus_L,Hippocampus_R --output hippo.stl");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_TRUE(contains(run.out, "closed      yes")) << run.out;
    EXPECT_TRUE(contains(run.out, "manifold    yes")) << run.out;
    EXPECT_TRUE(contains(run.out, "components  2")) << run.out;
    EXPECT_GT(fs::file_size(dir / "hippo.stl"), 10000u);
}

TEST(CliTest, MeshAndVoxelizeRejectBadSelections)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(inia, "inia19-t1-brain.nii.gz");
    const fs::path dir = test::scratchDir("cli-mesh-bad");
    expectCleanError(runVolclip(dir, "mesh --labels " + aal.string() + " --ids 500 --output a.stl"),
                     "500 not present");
    expectCleanError(runVolclip(dir, "mesh --labels " + aal.string() + " --output a.stl"), "--ids");
    expectCleanError(runVolclip(dir, "mesh --labels " + aal.string() + " --ids 3-1 --output a.stl"),
                     "--ids");
    expectCleanError(
        runVolclip(dir, "mesh --labels " + aal.string() + " --names Hipocampus_L --output a.stl"),
        "Hippocampus_L");
    // A float MR image is no label map.
    expectCleanError(runVolclip(dir, "mesh --labels " + inia.string() + " --ids 1 --output a.stl"),
                     "inia19-t1-brain.nii.gz");
    expectCleanError(runVolclip(dir, "mesh --labels " + aal.string() + " --ids 37 --output a.vtk"),
                     "a.vtk");
    expectCleanError(runVolclip(dir, "voxelize --labels " + aal.string() + " --ids 999 --like " +
                                         ch2.string() + " --output f.nii.gz"),
                     "999");
    expectCleanError(runVolclip(dir, "voxelize --mesh missing.stl --like " + ch2.string() +
                                         " --output f.nii.gz"),
                     "missing.stl");
    EXPECT_FALSE(fs::exists(dir / "a.stl"));
    EXPECT_FALSE(fs::exists(dir / "f.nii.gz"));
}

TEST(CliTest, VoxelizeWritesADistanceFieldOnTheVolumeGrid)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("cli-voxelize");
    const CliRun mesh =
        runVolclip(dir, "mesh --labels " + aal.string() + " --ids 37 --output h.ply");
    ASSERT_EQ(mesh.exitCode, 0) << mesh.err;
    for (const std::string& source :
         {std::string("--mesh h.ply"), "--labels " + aal.string() + " --ids 37"}) {
        const CliRun run = runVolclip(dir, "voxelize " + source + " --like " + ch2.string() +
                                               " --output field.nii.gz");
        ASSERT_EQ(run.exitCode, 0) << run.err;
        const CliRun info = runVolclip(dir, "info --json field.nii.gz");
        ASSERT_EQ(info.exitCode, 0) << info.err;
        const auto json = nlohmann::json::parse(info.out);
        EXPECT_EQ(json["dims"], nlohmann::json({181, 217, 181})) << source;
        EXPECT_EQ(json["world_from_voxel"][3].get<double>(), -90.0) << source;
        EXPECT_EQ(json["range"], nlohmann::json({0, 255})) << source;
    }
    const CliRun coarse = runVolclip(dir, "voxelize --mesh h.ply --like " + ch2.string() +
                                              " --resolution 64 --kind binary --output b.nii");
    ASSERT_EQ(coarse.exitCode, 0) << coarse.err;
    const auto json = nlohmann::json::parse(runVolclip(dir, "info --json b.nii").out);
    EXPECT_EQ(json["dims"][1], 64) << "the longest side (217 mm) gets 64 voxels";
}

TEST(CliTest, ClipFlagsRejectBadInputAndWarnAboutMisplacedObjects)
{
    const fs::path dir = test::scratchDir("cli-clip-bad");
    std::ofstream(dir / "open.obj") << "v 0 0 0\nv 10 0 0\nv 0 10 0\nf 1 2 3\n";
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-mesh open.obj --output a.png"),
                     "not closed");
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-labels 37 --output a.png"),
                     "--labels");
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-shape sphere:1,2 --output a.png"),
                     "--clip-shape");
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-shape sphere:0,0,0,9 "
                                     "--clip-technique depth-magic --output a.png"),
                     "--clip-technique");
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-shape sphere:0,0,0,9 "
                                     "--clip-translate 1,2 --output a.png"),
                     "--clip-translate");
    // Without a clip object too.
    expectCleanError(runVolclip(dir, "render --size 32x32 --clip-rotate 0,x,0 --output a.png"),
                     "--clip-rotate");
    EXPECT_FALSE(fs::exists(dir / "a.png"));
    const CliRun outside = runVolclip(dir, "render --size 32x32 --clip-shape sphere:900,900,900,5 "
                                           "--output far.png");
    EXPECT_EQ(outside.exitCode, 0) << outside.err;
    EXPECT_TRUE(contains(outside.err, "lies outside the volume")) << outside.err;
    EXPECT_TRUE(fs::exists(dir / "far.png"));
}

TEST(CliTest, ProbingTheHippocampiShowsOnlyThem)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-clip-probe");
    expectCleanError(
        runVolclip(dir, "render --labels " + aal.string() + " --clip-labels 500 --output p.png"),
        "500 not present");
    const std::string scene = "render --size 96x96 --azimuth 60 --elevation 20 ";
    ASSERT_EQ(runVolclip(dir, scene + "--output head.png").exitCode, 0);
    for (const std::string technique : {"depth-peel", "voxel-distance"}) {
        const CliRun run =
            runVolclip(dir, scene + "--labels " + aal.string() +
                                " --clip-labels 37,38 --clip-mode probe "
                                "--clip-technique " +
                                technique + " --output probe.png --stats probe.json");
        ASSERT_EQ(run.exitCode, 0) << run.err;
        const double head = test::coverage(io::readPng(dir / "head.png"));
        const double probe = test::coverage(io::readPng(dir / "probe.png"));
        // Two hippocampi of about 7.5 cm^3 each in a head of about 1.5 l.
        EXPECT_GT(probe, 0.002) << technique;
        EXPECT_LT(probe, 0.1 * head) << technique;
        const auto stats = nlohmann::json::parse(readText(dir / "probe.json"));
        EXPECT_EQ(stats["clip"]["technique"], technique);
        EXPECT_EQ(stats["clip"]["mode"], "probe");
    }
}

TEST(CliTest, TagsColourTheLabelsOfAalAndOfInia19)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(inia, "inia19-NeuroMaps.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(iniaT1, "inia19-t1-brain.nii.gz");
    const fs::path dir = test::scratchDir("cli-tags");
    expectCleanError(runVolclip(dir, "render --size 32x32 --tags on --output t.png"), "--labels");
    expectCleanError(runVolclip(dir, "render --size 32x32 --tag-labels 37 --output t.png"),
                     "--tags on");
    expectCleanError(
        runVolclip(dir, "render --size 32x32 --labels " + aal.string() +
                            " --tags on --tag-labels 37 --tag-unclipped 38 --output t.png"),
        "not tagged");
    EXPECT_FALSE(fs::exists(dir / "t.png"));
    // The brain in AAL's colours, skin and everything untagged hidden.
    const std::string scene = "render --size 96x96 --azimuth 60 --elevation 20 --untagged hidden ";
    ASSERT_EQ(runVolclip(dir, scene + "--output head.png").exitCode, 0);
    const CliRun aalRun =
        runVolclip(dir, scene + "--labels " + aal.string() + " --tags on --output aal.png");
    ASSERT_EQ(aalRun.exitCode, 0) << aalRun.err;
    const io::Image head = io::readPng(dir / "head.png");
    const io::Image brain = io::readPng(dir / "aal.png");
    EXPECT_GT(test::coverage(brain), 0.05);
    EXPECT_LT(test::coverage(brain), test::coverage(head));
    // inia19-NeuroMaps: 724 labels with IDs up to 1605 (VTK's label masks stop at 256).
    const CliRun iniaRun = runVolclip(dir, "render --size 96x96 --azimuth 60 --volume " +
                                               iniaT1.string() + " --labels " + inia.string() +
                                               " --tags on --untagged hidden --output inia.png "
                                               "--stats inia.json");
    ASSERT_EQ(iniaRun.exitCode, 0) << iniaRun.err;
    const io::Image monkey = io::readPng(dir / "inia.png");
    EXPECT_GT(test::coverage(monkey), 0.05);
    // Many distinct colours: the labels are told apart.
    std::set<std::uint32_t> colours;
    for (std::size_t p = 0; p < monkey.rgba.size(); p += 4)
        colours.insert(std::uint32_t(monkey.rgba[p] >> 4) << 8 |
                       std::uint32_t(monkey.rgba[p + 1] >> 4) << 4 |
                       std::uint32_t(monkey.rgba[p + 2] >> 4));
    EXPECT_GT(colours.size(), 100u);
    const auto stats = nlohmann::json::parse(readText(dir / "inia.json"));
    EXPECT_EQ(stats["tags"]["count"], 724);
}

namespace {

nlohmann::json readJson(const fs::path& path)
{
    return nlohmann::json::parse(readText(path));
}

void writeText(const fs::path& path, const std::string& text)
{
    std::ofstream(path) << text;
}

/// Pixels far more green or blue than red: no skin or brain tone of `mr-default` is, the
/// AAL colours of the deep grey matter are.
std::size_t greenOrBluePixels(const io::Image& image)
{
    std::size_t count = 0;
    for (std::size_t p = 0; p < image.rgba.size(); p += 4)
        count += std::max(image.rgba[p + 1], image.rgba[p + 2]) > image.rgba[p] + 40;
    return count;
}

double brightness(const io::Image& image)
{
    double sum = 0.0;
    for (std::size_t p = 0; p < image.rgba.size(); p += 4)
        sum += image.rgba[p] + image.rgba[p + 1] + image.rgba[p + 2];
    return sum;
}

} // namespace

TEST(CliTest, ShippedPresetsRenderWhatTheySay)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-presets");
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(VOLCLIP_PRESETS_DIR))
        if (entry.path().extension() == ".json") names.push_back(entry.path().stem().string());
    std::sort(names.begin(), names.end());
    ASSERT_GE(names.size(), 4u);
    for (const std::string& name : names) {
        SCOPED_TRACE(name);
        const nlohmann::json preset = readJson(fs::path(VOLCLIP_PRESETS_DIR) / (name + ".json"));
        EXPECT_EQ(preset["volclip_preset"], 1);
        EXPECT_TRUE(preset.contains("description"));
        // By name, as users call them; the size made small for the test.
        const CliRun run =
            runVolclip(dir, "render --preset " + name + " --size 96x96 --output " + name + ".png");
        ASSERT_EQ(run.exitCode, 0) << run.err;
        EXPECT_EQ(run.err, ""); // no warnings: every clip object lies in the volume
        // The same volume and camera without clip objects, tags or fading.
        nlohmann::json plain = preset;
        for (const char* key : {"clip", "tags", "fade"}) plain.erase(key);
        writeText(dir / "plain.json", plain.dump());
        ASSERT_EQ(
            runVolclip(dir, "render --preset plain.json --size 96x96 --output plain.png").exitCode,
            0);
        const io::Image image = io::readPng(dir / (name + ".png"));
        const io::Image reference = io::readPng(dir / "plain.png");
        EXPECT_EQ(image.width, 96);
        EXPECT_GT(test::coverage(image), 0.01);
        // Measured 5.9-12.1 dB over the four presets.
        EXPECT_LT(test::compareImages(image, reference, 8).psnrDb, 20.0)
            << "looks as without the preset";
        if (name == "hippocampi-probe") { // only the hippocampi are left
            EXPECT_LT(test::coverage(image), 0.3 * test::coverage(reference));
        } else if (name == "left-hemisphere-cut") { // the deep grey matter in atlas colours
            EXPECT_GT(greenOrBluePixels(image), 100u);
            EXPECT_GT(greenOrBluePixels(image), 10 * greenOrBluePixels(reference));
        } else if (name == "hippocampi-focus-context") { // the context fades
            EXPECT_LT(brightness(image), 0.7 * brightness(reference));
        }
    }
}

TEST(CliTest, RenderAnnotateBurnsInTheLegendOfTheTagsAndTheOrientationCube)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-annotate");
    const std::string flags = "render --preset left-hemisphere-cut --size 320x320 ";
    for (const std::string mode : {"default", "off", "on"}) {
        const std::string annotate = mode == "default" ? "" : "--annotate " + mode + " ";
        const CliRun run = runVolclip(dir, flags + annotate + "--output " + mode + ".png --stats " +
                                               mode + ".json");
        ASSERT_EQ(run.exitCode, 0) << mode << ": " << run.err;
    }
    const io::Image plain = io::readPng(dir / "default.png");
    const io::Image off = io::readPng(dir / "off.png");
    const io::Image on = io::readPng(dir / "on.png");
    EXPECT_EQ(plain.rgba, off.rgba) << "annotations are off by default";
    EXPECT_FALSE(readJson(dir / "off.json").contains("annotations"));

    // The legend names the tagged labels (71-78), as the atlas's own table names them.
    const CliRun info = runVolclip(dir, "info --json --labels " + aal.string());
    ASSERT_EQ(info.exitCode, 0) << info.err;
    const auto names = nlohmann::json::parse(info.out)["label_names"];
    std::vector<std::string> expected;
    for (int id = 71; id <= 78; ++id) expected.push_back(names[std::to_string(id)]);
    const auto annotations = readJson(dir / "on.json")["annotations"];
    std::vector<std::string> legend;
    for (const auto& entry : annotations["legend"]) legend.push_back(entry["name"]);
    EXPECT_EQ(legend, expected);
    EXPECT_EQ(annotations["corner_text"], nlohmann::json({"ch2.nii.gz"}));
    // Azimuth 60: the camera looks at the patient's left and front, and from above.
    EXPECT_EQ(annotations["orientation"], nlohmann::json({"L", "A", "S"}));

    // The pixels: the cube at the lower left, the legend at the lower right, the volume's name
    // at the top right; the middle of the picture untouched.
    const auto differing = [&](int x0, int y0, int x1, int y1) {
        int count = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x)
                for (int c = 0; c < 3; ++c) count += on.pixel(x, y)[c] != off.pixel(x, y)[c];
        return count;
    };
    EXPECT_GT(differing(0, 260, 80, 320), 500) << "no orientation cube";
    EXPECT_GT(differing(200, 180, 320, 320), 300) << "no legend";
    EXPECT_GT(differing(220, 0, 320, 24), 50) << "no corner text";
    EXPECT_EQ(differing(80, 40, 200, 180), 0) << "annotations over the volume's middle";
    // Each legend swatch is its tag's colour, in the row of its name.
    const int swatches = [&] {
        int found = 0;
        for (const auto& entry : annotations["legend"]) {
            const glm::ivec3 colour(entry["colour"][0], entry["colour"][1], entry["colour"][2]);
            for (int y = 180; y < 320; ++y)
                for (int x = 200; x < 320; ++x) {
                    const std::uint8_t* p = on.pixel(x, y);
                    if (glm::ivec3(p[0], p[1], p[2]) == colour) {
                        ++found;
                        y = 320;
                        break;
                    }
                }
        }
        return found;
    }();
    EXPECT_EQ(swatches, int(expected.size()));
    expectCleanError(runVolclip(dir, flags + "--annotate loud --output x.png"), "--annotate");
    EXPECT_FALSE(fs::exists(dir / "x.png"));
}

TEST(CliTest, ClipPlanesCutAndTravelThroughPresets)
{
    const fs::path dir = test::scratchDir("cli-clip-plane");
    // The demo volume (Colin27, or the phantom without mricron-data), centred near x = 0: the
    // right half cut away, seen from the front.
    ASSERT_EQ(runVolclip(dir, "render --size 96x96 --output whole.png").exitCode, 0);
    const CliRun run =
        runVolclip(dir, "render --size 96x96 --clip-plane 0,0,0,-1,0,0 --output cut.png "
                        "--save-preset cut.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const io::Image whole = io::readPng(dir / "whole.png");
    const io::Image cut = io::readPng(dir / "cut.png");
    const auto litIn = [](const io::Image& image, int x0, int x1) {
        int count = 0;
        for (int y = 0; y < image.height; ++y)
            for (int x = x0; x < x1; ++x) count += image.pixel(x, y)[0] > 16;
        return count;
    };
    // From the front the patient's right is the picture's left: gone; the left half stays.
    EXPECT_GT(litIn(whole, 0, 44), 500);
    EXPECT_EQ(litIn(cut, 0, 44), 0);
    EXPECT_EQ(litIn(cut, 52, 96), litIn(whole, 52, 96));
    const auto preset = nlohmann::json::parse(readText(dir / "cut.json"));
    EXPECT_EQ(preset["clip"]["planes"][0]["normal"][0], -1.0);
    ASSERT_EQ(runVolclip(dir, "render --preset cut.json --output again.png").exitCode, 0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("clip-plane-preset", io::readPng(dir / "again.png"), cut,
                                test::kSameScene);
    expectCleanError(runVolclip(dir, "render --clip-plane 1,2,3 --output bad.png"),
                     "--clip-plane 1,2,3");
    expectCleanError(runVolclip(dir, "render --clip-plane 0,0,0,0,0,0 --output bad.png"),
                     "normal is zero");
    EXPECT_FALSE(fs::exists(dir / "bad.png"));
}

TEST(CliTest, FlagsOverrideAPresetAndASavedPresetRendersTheSame)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-preset-save");
    const std::string preset = fs::path(VOLCLIP_PRESETS_DIR) / "left-hemisphere-cut.json";
    // Flags win over the preset wherever they stand on the command line.
    ASSERT_EQ(
        runVolclip(dir, "render --size 64x48 --preset " + preset + " --output a.png").exitCode, 0);
    EXPECT_EQ(io::readPng(dir / "a.png").width, 64);
    EXPECT_EQ(io::readPng(dir / "a.png").height, 48);
    ASSERT_EQ(
        runVolclip(dir, "render --preset " + preset +
                            " --size 64x48 --clip-shape box:0,-160,-100,120,120,140 "
                            "--tag-colour '71-78=#00ff00' --output b.png --save-preset saved.json")
            .exitCode,
        0);
    EXPECT_LT(test::compareImages(io::readPng(dir / "a.png"), io::readPng(dir / "b.png"), 8).psnrDb,
              15.0); // measured 9.4 dB
    // The saved preset holds every setting: it renders the same picture again.
    const nlohmann::json saved = readJson(dir / "saved.json");
    EXPECT_EQ(saved["volclip_preset"], 1);
    EXPECT_EQ(saved["volume"], "ch2.nii.gz"); // a bare name: found in the data folder
    EXPECT_EQ(saved["clip"]["objects"][0]["shape"], "box:0,-160,-100,120,120,140");
    EXPECT_EQ(saved["tags"]["styles"].size(), 2u);
    ASSERT_EQ(runVolclip(dir, "render --preset saved.json --output c.png").exitCode, 0);
    const test::ImageDifference same =
        test::compareImages(io::readPng(dir / "b.png"), io::readPng(dir / "c.png"), 0);
    EXPECT_EQ(same.maxChannelDelta, 0);
}

TEST(CliTest, InvalidPresetsAreExit2NamingTheKey)
{
    const fs::path dir = test::scratchDir("cli-preset-bad");
    const auto expectRejected = [&](const std::string& json, const std::string& mention) {
        writeText(dir / "bad.json", json);
        expectCleanError(runVolclip(dir, "render --preset bad.json --size 32x32 --output t.png"),
                         mention);
        EXPECT_FALSE(fs::exists(dir / "t.png")) << json;
    };
    expectRejected(R"({"volclip_preset": 1, "camera": {"azimut": 30}})",
                   "camera.azimut: unknown key");
    expectRejected(
        R"({"volclip_preset": 1, "clip": {"technique": "depth-foo", "objects": [{"labels": "37"}]}})",
        "clip.technique: \"depth-foo\" is not one of");
    expectRejected(
        R"({"volclip_preset": 1, "clip": {"objects": [{"labels": "37", "shape": "sphere:0,0,0,5"}]}})",
        "clip.objects[0]: give exactly one of");
    expectRejected(R"({"volclip_preset": 1, "volume": "missing.nii.gz"})",
                   "volume: missing.nii.gz not found");
    expectRejected(R"({"volclip_preset": 2})", "volclip_preset: version 2 is newer");
    expectRejected(R"({"camera": {}})", "not a volclip preset");
    expectRejected(R"({"volclip_preset": 1, "render": {"step": "fine"}})",
                   "render.step: expected a number");
    expectRejected(
        R"({"volclip_preset": 1, "tags": {"styles": [{"labels": "37", "colour": [2, 0, 0]}]}})",
        "tags.styles[0].colour");
    expectRejected(
        R"({"volclip_preset": 1, "transfer_function": {"points": [{"value": 5, "opacity": 0.1}, {"value": 1, "opacity": 0.2}]}})",
        "transfer_function.points[1]: values must increase");
    expectRejected("{\"volclip_preset\": 1,", "not valid JSON");
    expectRejected(R"({"volclip_preset": 1, "render": {"step": 1e999}})", "not valid JSON");
    expectRejected(
        R"({"volclip_preset": 1, "transfer_function": {"points": [{"value": 5, "opacity": 0.1}], "window": 9}})",
        "transfer_function.window: only with a preset");
    // Flags that do not fit the preset's scene are errors too, not silently dropped.
    writeText(
        dir / "points.json",
        R"({"volclip_preset": 1, "transfer_function": {"points": [{"value": 5, "opacity": 0.1}]},
                  "clip": {"objects": [{"shape": "sphere:0,0,0,20"}]}})");
    expectCleanError(runVolclip(dir, "render --preset points.json --window 50 --output t.png"),
                     "--window");
    expectCleanError(runVolclip(dir, "render --preset points.json --clip-op union --output t.png"),
                     "--clip-op");
    expectCleanError(runVolclip(dir, "render --fade-width 5 --output t.png"), "--fade-labels");
    expectCleanError(runVolclip(dir, "bench --clip --clip-rows voxel-cut"),
                     "--clip-rows voxel-cut");
    EXPECT_FALSE(fs::exists(dir / "t.png"));
    // --tf NAME replaces the preset's control points.
    ASSERT_EQ(runVolclip(dir, "render --preset points.json --tf mip --size 32x32 --output mip.png")
                  .exitCode,
              0);
    expectCleanError(runVolclip(dir, "render --preset no-such-preset --output t.png"), "shipped:");
}

TEST(CliTest, FadeAndTagStylesFromFlags)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("cli-fade");
    expectCleanError(runVolclip(dir, "render --size 32x32 --fade-labels 37 --output t.png"),
                     "--labels");
    expectCleanError(runVolclip(dir, "render --size 32x32 --labels " + aal.string() +
                                         " --fade-labels 999 --output t.png"),
                     "999");
    expectCleanError(
        runVolclip(dir, "render --size 32x32 --labels " + aal.string() +
                            " --tags on --tag-labels 37 --tag-tf 37=nope --output t.png"),
        "nope");
    expectCleanError(runVolclip(dir, "render --size 32x32 --labels " + aal.string() +
                                         " --tags on --tag-colour 37 --output t.png"),
                     "IDS=COLOUR");
    EXPECT_FALSE(fs::exists(dir / "t.png"));
    const std::string scene = "render --size 96x96 --azimuth 60 --labels " + aal.string();
    ASSERT_EQ(runVolclip(dir, scene + " --output plain.png").exitCode, 0);
    const CliRun faded =
        runVolclip(dir, scene + " --fade-labels 37,38 --fade-width 6 --fade-context 0.02 "
                                "--output faded.png --stats faded.json");
    ASSERT_EQ(faded.exitCode, 0) << faded.err;
    EXPECT_LT(brightness(io::readPng(dir / "faded.png")),
              0.7 * brightness(io::readPng(dir / "plain.png")));
    EXPECT_EQ(readJson(dir / "faded.json")["fade"]["labels"], "37,38");
    // Deep grey matter through the scalp in green: the colour flag reaches the tags.
    const std::string tagged = scene + " --tags on --tag-labels 71-78 --untagged hidden ";
    ASSERT_EQ(runVolclip(dir, tagged + "--tag-colour '71-78=#00ff00' --output green.png").exitCode,
              0);
    ASSERT_EQ(runVolclip(dir, tagged + "--tag-tf 71-78=mr-translucent --output own.png").exitCode,
              0);
    const io::Image green = io::readPng(dir / "green.png");
    std::size_t greenish = 0;
    for (std::size_t p = 0; p < green.rgba.size(); p += 4)
        greenish += green.rgba[p + 1] > 40 &&
                    green.rgba[p + 1] > 2 * std::max(green.rgba[p], green.rgba[p + 2]);
    EXPECT_GT(greenish, 40u);
    EXPECT_LT(test::compareImages(green, io::readPng(dir / "own.png"), 8).psnrDb,
              15.0); // measured 9.9 dB
}

namespace {

/// A DICOM series of a 24^3 ball (800 inside, 0 outside), 1 x 1 x 1.5 mm, slices written in
/// reverse file order.
test::DicomSeriesSpec ballSeries(const std::string& uid, const std::string& description,
                                 int seriesNumber)
{
    test::DicomSeriesSpec spec;
    spec.seriesUid = uid;
    spec.description = description;
    spec.seriesNumber = seriesNumber;
    spec.dims = {24, 24, 24};
    spec.worldFromVoxel = glm::dmat4(glm::dvec4(1, 0, 0, 0), glm::dvec4(0, 1, 0, 0),
                                     glm::dvec4(0, 0, 1.5, 0), glm::dvec4(-12, -12, -18, 1));
    for (int z = 0; z < 24; ++z)
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x)
                spec.stored.push_back(
                    std::int16_t(std::hypot(x - 12.0, y - 12.0, z - 12.0) < 9.0 ? 800 : 0));
    for (int k = 0; k < 24; ++k) spec.fileOfSlice.push_back(23 - k);
    return spec;
}

} // namespace

TEST(CliTest, RenderShowsADicomFolder)
{
    const fs::path dir = test::scratchDir("cli-dicom-render");
    fs::create_directories(dir / "series");
    test::writeDicomSeries(dir / "series", ballSeries("1.2.826.0.1.3680043.9.7433.5.1", "ball", 1));
    const CliRun run = runVolclip(dir, "render --volume series --size 64x64 --output ball.png");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const io::Image image = io::readPng(dir / "ball.png");
    EXPECT_EQ(image.width, 64);
    // The ball (diameter 18 of the box's 24 to 36 mm) fills a good part of the frame.
    EXPECT_GT(test::coverage(image), 0.1);
    const CliRun info = runVolclip(dir, "info --json series");
    ASSERT_EQ(info.exitCode, 0) << info.err;
    const auto json = nlohmann::json::parse(info.out);
    EXPECT_EQ(json["format"], "DICOM");
    EXPECT_EQ(json["dims"], nlohmann::json({24, 24, 24}));
    EXPECT_EQ(json["spacing"], nlohmann::json({1.0, 1.0, 1.5}));
    EXPECT_EQ(json["range"], nlohmann::json({0.0, 800.0}));
    EXPECT_EQ(json["series"]["description"], "ball");
    EXPECT_EQ(json["series"]["modality"], "MR");
}

TEST(CliTest, SeveralDicomSeriesAreListedAndChosenWithSeries)
{
    const fs::path dir = test::scratchDir("cli-dicom-series");
    fs::create_directories(dir / "study");
    const std::string uid1 = "1.2.826.0.1.3680043.9.7433.6.1",
                      uid2 = "1.2.826.0.1.3680043.9.7433.6.2";
    test::writeDicomSeries(dir / "study", ballSeries(uid1, "first", 3), "a");
    test::DicomSeriesSpec second = ballSeries(uid2, "second", 4);
    second.dims.z = 20;
    second.stored.resize(24 * 24 * 20);
    second.fileOfSlice.clear();
    test::writeDicomSeries(dir / "study", second, "b");

    const CliRun list = runVolclip(dir, "info study");
    ASSERT_EQ(list.exitCode, 0) << list.err;
    EXPECT_TRUE(contains(list.out, "2 series")) << list.out;
    // The tree's lines, under the writer's one patient and study.
    EXPECT_TRUE(contains(list.out, "1: MR \"first\" 24 slices, 24x24, UID " + uid1 + "\n"))
        << list.out;
    EXPECT_TRUE(contains(list.out, "2: MR \"second\" 20 slices, 24x24, UID " + uid2 + "\n"))
        << list.out;
    const auto listJson = nlohmann::json::parse(runVolclip(dir, "info --json study").out);
    ASSERT_EQ(listJson["series"].size(), 2u);
    EXPECT_EQ(listJson["series"][1]["uid"], uid2);
    EXPECT_EQ(listJson["series"][1]["slices"], 20);
    const CliRun chosen = runVolclip(dir, "info --json --series 2 study");
    ASSERT_EQ(chosen.exitCode, 0) << chosen.err;
    EXPECT_EQ(nlohmann::json::parse(chosen.out)["dims"], nlohmann::json({24, 24, 20}));
    EXPECT_EQ(nlohmann::json::parse(
                  runVolclip(dir, "info --json --series " + uid1 + " study").out)["dims"][2],
              24);

    // Without a choice, render refuses and lists them; with one it renders.
    const CliRun refused = runVolclip(dir, "render --volume study --size 32x32 --output out.png");
    expectCleanError(refused,
                     "study: 2 DICOM series here, choose one with --series N or --series UID: 1: " +
                         uid1);
    EXPECT_FALSE(fs::exists(dir / "out.png"));
    const CliRun shown =
        runVolclip(dir, "render --volume study --series 2 --size 32x32 --output out.png");
    EXPECT_EQ(shown.exitCode, 0) << shown.err;
    EXPECT_TRUE(fs::exists(dir / "out.png"));
    expectCleanError(
        runVolclip(dir, "render --volume study --series 7 --size 32x32 --output seven.png"),
        "series 7 asked for, there are 2");
    EXPECT_FALSE(fs::exists(dir / "seven.png"));
    // The preset key, and a folder as the preset's volume.
    std::ofstream(dir / "scene.json")
        << R"({"volclip_preset": 1, "volume": "study", "volume_series": ")" << uid1 << R"("})";
    const CliRun preset =
        runVolclip(dir, "render --preset scene.json --size 32x32 --output preset.png");
    EXPECT_EQ(preset.exitCode, 0) << preset.err;
    EXPECT_TRUE(fs::exists(dir / "preset.png"));
}
