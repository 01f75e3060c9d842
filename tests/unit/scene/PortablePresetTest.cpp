// Presets that fit any subject: labels by name with alternatives, resolved against each label
// map's own table; portable presets written by name; a camera framed on structures.

#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"

#include "SceneTestData.h"
#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/Phantom.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <tuple>
#include <string>

using namespace volclip;

namespace {

// The phantom's hippocampi (its label table: Hippocampus_L, Hippocampus_R).
constexpr std::uint16_t kHippocampusL = 8;
constexpr std::uint16_t kHippocampusR = 9;

const std::string kHippocampi =
    R"(["Hippocampus_L|Left-Hippocampus", "Hippocampus_R|Right-Hippocampus"])";

/// The phantom with FreeSurfer's IDs and names for its hippocampi (17 and 53, Left- and
/// Right-Hippocampus), the rest renumbered 101.. with names of their own: a second naming
/// scheme for the same anatomy.
test::PhantomFiles writeFreeSurferStylePhantom(const std::filesystem::path& folder)
{
    const io::Phantom phantom = io::makePhantom(48);
    test::PhantomFiles files = test::writePhantomFiles(folder);
    io::LabelMap relabelled = phantom.labels;
    for (std::uint16_t& id : relabelled.labels)
        if (id == kHippocampusL)
            id = 17;
        else if (id == kHippocampusR)
            id = 53;
        else if (id != 0)
            id = std::uint16_t(100 + id);
    test::writeLabelMapFile(relabelled, files.labels);
    std::ofstream table(folder / "labels.nii.txt", std::ios::trunc);
    for (const auto& [id, entry] : phantom.table.entries)
        if (id != kHippocampusL && id != kHippocampusR)
            table << 100 + id << " fs-" << entry.name << "\n";
    table << "17 Left-Hippocampus\n53 Right-Hippocampus\n";
    return files;
}

std::filesystem::path writePreset(const std::filesystem::path& folder, const std::string& body)
{
    const auto path = folder / "preset.json";
    std::ofstream(path) << R"({"volclip_preset": 1, )" << body << "}";
    return path;
}

/// The preset over the subject's files.
scene::SceneSpec specFor(const std::filesystem::path& preset, const test::PhantomFiles& subject)
{
    scene::SceneSpec spec = scene::loadPreset(preset);
    spec.volume = subject.volume;
    spec.labels = subject.labels;
    return spec;
}

const std::string kEveryLabelKey = R"(
    "clip": {"objects": [{"labels": )" +
                                   kHippocampi + R"(}]},
    "tags": {"labels": )" + kHippocampi +
                                   R"(, "unclipped": "Hippocampus_R|Right-Hippocampus",
             "styles": [{"labels": )" +
                                   kHippocampi + R"(, "colour": "#ffb000"}]},
    "fade": {"labels": )" + kHippocampi +
                                   R"(},
    "camera": {"frame": {"labels": )" +
                                   kHippocampi + R"(}})";

TEST(PortablePresetTest, NamesWithAlternativesResolveAgainstEachLabelMapsOwnTable)
{
    const auto dir = test::scratchDir("PortablePresetTest.Resolve");
    std::filesystem::create_directories(dir / "aal");
    std::filesystem::create_directories(dir / "fs");
    const test::PhantomFiles aal = test::writePhantomFiles(dir / "aal");
    const test::PhantomFiles fs = writeFreeSurferStylePhantom(dir / "fs");
    const auto preset = writePreset(dir, kEveryLabelKey);

    const scene::Scene first = scene::build(specFor(preset, aal));
    const scene::LabelIds aalIds{kHippocampusL, kHippocampusR};
    EXPECT_EQ(first.spec.clip.objects.at(0).labels, aalIds);
    EXPECT_EQ(first.spec.tags.labels, aalIds);
    EXPECT_EQ(first.spec.tags.unclipped, scene::LabelIds{kHippocampusR});
    EXPECT_EQ(first.spec.tags.styles.at(0).labels, aalIds);
    EXPECT_EQ(first.spec.fade.labels, aalIds);
    EXPECT_EQ(first.spec.camera.frame->labels, aalIds);

    const scene::Scene second = scene::build(specFor(preset, fs));
    const scene::LabelIds fsIds{17, 53};
    EXPECT_EQ(second.spec.clip.objects.at(0).labels, fsIds);
    EXPECT_EQ(second.spec.tags.labels, fsIds);
    EXPECT_EQ(second.spec.tags.unclipped, scene::LabelIds{53});
    EXPECT_EQ(second.spec.tags.styles.at(0).labels, fsIds);
    EXPECT_EQ(second.spec.fade.labels, fsIds);
    EXPECT_EQ(second.spec.camera.frame->labels, fsIds);
    // The same anatomy: the clip meshes of the two schemes have the same bounds.
    ASSERT_EQ(first.clips.objects.size(), 1u);
    ASSERT_EQ(second.clips.objects.size(), 1u);
    EXPECT_EQ(first.clips.objects[0].mesh->positions, second.clips.objects[0].mesh->positions);
}

TEST(PortablePresetTest, ANameTheTableLacksIsOneLineNamingTheKeyAndTheClosestNames)
{
    const auto dir = test::scratchDir("PortablePresetTest.Unknown");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    const auto preset = writePreset(
        dir, R"("tags": {"labels": "8,9", "styles": [{"labels": ["Hipocampus_L|Left-Hipocampus"],
                                                     "opacity": 2}]})");
    try {
        scene::build(specFor(preset, files));
        FAIL() << "an unknown name was accepted";
    } catch (const scene::SpecError& e) {
        EXPECT_EQ(e.field(), "tags.styles[0].labels");
        const std::string problem = e.problem();
        EXPECT_EQ(problem.find('\n'), std::string::npos) << problem;
        EXPECT_NE(problem.find("Hipocampus_L|Left-Hipocampus: no such label"), std::string::npos)
            << problem;
        // The closest names of the table first: the alternative nearest to one.
        EXPECT_NE(problem.find("(closest: Hippocampus_L, Hippocampus_R"), std::string::npos)
            << problem;
    }
}

TEST(PortablePresetTest, APortablePresetNamesEveryLabelAndReadsBackToTheSameIds)
{
    const auto dir = test::scratchDir("PortablePresetTest.Portable");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    scene::SceneSpec spec;
    spec.volume = files.volume;
    spec.labels = files.labels;
    spec.clip.objects = {scene::ClipObjectSpec::ofLabels({8, 9})};
    spec.tags.enabled = true;
    spec.tags.labels = {6, 7, 8, 9};
    spec.tags.unclipped = {8};
    spec.tags.styles = {scene::TagStyleSpec{{9}, glm::vec3(1.0f, 0.0f, 0.0f)}};
    spec.fade.labels = {8};
    spec.camera.frame = scene::CameraFrameSpec{{9}, {}, 1.5};
    const scene::Scene built = scene::build(spec);
    ASSERT_TRUE(built.labelTable.has_value());

    const scene::SceneSpec portable = scene::portableSpec(built.spec, *built.labelTable, "table");
    const std::string text = scene::presetText(portable, dir / "portable.json");
    EXPECT_EQ(text.find("\"8"), std::string::npos) << text;
    EXPECT_NE(text.find("\"Ventricle_L,Ventricle_R,Hippocampus_L,Hippocampus_R\""),
              std::string::npos)
        << text;
    // A framed camera's target and zoom are the subject's, not the preset's.
    EXPECT_EQ(text.find("\"zoom\""), std::string::npos) << text;
    EXPECT_NE(text.find("\"margin\": 1.5"), std::string::npos) << text;
    scene::savePreset(portable, dir / "portable.json");

    const scene::Scene again = scene::build(scene::loadPreset(dir / "portable.json"));
    EXPECT_EQ(again.spec.clip.objects.at(0).labels, built.spec.clip.objects.at(0).labels);
    EXPECT_EQ(again.spec.tags.labels, built.spec.tags.labels);
    EXPECT_EQ(again.spec.tags.unclipped, built.spec.tags.unclipped);
    EXPECT_EQ(again.spec.tags.styles.at(0).labels, built.spec.tags.styles.at(0).labels);
    EXPECT_EQ(again.spec.fade.labels, built.spec.fade.labels);
    EXPECT_EQ(again.camera.target, built.camera.target);
    EXPECT_EQ(again.camera.zoom, built.camera.zoom);

    // An ID the table has no name for cannot be written by name.
    scene::SceneSpec unnamed = built.spec;
    unnamed.fade.labels = {42};
    try {
        scene::portableSpec(unnamed, *built.labelTable, "labels.nii.txt");
        FAIL() << "an unnamed label was written";
    } catch (const Error& e) {
        EXPECT_STREQ(
            e.what(),
            "labels.nii.txt: label 42 has no name, and a portable preset names its labels");
    }
}

/// The corners of the box of the voxels of `ids`, world mm, found by scanning the label map.
std::vector<glm::dvec3> boxCorners(const io::LabelMap& labels, const std::set<int>& ids)
{
    glm::dvec3 lo(1e9);
    glm::dvec3 hi(-1e9);
    const glm::ivec3 d = labels.grid.dims;
    for (int z = 0; z < d.z; ++z)
        for (int y = 0; y < d.y; ++y)
            for (int x = 0; x < d.x; ++x)
                if (ids.count(labels.labels[std::size_t(x + d.x * (y + d.y * z))])) {
                    lo = glm::min(lo, glm::dvec3(x, y, z) - 0.5);
                    hi = glm::max(hi, glm::dvec3(x, y, z) + 0.5);
                }
    std::vector<glm::dvec3> corners;
    for (int c = 0; c < 8; ++c)
        corners.push_back(glm::dvec3(
            labels.grid.worldFromVoxel *
            glm::dvec4((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z, 1.0)));
    return corners;
}

TEST(CameraFrameTest, TheBoxIsCentredAndFillsTheViewWithTheMarginFromAnyAngle)
{
    const auto dir = test::scratchDir("CameraFrameTest.Fill");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    const io::Phantom phantom = io::makePhantom(48);
    const auto corners = boxCorners(phantom.labels, {kHippocampusL, kHippocampusR});
    for (const auto& [azimuth, elevation, size] :
         {std::tuple{0.0, 0.0, glm::ivec2(512, 512)}, std::tuple{60.0, 20.0, glm::ivec2(640, 360)},
          std::tuple{-120.0, -45.0, glm::ivec2(300, 500)}}) {
        scene::SceneSpec spec;
        spec.volume = files.volume;
        spec.labels = files.labels;
        spec.camera.azimuthDeg = azimuth;
        spec.camera.elevationDeg = elevation;
        spec.camera.zoom = 3.0; // replaced by the frame's
        spec.render.size = size;
        spec.camera.frame = scene::CameraFrameSpec{{}, {"Hippocampus_L", "Hippocampus_R"}, 1.25};
        const scene::Scene built = scene::build(spec);
        const double aspect = double(size.x) / size.y;
        const glm::dmat4 clipFromWorld =
            built.camera.clipFromView(aspect, 1000.0) * built.camera.viewFromWorld();
        glm::dvec3 centre(0.0);
        double extent = 0.0;
        for (const glm::dvec3& corner : corners) {
            centre += corner / 8.0;
            const glm::dvec4 clip = clipFromWorld * glm::dvec4(corner, 1.0);
            extent = std::max({extent, std::abs(clip.x / clip.w), std::abs(clip.y / clip.w)});
        }
        const glm::dvec4 c = clipFromWorld * glm::dvec4(centre, 1.0);
        EXPECT_NEAR(c.x / c.w, 0.0, 1e-9) << azimuth;
        EXPECT_NEAR(c.y / c.w, 0.0, 1e-9) << azimuth;
        EXPECT_NEAR(extent, 1.0 / 1.25, 1e-9) << azimuth;
        EXPECT_EQ(built.camera.azimuthDeg, azimuth);
        EXPECT_EQ(built.camera.elevationDeg, elevation);
    }
}

TEST(CameraFrameTest, TheVolumeFrameAndItsPresetFormReadBack)
{
    const auto dir = test::scratchDir("CameraFrameTest.Volume");
    const test::PhantomFiles files = test::writePhantomFiles(dir);
    const auto preset = writePreset(dir, R"("camera": {"azimuth": 30, "frame": "volume"})");
    const scene::SceneSpec spec = specFor(preset, files);
    ASSERT_TRUE(spec.camera.frame.has_value());
    EXPECT_TRUE(spec.camera.frame->volume());
    const scene::Scene built = scene::build(spec);
    const io::Phantom phantom = io::makePhantom(48);
    const glm::dvec3 centre = phantom.volume.grid.centreWorld();
    EXPECT_NEAR(glm::length(built.camera.target - centre), 0.0, 1e-9);
    // The whole box fits: a zoom above 1 (the default distance fits the bounding sphere).
    EXPECT_GT(built.camera.zoom, 1.0);
    EXPECT_NE(scene::presetText(built.spec, dir / "again.json").find("\"frame\": \"volume\""),
              std::string::npos);

    for (const char* bad :
         {R"("camera": {"frame": "labels"})", R"("camera": {"frame": {"margin": 2}})",
          R"("camera": {"frame": {"labels": "8", "margin": 0}})",
          R"("camera": {"frame": {"labels": [8.5]}})"})
        EXPECT_THROW(scene::loadPreset(writePreset(dir, bad)), Error) << bad;

    // Labels the map lacks: nothing to frame, named.
    scene::SceneSpec absent = spec;
    absent.camera.frame = scene::CameraFrameSpec{{200}, {}, 1.2};
    try {
        scene::build(absent);
        FAIL() << "framed on an absent label";
    } catch (const scene::SpecError& e) {
        EXPECT_EQ(e.field(), "camera.frame.labels");
        EXPECT_NE(std::string(e.problem()).find("no voxel of label 200"), std::string::npos);
    }
}

} // namespace
