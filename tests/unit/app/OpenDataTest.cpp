// What the viewer makes of dropped files (app/viewer/OpenData): their kind by content, and the
// scene spec that opening them makes. No window, no GL.

#include "OpenData.h"

#include "SceneTestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/RawImage.h"

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

namespace fs = std::filesystem;
using namespace volclip;
using app::DataFile;
using app::DataKind;

namespace {

DataKind kindOf(const fs::path& path)
{
    return app::classifyData(path).kind;
}

io::RawImage int16Image(glm::ivec3 dims, const std::function<int(int, int, int)>& value)
{
    io::RawImage raw;
    raw.grid.dims = dims;
    raw.type = io::ScalarType::Int16;
    raw.bytes.resize(std::size_t(dims.x) * dims.y * dims.z * 2);
    std::size_t i = 0;
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x, ++i) {
                const auto v = std::int16_t(value(x, y, z));
                std::memcpy(raw.bytes.data() + 2 * i, &v, 2);
            }
    return raw;
}

std::string errorOf(const fs::path& path)
{
    try {
        app::classifyData(path);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

} // namespace

TEST(OpenDataTest, LabelMapsAreToldFromVolumesByTheirContent)
{
    // Regions of one value: a label map. Noise, or negative values: not.
    const glm::ivec3 dims(20, 10, 4);
    EXPECT_TRUE(app::looksLikeLabelMap(int16Image(dims, [](int x, int, int) { return x / 5; })));
    EXPECT_FALSE(app::looksLikeLabelMap(
        int16Image(dims, [](int x, int y, int z) { return (x * 7919 + y * 104729 + z) % 97; })));
    EXPECT_FALSE(app::looksLikeLabelMap(int16Image(dims, [](int x, int, int) { return -x / 5; })));
    EXPECT_FALSE(app::looksLikeLabelMap(int16Image(dims, [](int, int, int) { return 0; })));
    io::RawImage floats = int16Image(dims, [](int x, int, int) { return x / 5; });
    floats.type = io::ScalarType::Float32;
    floats.bytes.assign(std::size_t(dims.x) * dims.y * dims.z * 4, 0);
    EXPECT_FALSE(app::looksLikeLabelMap(floats));
}

TEST(OpenDataTest, FilesAreClassifiedByTheDocumentedRule)
{
    const fs::path dir = test::scratchDir("open-data-kinds");
    const test::PhantomFiles phantom = test::writePhantomFiles(dir);
    EXPECT_EQ(kindOf(phantom.volume), DataKind::Volume);
    EXPECT_EQ(kindOf(phantom.labels), DataKind::LabelMap); // a label table beside it
    // Without its table, by its content.
    fs::create_directories(dir / "bare");
    fs::copy_file(phantom.labels, dir / "bare" / "seg.nii.gz");
    EXPECT_EQ(kindOf(dir / "bare" / "seg.nii.gz"), DataKind::LabelMap);
    // Folders and DICOMDIRs are DICOM (the folder), meshes and presets by their extension.
    EXPECT_EQ(kindOf(dir / "bare"), DataKind::Dicom);
    std::ofstream(dir / "bare" / "DICOMDIR") << "x";
    const DataFile dicomdir = app::classifyData(dir / "bare" / "DICOMDIR");
    EXPECT_EQ(dicomdir.kind, DataKind::Dicom);
    EXPECT_EQ(dicomdir.path, dir / "bare");
    std::ofstream(dir / "hippocampi.STL") << "solid x\nendsolid x\n";
    EXPECT_EQ(kindOf(dir / "hippocampi.STL"), DataKind::Mesh);
    std::ofstream(dir / "scene.json") << "{}";
    EXPECT_EQ(kindOf(dir / "scene.json"), DataKind::Preset);
    // Anything else: one line naming the file.
    std::ofstream(dir / "notes.txt") << "hello";
    EXPECT_NE(errorOf(dir / "notes.txt").find("notes.txt: unknown kind of file"), std::string::npos)
        << errorOf(dir / "notes.txt");
    EXPECT_NE(errorOf(dir / "gone.nii").find("gone.nii: no such file"), std::string::npos);
    std::ofstream(dir / "broken.nii.gz") << "not gzip";
    EXPECT_NE(errorOf(dir / "broken.nii.gz").find("broken.nii.gz"), std::string::npos);
}

TEST(OpenDataTest, MricronAtlasesAreLabelMapsAndTemplatesVolumes)
{
    VOLCLIP_REQUIRE_MRICRON(ch2, "ch2.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(ch2bet, "ch2bet.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    VOLCLIP_REQUIRE_MRICRON(harvard, "HarvardOxford-cort-maxprob-thr0-1mm.nii.gz");
    EXPECT_EQ(kindOf(ch2), DataKind::Volume);
    EXPECT_EQ(kindOf(ch2bet), DataKind::Volume);
    EXPECT_EQ(kindOf(harvard), DataKind::LabelMap); // no table beside it: by content
    // AAL without its tables beside it: by content too.
    const fs::path dir = test::scratchDir("open-data-mricron");
    fs::copy_file(aal, dir / "atlas.nii.gz", fs::copy_options::overwrite_existing);
    EXPECT_EQ(kindOf(dir / "atlas.nii.gz"), DataKind::LabelMap);
    fs::copy_file(ch2, dir / "t1.nii.gz", fs::copy_options::overwrite_existing);
    EXPECT_EQ(kindOf(dir / "t1.nii.gz"), DataKind::Volume);
}

TEST(OpenDataTest, OpeningMakesTheSpecTheDocsDescribe)
{
    scene::SceneSpec shown;
    shown.volume = "a.nii.gz";
    shown.labels = "a-labels.nii.gz";
    shown.render.size = {300, 200};
    shown.clip.objects.push_back(scene::ClipObjectSpec::ofLabels({3}));
    shown.tags.enabled = true;

    // A label map more: added, the rest kept.
    scene::SceneSpec more = app::specWithData(shown, {{"lesions.nii.gz", DataKind::LabelMap}});
    EXPECT_EQ(more.labels, shown.labels);
    ASSERT_EQ(more.moreLabels.size(), 1u);
    EXPECT_EQ(more.moreLabels[0], "lesions.nii.gz");
    EXPECT_EQ(more.clip, shown.clip);
    EXPECT_TRUE(more.tags.enabled);
    // The same label map again adds nothing.
    EXPECT_EQ(app::specWithData(more, {{"lesions.nii.gz", DataKind::LabelMap}}), more);

    // A mesh: one clip object more.
    const scene::SceneSpec meshed = app::specWithData(shown, {{"cut.stl", DataKind::Mesh}});
    ASSERT_EQ(meshed.clip.objects.size(), 2u);
    EXPECT_EQ(meshed.clip.objects[1], scene::ClipObjectSpec::ofMesh("cut.stl"));

    // A volume with its label map: a new scene of both, the window's size kept.
    const scene::SceneSpec fresh = app::specWithData(
        shown, {{"b.nii.gz", DataKind::Volume}, {"b-labels.nii.gz", DataKind::LabelMap}});
    EXPECT_EQ(fresh.volume, "b.nii.gz");
    EXPECT_EQ(fresh.labels, "b-labels.nii.gz");
    EXPECT_TRUE(fresh.moreLabels.empty());
    EXPECT_TRUE(fresh.clip.objects.empty());
    EXPECT_FALSE(fresh.tags.enabled);
    EXPECT_EQ(fresh.render.size, shown.render.size);
    // A series of a DICOM folder.
    const scene::SceneSpec series = app::specWithData(shown, {{"cd", DataKind::Volume, "3"}});
    EXPECT_EQ(series.volume, "cd");
    EXPECT_EQ(series.series, "3");
    EXPECT_TRUE(series.labels.empty());

    // Two volumes do not make one scene.
    try {
        app::specWithData(shown, {{"b.nii.gz", DataKind::Volume}, {"c.nii.gz", DataKind::Volume}});
        ADD_FAILURE() << "two volumes opened";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("several volumes at once (b.nii.gz, c.nii.gz)"),
                  std::string::npos)
            << e.what();
    }
}

TEST(OpenDataTest, RecentFilesComeNewestFirstWithoutRepeats)
{
    const fs::path dir = test::scratchDir("open-data-recent");
    setenv("XDG_CONFIG_HOME", (dir / "config").c_str(), 1);
    EXPECT_EQ(app::recentFilesPath(), dir / "config" / "volclip" / "recent.txt");
    EXPECT_TRUE(app::readRecentFiles().empty());
    app::rememberRecentFiles({"/data/a.nii.gz", "/data/b.nii.gz"});
    const auto list = app::rememberRecentFiles({"/data/c.stl", "/data/a.nii.gz"});
    const std::vector<fs::path> expected{"/data/c.stl", "/data/a.nii.gz", "/data/b.nii.gz"};
    EXPECT_EQ(list, expected);
    EXPECT_EQ(app::readRecentFiles(), expected);
    for (int i = 0; i < 20; ++i) app::rememberRecentFiles({"/data/" + std::to_string(i)});
    EXPECT_EQ(app::readRecentFiles().size(), app::kRecentFiles);
    EXPECT_EQ(app::readRecentFiles().front(), "/data/19");
    unsetenv("XDG_CONFIG_HOME");
}
