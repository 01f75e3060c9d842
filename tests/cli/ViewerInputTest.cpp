// The viewer's input as a user's hands give it: real X events (XTest, tests/volclip-xinput)
// under Xvfb, while the viewer runs a script that lays out what the events aim at (`layout`
// writes where its parts are and what the panel holds). Typing while a full 3D frame renders
// loses no key and fires no shortcut; a drag that starts on the panel leaves the camera, one on
// the 3D view turns it; a double-click, Enter and Backspace move through the file browser.

#include "BadInputCatalogue.h"
#include "CliRun.h"
#include "TestData.h"

#include "volclip/io/Image.h"

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace fs = std::filesystem;
namespace test = volclip::test;
namespace io = volclip::io;

namespace {

void requireXInput()
{
    VOLCLIP_REQUIRE(
        std::string(VOLCLIP_XINPUT) != "",
        "tests/volclip-xinput, built when CMake finds XTest (Debian package libxtst-dev)");
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
}

nlohmann::json readJson(const fs::path& path)
{
    std::ifstream in(path);
    if (!in) return nullptr;
    return nlohmann::json::parse(in, nullptr, false);
}

/// Run `session.sh` (written by the test into `dir`) under a fresh Xvfb; it starts the viewer
/// in the background with `viewerArguments`, runs `input` (shell lines using $XINPUT and
/// `at NAME FILE`, which prints the centre of the browser row NAME in a layout file), and waits
/// for the viewer. Returns "viewer-exit-code input-exit-code".
std::string runSession(const fs::path& dir, const std::string& viewerArguments,
                       const std::string& input, const std::string& screen = "1600x1000x24")
{
    std::ofstream(dir / "session.sh")
        << "XINPUT='" VOLCLIP_XINPUT "'\n"
           "at() { /usr/bin/python3 -c \"import json,sys; rows=json.load(open(sys.argv[2]))"
           "['browser_rows']; r=[r for r in rows if r['name']==sys.argv[1]][0]; "
           "print(int(r['x']), int(r['y']))\" \"$1\" \"$2\"; }\n"
           "timeout 300 '" VOLCLIP_BINARY "' "
        << viewerArguments
        << " >viewer.out 2>viewer.err &\n"
           "viewer=$!\n"
           "(\n"
        << input
        << "\n) >xinput.out 2>&1\n"
           "injected=$?\n"
           "if [ $injected -ne 0 ]; then kill $viewer; fi\n"
           "wait $viewer\n"
           "echo \"$? $injected\" >codes.txt\n";
    const std::string command = "cd '" + dir.string() +
                                "' && env -u DISPLAY xvfb-run -a -s '-screen 0 " + screen +
                                "' sh session.sh 2>xvfb-run.err";
    const int status = std::system(command.c_str());
    // The session's own codes are in codes.txt. xvfb-run exits 5 when it fails to remove its
    // temporary folder after the session ended (seen in CI under load); that is not the
    // viewer's failure.
    const bool xvfbCleanup =
        WIFEXITED(status) && WEXITSTATUS(status) == 5 &&
        test::readText(dir / "xvfb-run.err")
                .find("problem while cleaning up temporary directory") != std::string::npos;
    if (!xvfbCleanup) {
        EXPECT_EQ(status, 0) << test::readText(dir / "xvfb-run.err");
    }
    return test::readText(dir / "codes.txt");
}

} // namespace

TEST(ViewerInputTest, FortyKeysPressedFor30MsWhileAFullFrameRendersAreAllTyped)
{
    requireXInput();
    const fs::path dir = test::scratchDir("viewer-input-typing");
    // 40 characters, among them the shortcuts s (screenshot), p (preset) and q (quit): typed
    // into the path field, none of them may act.
    const std::string text = "qspabcdefghijklmnorstuvwxyz0123456789qsp";
    ASSERT_EQ(text.size(), 40u);
    // A large view of a clipped, tagged scene: its full frame takes seconds on llvmpipe, and
    // the orbit after `ready` starts one as the typing starts.
    std::ofstream(dir / "s.txt") << "open-panel data\n"
                                    "focus-path\n"
                                    "layout ready.json\n"
                                    "orbit 20 0\n"
                                    "frames 60\n"
                                    "layout typed.json\n";
    const std::string codes = runSession(
        dir, "view --preset left-hemisphere-cut --size 1100x900 --script s.txt --stats stats.json",
        "$XINPUT wait-window volclip 120 wait-file ready.json 120 type " + text + " 30 30");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json typed = readJson(dir / "typed.json");
    ASSERT_FALSE(typed.is_null()) << test::readText(dir / "viewer.err");
    EXPECT_EQ(typed["typed_path"], text);
    // No shortcut acted: no screenshot, no preset (and the viewer ran its script to the end).
    for (const auto& entry : fs::directory_iterator(dir))
        EXPECT_EQ(entry.path().filename().string().rfind("volclip-", 0), std::string::npos)
            << entry.path();
    // The typing overlapped a full frame: the orbit after `ready` starts one as the typing
    // starts, and it lasts over a second (2.4 to 3.5 s measured at this size on llvmpipe,
    // less on a faster or idler machine), so a second of keys at least came while it rendered.
    const nlohmann::json stats = readJson(dir / "stats.json");
    ASSERT_FALSE(stats.is_null());
    double longest = 0.0;
    for (const auto& frame : stats["frames"])
        if (!frame["view_ms"].is_null() && frame["render_size"] == frame["view_size"])
            longest = std::max(longest, frame["view_ms"].get<double>());
    EXPECT_GT(longest, 1000.0);
}

TEST(ViewerInputTest, ADragFromThePanelLeavesTheCameraAndADragOnTheViewTurnsIt)
{
    requireXInput();
    const fs::path dir = test::scratchDir("viewer-input-drags");
    std::ofstream(dir / "s.txt") << "layout start.json\n"
                                    "frames 400\n"
                                    "layout middle.json\n"
                                    "frames 400\n"
                                    "layout end.json\n";
    // The panel is 360 px wide: a drag that starts on its "View" header (an item of the panel,
    // which is active while the drag lasts) and ends in the 3D view (from x = 360), then one
    // inside the 3D view.
    const std::string codes =
        runSession(dir, "view --size 400x400 --azimuth 0 --script s.txt",
                   "$XINPUT wait-window volclip 120 wait-file start.json 120 "
                   "drag 180 59 560 200 1 8 && "
                   "$XINPUT wait-window volclip 120 wait-file middle.json 120 "
                   "drag 500 200 600 200 1 8",
                   "1280x800x24");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json start = readJson(dir / "start.json");
    const nlohmann::json middle = readJson(dir / "middle.json");
    const nlohmann::json end = readJson(dir / "end.json");
    ASSERT_FALSE(start.is_null() || middle.is_null() || end.is_null());
    EXPECT_EQ(middle["camera"], start["camera"]) << "a drag from the panel moved the camera";
    // Half a degree per pixel: 100 px to the right turned the camera by about -50 degrees.
    const double turned =
        end["camera"]["azimuth"].get<double>() - middle["camera"]["azimuth"].get<double>();
    EXPECT_LT(turned, -30.0) << end.dump();
}

TEST(ViewerInputTest, DoubleClickEnterAndBackspaceMoveThroughTheFileBrowser)
{
    requireXInput();
    const fs::path dir = test::scratchDir("viewer-input-browser");
    fs::create_directories(dir / "browse" / "alpha" / "inner");
    fs::create_directories(dir / "browse" / "beta");
    std::ofstream(dir / "browse" / "s.txt") << "open-panel data\n"
                                               "layout rows.json\n"
                                               "frames 300\n"
                                               "layout double.json\n"
                                               "frames 300\n"
                                               "layout enter.json\n"
                                               "frames 300\n"
                                               "layout back.json\n";
    const std::string codes =
        runSession(dir / "browse", "view --size 300x400 --script s.txt",
                   "$XINPUT wait-window volclip 120 wait-file rows.json 120 && "
                   "$XINPUT double-click $(at alpha/ rows.json) 1 && "
                   "$XINPUT wait-file double.json 120 && "
                   "$XINPUT click $(at inner/ double.json) 1 key Return && "
                   "$XINPUT wait-file enter.json 120 && "
                   // The list keeps the keyboard after Enter: Backspace goes back up.
                   "$XINPUT key BackSpace",
                   "1280x800x24");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "browse" / "viewer.err")
                              << test::readText(dir / "browse" / "xinput.out");
    const auto folderOf = [&](const char* name) {
        const nlohmann::json layout = readJson(dir / "browse" / name);
        return layout.is_null() ? std::string() : layout["browse_folder"].get<std::string>();
    };
    EXPECT_EQ(fs::path(folderOf("double.json")).filename(), "alpha");
    EXPECT_EQ(fs::path(folderOf("enter.json")).filename(), "inner");
    EXPECT_EQ(fs::path(folderOf("back.json")).filename(), "alpha");
}

namespace {

/// A scripted viewer session under Xvfb (no real input): its exit code and stderr.
test::CliRun runViewerScript(const fs::path& dir, const std::string& script,
                             const std::string& arguments, const std::string& environment = "")
{
    std::ofstream(dir / "s.txt") << script;
    return test::runVolclip(dir, "view " + arguments + " --script s.txt",
                            environment + " xvfb-run -a -s '-screen 0 1280x800x24'", 600.0);
}

} // namespace

TEST(ViewerFramesTest, StatsOfADragShowReducedFramesAndInterfaceFramesWithoutNewOnes)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    const fs::path dir = test::scratchDir("viewer-frames-stats");
    const test::CliRun run = runViewerScript(
        dir, "frames 10\nmouse-drag view 200,0 2.0\nmouse-drag view 80,40 1.5 ctrl\nframes 5\n",
        "--preset left-hemisphere-cut --size 320x320 --stats stats.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json stats = readJson(dir / "stats.json");
    ASSERT_FALSE(stats.is_null());
    int drag = 0, full = 0, withoutNew = 0, interacting = 0;
    int smallestDrag = 1 << 30, fullPixels = 0;
    for (const auto& frame : stats["frames"]) {
        for (const char* key :
             {"t_ms", "ui_ms", "view_ms", "interacting", "view_size", "render_size"})
            ASSERT_TRUE(frame.contains(key)) << key << ": " << frame.dump();
        const int pixels = frame["render_size"][0].get<int>() * frame["render_size"][1].get<int>();
        interacting += frame["interacting"].get<bool>() ? 1 : 0;
        if (frame["view_ms"].is_null()) {
            ++withoutNew;
        } else if (frame["render_size"] == frame["view_size"]) {
            ++full;
            fullPixels = pixels;
        } else {
            ++drag;
            smallestDrag = std::min(smallestDrag, pixels);
            // At most a quarter of the view's pixels (half its width and height).
            EXPECT_LE(4 * pixels,
                      frame["view_size"][0].get<int>() * frame["view_size"][1].get<int>())
                << frame.dump();
        }
    }
    EXPECT_GT(interacting, 10);
    EXPECT_GT(drag, 5) << "drag frames";
    EXPECT_GE(full, 2) << "full frames";
    EXPECT_GT(withoutNew, 5) << "interface frames that showed no new 3D frame";
    EXPECT_LT(smallestDrag, fullPixels);
}

TEST(ViewerFramesTest, AStatsFileThatCannotBeWrittenEndsBeforeTheWindowOpens)
{
    const fs::path dir = test::scratchDir("viewer-frames-bad-stats");
    // No display at all: a refusal that names --stats came before any window was asked for.
    const test::CliRun run = test::runVolclip(dir, "view --stats missing/stats.json");
    EXPECT_EQ(run.exitCode, 2) << run.err;
    EXPECT_NE(run.err.find("--stats"), std::string::npos) << run.err;
    EXPECT_EQ(run.err.find("window"), std::string::npos) << run.err;
    std::filesystem::create_directories(dir / "folder.json");
    const test::CliRun folder = test::runVolclip(dir, "view --stats folder.json");
    EXPECT_EQ(folder.exitCode, 2) << folder.err;
    EXPECT_NE(folder.err.find("--stats folder.json: is a folder"), std::string::npos) << folder.err;
    const test::CliRun wrong = test::runVolclip(dir, "view --stats stats.txt");
    EXPECT_EQ(wrong.exitCode, 2) << wrong.err;
    EXPECT_NE(wrong.err.find("--stats stats.txt: must end in .json"), std::string::npos)
        << wrong.err;
}

TEST(ViewerFramesTest, QuittingWhileAFullFrameRendersEndsAtOnceAndCleanly)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    const fs::path dir = test::scratchDir("viewer-frames-quit");
    // A large view: its first full frame takes seconds on llvmpipe, and the viewer quits after
    // 10 interface frames (a third of a second), in the middle of it. The render thread leaves
    // the frame at its next band.
    const test::CliRun run = test::runVolclip(
        dir, "view --preset left-hemisphere-cut --size 1100x700 --frames 10 --stats stats.json",
        "xvfb-run -a -s '-screen 0 1600x1000x24'", 600.0);
    EXPECT_EQ(run.exitCode, 0) << run.err;
    EXPECT_EQ(run.signal, 0);
    const nlohmann::json stats = readJson(dir / "stats.json");
    ASSERT_FALSE(stats.is_null());
    ASSERT_EQ(stats["frames"].size(), 10u);
    // No full frame had been shown when it quit: the quit came during the render.
    for (const auto& frame : stats["frames"])
        EXPECT_NE(frame["render_size"], frame["view_size"]) << frame.dump();
}

TEST(ViewerFramesTest, AVolumeTheGpuRefusesIsNotOpenedAndTheSceneOnScreenStays)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz"); // the volume the viewer opens with
    const fs::path dir = test::scratchDir("viewer-frames-gpu-refuses");
    // 64 KiB of GPU memory (VOLCLIP_GPU_MEMORY stands for what the driver reports): Colin27
    // (13.6 MiB as a texture) fits downsampled by 8, a 512x512x128 volume (64 MiB) not even
    // so. Dropped on the viewer, the render thread's upload refuses it before the session takes
    // it: the open fails with that message, and Colin27 stays (in 3D and on the slices).
    // Values that vary voxel to voxel: a volume, not a label map, to the drop's rule.
    std::vector<char> voxels(512 * 512 * 128);
    for (std::size_t i = 0; i < voxels.size(); ++i) voxels[i] = char((i * 7) % 251);
    volclip::test::catalogue::writeNifti(dir / "big.nii", {512, 512, 128}, 2, 8, voxels);
    const test::CliRun run = runViewerScript(dir,
                                             "screenshot before.png\n"
                                             "drop " +
                                                 (dir / "big.nii").string() +
                                                 "\n"
                                                 "panel-state state.json\n"
                                                 "screenshot after.png\n",
                                             "--size 160x160", "VOLCLIP_GPU_MEMORY=64K");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json after = readJson(dir / "state.json");
    ASSERT_FALSE(after.is_null());
    EXPECT_NE(after["error"].get<std::string>().find("cannot hold the volume's 512x512x128"),
              std::string::npos)
        << after.dump();
    EXPECT_EQ(after["volume"], ch2.string());
    const volclip::io::Image before = volclip::io::readPng(dir / "before.png");
    const volclip::io::Image later = volclip::io::readPng(dir / "after.png");
    EXPECT_EQ(before.rgba, later.rgba);
}

// Readouts and undo (issue: what a radiologist expects) ----------------------------------------

namespace {

/// A voxel of AAL's left hippocampus nearest its centroid, and its centre in world mm, as nibabel
/// reads the atlas: written to `dir`/truth.json as {"voxel": [i, j, k], "world": [x, y, z]}.
bool hippocampusTruth(const fs::path& dir, const fs::path& aal)
{
    return test::runPython(dir, "import json, numpy as np, nibabel as nib\n"
                                "image = nib.load('" +
                                    aal.string() +
                                    "')\n"
                                    "ids = np.asarray(image.dataobj)\n"
                                    "voxels = np.argwhere(ids == 37)\n"
                                    "centre = voxels.mean(axis=0)\n"
                                    "best = voxels[np.argmin(((voxels - centre) ** 2).sum(1))]\n"
                                    "world = image.affine @ np.r_[best, 1]\n"
                                    "json.dump({'voxel': best.tolist(), 'world': "
                                    "world[:3].tolist()}, open('" +
                                    (dir / "truth.json").string() + "', 'w'))\n");
}

} // namespace

TEST(ViewerInputTest, HoveringOverTheHippocampusOnTheAxialSliceReadsItsNameAndNibabelsIntensity)
{
    requireXInput();
    VOLCLIP_REQUIRE_NIBABEL();
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("viewer-input-hover");
    ASSERT_TRUE(hippocampusTruth(dir, aal));
    const nlohmann::json truth = readJson(dir / "truth.json");
    ASSERT_FALSE(truth.is_null());
    const auto& w = truth["world"];
    std::ofstream(dir / "s.txt") << "crosshair " << w[0].get<double>() << "," << w[1].get<double>()
                                 << "," << w[2].get<double>()
                                 << "\nframes 5\nlayout ready.json\nframes 400\n"
                                    "layout hover.json\n";
    // The cursor onto the crosshair on the axial view, where ready.json says it is drawn.
    const std::string codes = runSession(
        dir,
        "view --volume " + ch2.string() + " --labels " + aal.string() +
            " --size 400x400 --script s.txt",
        "$XINPUT wait-window volclip 120 wait-file ready.json 120 && "
        "$XINPUT move $(/usr/bin/python3 -c \"import json; a = json.load(open('ready.json'))"
        "['slices']['axial']['crosshair_at']; print(round(a[0]), round(a[1]))\") sleep 200",
        "1280x800x24");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json layout = readJson(dir / "hover.json");
    ASSERT_FALSE(layout.is_null());
    ASSERT_FALSE(layout["hover"].is_null()) << layout.dump();
    EXPECT_EQ(layout["hover_view"], "axial");
    const nlohmann::json& hover = layout["hover"];
    EXPECT_EQ(hover["label"]["name"], "Hippocampus_L") << hover.dump();
    EXPECT_EQ(hover["label"]["id"], 37);
    // Within half a screen pixel of the crosshair: its voxel or a neighbour.
    for (int axis = 0; axis < 3; ++axis)
        EXPECT_LE(std::abs(hover["voxel"][axis].get<int>() - truth["voxel"][axis].get<int>()), 1)
            << hover.dump();
    // The intensity nibabel reads at the voxel the readout names (scl_slope applied).
    const auto& v = hover["voxel"];
    ASSERT_TRUE(test::runPython(
        dir, "import numpy as np, nibabel as nib\n"
             "value = np.asanyarray(nib.load('" +
                 ch2.string() + "').dataobj)[" + std::to_string(v[0].get<int>()) + ", " +
                 std::to_string(v[1].get<int>()) + ", " + std::to_string(v[2].get<int>()) +
                 "]\nopen('" + (dir / "value.txt").string() +
                 "', 'w').write(repr(float(value)))\n"));
    EXPECT_DOUBLE_EQ(hover["intensity"].get<double>(),
                     std::stod(test::readText(dir / "value.txt")));
    // The crosshair's own readout names the voxel nibabel chose.
    EXPECT_EQ(layout["crosshair"]["voxel"], truth["voxel"]);
    EXPECT_EQ(layout["crosshair"]["label"]["name"], "Hippocampus_L");
}

TEST(ViewerInputTest, CtrlZAfterATransferFunctionDragRestoresThePictureByteForByte)
{
    requireXInput();
    const fs::path dir = test::scratchDir("viewer-input-undo");
    std::ofstream(dir / "s.txt") << "screenshot before.png\n"
                                    "mouse-drag tf-point:2 40,-30 0.6\n"
                                    "screenshot dragged.png\n"
                                    "layout ready.json\n"
                                    "frames 400\n"
                                    "screenshot undone.png\n"
                                    "layout end.json\n";
    const std::string codes = runSession(dir, "view --size 400x400 --script s.txt",
                                         "$XINPUT wait-window volclip 120 wait-file ready.json "
                                         "120 move 700 100 chord Control_L+z",
                                         "1280x800x24");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const io::Image before = io::readPng(dir / "before.png");
    const io::Image dragged = io::readPng(dir / "dragged.png");
    const io::Image undone = io::readPng(dir / "undone.png");
    ASSERT_EQ(before.rgba.size(), undone.rgba.size());
    EXPECT_NE(before.rgba, dragged.rgba) << "the drag changed nothing";
    EXPECT_EQ(before.rgba, undone.rgba) << "Ctrl+Z did not restore the picture";
}

TEST(ViewerFramesTest, ProbePointReadsWhatHoveringThereShowsAndRefusesAPointOffItsView)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("viewer-probe-point");
    const std::string arguments =
        "--volume " + ch2.string() + " --labels " + aal.string() + " --size 400x400";
    // Where the crosshair (in the left hippocampus) is drawn on the coronal view...
    test::CliRun run =
        runViewerScript(dir, "crosshair -26,-21,-10\nframes 3\nlayout l.json\n", arguments);
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json layout = readJson(dir / "l.json");
    ASSERT_FALSE(layout.is_null());
    const auto& at = layout["slices"]["coronal"]["crosshair_at"];
    // ... and the readout there, from a script.
    run = runViewerScript(dir,
                          "crosshair -26,-21,-10\nframes 3\nprobe-point " +
                              std::to_string(at[0].get<double>()) + " " +
                              std::to_string(at[1].get<double>()) + " coronal\n",
                          arguments);
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json probe = nlohmann::json::parse(run.out, nullptr, false);
    ASSERT_FALSE(probe.is_discarded()) << run.out;
    EXPECT_EQ(probe["view"], "coronal");
    EXPECT_EQ(probe["voxel"], layout["crosshair"]["voxel"]) << probe.dump();
    EXPECT_EQ(probe["label"]["name"], "Hippocampus_L");
    EXPECT_EQ(probe["intensity"], layout["crosshair"]["intensity"]);
    // A point off the view, or a view that is not one, is the script's error.
    for (const std::string bad : {"probe-point 1 1 coronal", "probe-point 900 100 3d"}) {
        run = runViewerScript(dir, bad + "\n", arguments);
        EXPECT_EQ(run.exitCode, 2) << bad << "\n" << run.err;
        EXPECT_NE(run.err.find("s.txt:1: probe-point"), std::string::npos) << run.err;
    }
}

TEST(ViewerInputTest, ADistanceOfTwoClicksOnTheAxialSliceIsTheTrueOneWithinHalfAVoxel)
{
    requireXInput();
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("viewer-input-distance");
    // Two points on the axial plane z = 10 mm, clicked where ready.json says they are drawn.
    std::ofstream(dir / "clicks.py")
        << "import json, numpy as np\n"
           "w = json.load(open('ready.json'))['slices']['axial']['world_of_window']\n"
           "o, ex, ey = (np.array(w[k]) for k in ('origin', 'x_step', 'y_step'))\n"
           "m = np.array([ex[:2], ey[:2]]).T\n"
           "out = []\n"
           "for p in ([-40.0, -20.0], [30.0, 25.0]):\n"
           "    x, y = np.linalg.solve(m, np.array(p) - o[:2])\n"
           "    out += [round(x), round(y)]\n"
           "print(*out)\n";
    std::ofstream(dir / "s.txt") << "crosshair 0,0,10\ntool distance\nframes 3\n"
                                    "layout ready.json\nframes 600\nlayout measured.json\n"
                                    "save-preset measured-preset.json\n";
    const std::string codes = runSession(
        dir, "view --volume " + ch2.string() + " --size 900x900 --script s.txt",
        "$XINPUT wait-window volclip 120 wait-file ready.json 120 && "
        "set -- $(/usr/bin/python3 clicks.py) && "
        "$XINPUT wait-window volclip 120 click $1 $2 1 click $3 $4 1 && echo \"$@\" >clicked.txt");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json ready = readJson(dir / "ready.json");
    const nlohmann::json measured = readJson(dir / "measured.json");
    ASSERT_FALSE(ready.is_null() || measured.is_null());
    ASSERT_EQ(measured["measurements"].size(), 1u) << measured.dump();
    const nlohmann::json& m = measured["measurements"][0];
    EXPECT_EQ(m["type"], "distance");
    // The exact distance between the world points under the two clicked window pixels.
    std::istringstream clicked(test::readText(dir / "clicked.txt"));
    double x1, y1, x2, y2;
    ASSERT_TRUE(clicked >> x1 >> y1 >> x2 >> y2);
    const auto& w = ready["slices"]["axial"]["world_of_window"];
    const auto world = [&](double x, double y) {
        glm::dvec3 p;
        for (int i = 0; i < 3; ++i)
            p[i] = w["origin"][i].get<double>() + x * w["x_step"][i].get<double>() +
                   y * w["y_step"][i].get<double>();
        return p;
    };
    const double exact = glm::length(world(x2, y2) - world(x1, y1));
    EXPECT_NEAR(m["value"].get<double>(), exact, 0.5) << "half a voxel of ch2 (1 mm)";
    // And the points meant, to within the rounding to whole window pixels.
    EXPECT_NEAR(m["value"].get<double>(), std::hypot(70.0, 45.0), 2.0);
    for (const auto& point : m["points"]) EXPECT_NEAR(point[2].get<double>(), 10.0, 0.5);
    // Saved in the preset.
    const nlohmann::json preset = readJson(dir / "measured-preset.json");
    ASSERT_EQ(preset["measurements"].size(), 1u);
    EXPECT_EQ(preset["measurements"][0]["points"], m["points"]);
}

TEST(ViewerInputTest, ADoubleClickMakesTheCoronalViewTheLargeOneAndAPresetKeepsTheLayout)
{
    requireXInput();
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("viewer-input-layout");
    std::ofstream(dir / "s.txt") << "slice-window auto\nframes 3\nlayout ready.json\nframes 400\n"
                                    "layout clicked.json\nsave-preset laid-out.json\n";
    const std::string codes = runSession(
        dir, "view --volume " + ch2.string() + " --size 400x400 --script s.txt",
        "$XINPUT wait-window volclip 120 wait-file ready.json 120 && "
        "$XINPUT wait-window volclip 120 double-click $(/usr/bin/python3 -c \"import json; "
        "r = json.load(open('ready.json'))['slices']['coronal']['rect']; "
        "print(round(r[0] + r[2] / 2), round(r[1] + r[3] / 2))\") 1",
        "1280x800x24");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json ready = readJson(dir / "ready.json");
    const nlohmann::json clicked = readJson(dir / "clicked.json");
    ASSERT_FALSE(ready.is_null() || clicked.is_null());
    EXPECT_EQ(ready["focus"], "3d");
    EXPECT_EQ(clicked["view_layout"], "large");
    EXPECT_EQ(clicked["focus"], "coronal");
    // The coronal view is now the large one, the 3D view one of the column's.
    const auto& coronal = clicked["slices"]["coronal"]["rect"];
    const auto& view = clicked["view"];
    EXPECT_GT(coronal[2].get<double>(), 2.0 * view[2].get<double>()) << clicked.dump();
    // Saved in the preset, and laid out so again from it.
    const nlohmann::json preset = readJson(dir / "laid-out.json");
    EXPECT_EQ(preset["viewer"]["layout"], "large");
    EXPECT_EQ(preset["viewer"]["focus"], "coronal");
    ASSERT_TRUE(preset["viewer"]["slice_window"].is_array());
    std::ofstream(dir / "again.txt") << "frames 3\nlayout again.json\n";
    const test::CliRun again =
        test::runVolclip(dir, "view --preset laid-out.json --script again.txt",
                         "xvfb-run -a -s '-screen 0 1280x800x24'", 300.0);
    ASSERT_EQ(again.exitCode, 0) << again.err;
    const nlohmann::json laidOut = readJson(dir / "again.json");
    EXPECT_EQ(laidOut["focus"], "coronal");
    EXPECT_EQ(laidOut["crosshair"]["ras_mm"], clicked["crosshair"]["ras_mm"]);
}

TEST(ViewerFramesTest, EachSliceHasAScaleBarOfARoundLengthTrueToItsPixels)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    const fs::path dir = test::scratchDir("viewer-scale-bar");
    for (const std::string layout : {"large", "single axial"}) {
        const test::CliRun run = runViewerScript(
            dir, "view-layout " + layout + "\nframes 3\nlayout bar.json\n", "--size 512x512");
        ASSERT_EQ(run.exitCode, 0) << run.err;
        const nlohmann::json bars = readJson(dir / "bar.json");
        ASSERT_FALSE(bars.is_null());
        for (const auto& [axis, slice] : bars["slices"].items()) {
            const double width = slice["rect"][2].get<double>();
            if (width < 1.0) continue; // not shown in this layout
            const double mm = slice["scale_bar"]["mm"].get<double>();
            const double pixels = slice["scale_bar"]["pixels"].get<double>();
            // Window pixels per mm as the slice maps them (its step along the window's x).
            const auto& step = slice["world_of_window"]["x_step"];
            const double mmPerPixel =
                std::hypot(step[0].get<double>(), step[1].get<double>(), step[2].get<double>());
            EXPECT_NEAR(pixels * mmPerPixel, mm, 1e-6 * mm) << layout << " " << axis;
            const double decade = std::pow(10.0, std::floor(std::log10(mm)));
            const double mantissa = mm / decade;
            EXPECT_TRUE(std::abs(mantissa - 1.0) < 1e-9 || std::abs(mantissa - 2.0) < 1e-9 ||
                        std::abs(mantissa - 5.0) < 1e-9)
                << mm;
            EXPECT_LE(pixels, 0.2 * width + 1e-9) << layout << " " << axis;
            EXPECT_GT(pixels, 0.08 * width) << layout << " " << axis;
        }
    }
}

TEST(ViewerFramesTest, TheOrientationCubeTurnsTheSideLookedAtToTheCameraAndTheLegendListsTheTags)
{
    VOLCLIP_REQUIRE(std::system("command -v xvfb-run >/dev/null 2>&1") == 0,
                    "xvfb-run (Debian package xvfb)");
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("viewer-cube-legend");
    const test::CliRun run = runViewerScript(
        dir,
        "view anterior\nframes 2\nlayout anterior.json\nview left\nframes 2\nlayout left.json\n"
        "view inferior\nframes 2\nlayout inferior.json\nlabel 38 tagged\nlabel 37 tagged\n"
        "frames 2\nlayout tagged.json\n",
        "--volume " + ch2.string() + " --labels " + aal.string() + " --size 256x256");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    // Looking at the patient from a side shows that side's face of the cube, and only it.
    for (const auto& [view, face] : std::vector<std::pair<std::string, std::string>>{
             {"anterior", "A"}, {"left", "L"}, {"inferior", "I"}}) {
        const nlohmann::json layout = readJson(dir / (view + ".json"));
        ASSERT_FALSE(layout.is_null()) << view;
        EXPECT_EQ(layout["cube_faces"], nlohmann::json::array({face})) << view;
        EXPECT_TRUE(layout["legend"].empty()) << "no tags yet";
    }
    // The tagged structures, in the label list's order.
    EXPECT_EQ(readJson(dir / "tagged.json")["legend"],
              nlohmann::json::array({"Hippocampus_L", "Hippocampus_R"}));
}

TEST(ViewerInputTest, ADistanceOfTwoClicksOnThe3DViewJoinsTheSurfacePointsSeenThere)
{
    requireXInput();
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const fs::path dir = test::scratchDir("viewer-input-distance-3d");
    const std::string arguments = "--preset left-hemisphere-cut --size 500x500";
    // Two points on the cut face (the left half of the head is cut away), clicked on the 3D
    // view at fractions of its size.
    std::ofstream(dir / "clicks.py")
        << "import json\n"
           "x, y, w, h = json.load(open('ready.json'))['view']\n"
           "print(*[round(v) for v in (x + 0.40 * w, y + 0.30 * h, x + 0.52 * w, y + 0.55 * h)])\n";
    std::ofstream(dir / "s.txt") << "tool distance\nframes 3\nlayout ready.json\nframes 600\n"
                                    "layout measured.json\n";
    const std::string codes =
        runSession(dir, "view " + arguments + " --script s.txt",
                   "$XINPUT wait-window volclip 120 wait-file ready.json 120 && "
                   "set -- $(/usr/bin/python3 clicks.py) && "
                   "$XINPUT wait-window volclip 120 click $1 $2 1 click $3 $4 1 && echo \"$@\" "
                   ">clicked.txt && "
                   "$XINPUT drag $1 $2 $(($1 + 60)) $2 1 6");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json measured = readJson(dir / "measured.json");
    ASSERT_FALSE(measured.is_null());
    // The drag after the clicks orbited and placed no point.
    EXPECT_NE(measured["camera"]["azimuth"], readJson(dir / "ready.json")["camera"]["azimuth"]);
    EXPECT_EQ(measured["pending_points"], 0);
    ASSERT_EQ(measured["measurements"].size(), 1u) << measured.dump();
    const nlohmann::json& m = measured["measurements"][0];
    EXPECT_EQ(m["type"], "distance");

    // What the 3D view reads at the clicked pixels, from a script: the same points.
    std::istringstream clicked(test::readText(dir / "clicked.txt"));
    int x1, y1, x2, y2;
    ASSERT_TRUE(clicked >> x1 >> y1 >> x2 >> y2);
    const test::CliRun probes = runViewerScript(
        dir,
        "frames 3\nprobe-point " + std::to_string(x1) + " " + std::to_string(y1) +
            " 3d\nprobe-point " + std::to_string(x2) + " " + std::to_string(y2) + " 3d\n",
        arguments);
    ASSERT_EQ(probes.exitCode, 0) << probes.err;
    std::istringstream lines(probes.out);
    std::vector<glm::dvec3> seen;
    for (std::string line; std::getline(lines, line);) {
        const nlohmann::json probe = nlohmann::json::parse(line, nullptr, false);
        ASSERT_FALSE(probe.is_discarded()) << line;
        ASSERT_TRUE(probe["hit"].get<bool>()) << line;
        EXPECT_EQ(probe["view"], "3d");
        EXPECT_GT(probe["depth_mm"].get<double>(), 0.0);
        EXPECT_TRUE(probe["intensity"].is_number()) << line;
        seen.push_back({probe["ras_mm"][0], probe["ras_mm"][1], probe["ras_mm"][2]});
    }
    ASSERT_EQ(seen.size(), 2u) << probes.out;
    for (int i = 0; i < 2; ++i)
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(m["points"][i][k].get<double>(), seen[std::size_t(i)][k], 1e-6);
    EXPECT_NEAR(m["value"].get<double>(), glm::length(seen[1] - seen[0]), 1e-6);
    // The upper point is on the cut face, not in the half cut away (x < 0).
    EXPECT_GE(seen[0].x, -0.01);
    EXPECT_GT(m["value"].get<double>(), 10.0) << "two distinct points";
}

TEST(ViewerInputTest, DraggingBoxHandlesOnTheCoronalSliceAndIn3DMovesThoseFacesAsDragged)
{
    requireXInput();
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    const fs::path dir = test::scratchDir("viewer-input-box-handle");
    // The right face (x+) of a box cut out of the head, grabbed at the middle of its edge on the
    // coronal slice and dragged 40 pixels to the image's left: towards the patient's right.
    std::ofstream(dir / "drag.py")
        << "import json\n"
           "h = [h for h in json.load(open('ready.json'))['clip_handles']\n"
           "     if h['view'] == 'coronal' and h.get('faces') == ['x+']][0]\n"
           "x, y = (round(v) for v in h['at'])\n"
           "g = [h for h in json.load(open('ready.json'))['clip_handles']\n"
           "     if h['view'] == '3d' and h.get('faces') == ['x-']][0]\n"
           "u, v = (round(c) for c in g['at'])\n"
           "k = [h for h in json.load(open('ready.json'))['clip_handles']\n"
           "     if h['view'] == 'axial' and h.get('faces') == ['y+']][0]\n"
           "p, q = (round(c) for c in k['at'])\n"
           "print(x, y, x - 40, y, u, v, u + 30, v, p, q)\n";
    std::ofstream(dir / "s.txt")
        << "handles-3d on\nframes 3\nscreenshot before.png\nlayout ready.json\n"
           "frames 600\nlayout dragged.json\nscreenshot after.png\n"
           "save-preset dragged-preset.json\n";
    const std::string codes =
        runSession(dir,
                   "view --volume " + ch2.string() +
                       " --clip-shape box:-30,-40,-20,30,40,40 --size 500x500 --script s.txt",
                   "$XINPUT wait-window volclip 120 wait-file ready.json 120 && "
                   "set -- $(/usr/bin/python3 drag.py) && "
                   "$XINPUT wait-window volclip 120 drag $1 $2 $3 $4 1 8 drag $5 $6 $7 $8 1 8 "
                   "click $9 ${10} 1 && "
                   "echo \"$@\" >dragged.txt");
    EXPECT_EQ(codes, "0 0\n") << test::readText(dir / "viewer.err")
                              << test::readText(dir / "xinput.out");
    const nlohmann::json ready = readJson(dir / "ready.json");
    const nlohmann::json preset = readJson(dir / "dragged-preset.json");
    ASSERT_FALSE(ready.is_null() || preset.is_null());
    // 40 window pixels of the coronal view in mm along x.
    const double dragged =
        -40.0 * ready["slices"]["coronal"]["world_of_window"]["x_step"][0].get<double>();
    const std::string shape = preset["clip"]["objects"][0]["shape"];
    double box[6];
    ASSERT_EQ(std::sscanf(shape.c_str(), "box:%lf,%lf,%lf,%lf,%lf,%lf", &box[0], &box[1], &box[2],
                          &box[3], &box[4], &box[5]),
              6)
        << shape;
    EXPECT_NEAR(box[3], 30.0 + dragged, 1.0) << shape << ": the face dragged, within a voxel";
    for (const auto& [index, value] : {std::pair{1, -40.0}, {2, -20.0}, {4, 40.0}, {5, 40.0}})
        EXPECT_DOUBLE_EQ(box[index], value) << shape << ": the other faces stay";
    // In 3D, the left face (x-) pulled 30 pixels to the right (the patient's left, seen from
    // the front): the face went out, and its handle is where the cursor let go of it.
    EXPECT_LT(box[0], -40.0) << shape;
    std::istringstream drags(test::readText(dir / "dragged.txt"));
    std::vector<double> at((std::istream_iterator<double>(drags)), std::istream_iterator<double>());
    ASSERT_EQ(at.size(), 10u);
    bool found = false;
    const nlohmann::json after = readJson(dir / "dragged.json");
    for (const auto& handle : after["clip_handles"])
        if (handle["view"] == "3d" && handle.contains("faces") &&
            handle["faces"].dump() == R"(["x-"])") {
            found = true;
            EXPECT_NEAR(handle["at"][0].get<double>(), at[6], 1.5) << handle.dump();
            EXPECT_NEAR(handle["at"][1].get<double>(), at[7], 1.5) << handle.dump();
        }
    EXPECT_TRUE(found);
    EXPECT_NE(io::readPng(dir / "before.png").rgba, io::readPng(dir / "after.png").rgba);
    // The drags were the clip's, not the crosshair's; the click on the axial slice's y+ edge,
    // let go where it was pressed, was the crosshair's: it lies on that edge now (y = 40 mm).
    EXPECT_EQ(ready["crosshair"]["ras_mm"][2], after["crosshair"]["ras_mm"][2]);
    EXPECT_NEAR(after["crosshair"]["ras_mm"][1].get<double>(), 40.0, 1.0) << after["crosshair"];
    EXPECT_NE(ready["crosshair"]["ras_mm"][1], after["crosshair"]["ras_mm"][1]);
}
