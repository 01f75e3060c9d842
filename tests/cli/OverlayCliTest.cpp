// Overlays from the command line: --overlay and its options, one for every overlay or one for
// each, kept in a saved preset and laid over a preset's overlays. (The refusals are in the
// bad-input catalogue, BadInputCatalogueTest.)

#include "CliRun.h"
#include "TestData.h"

#include "volclip/io/NiftiWriter.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <vector>

namespace fs = std::filesystem;
namespace io = volclip::io;
namespace test = volclip::test;

namespace {

using test::CliRun;
using test::runVolclip;

/// A 20^3 float overlay of 2 mm voxels about the origin (inside the demo volume, Colin27 or the
/// phantom): `value` within 12 mm of the centre, NaN elsewhere.
void writeOverlay(const fs::path& file, float value)
{
    io::RawImage raw;
    raw.type = io::ScalarType::Float32;
    raw.grid.dims = glm::ivec3(20);
    raw.grid.worldFromVoxel = glm::dmat4(1.0);
    for (int axis = 0; axis < 3; ++axis) raw.grid.worldFromVoxel[axis][axis] = 2.0;
    raw.grid.worldFromVoxel[3] = glm::dvec4(-19.0, -19.0, -19.0, 1.0);
    std::vector<float> values;
    for (int z = 0; z < 20; ++z)
        for (int y = 0; y < 20; ++y)
            for (int x = 0; x < 20; ++x)
                values.push_back(std::hypot(x - 9.5, y - 9.5, z - 9.5) * 2.0 < 12.0
                                     ? value
                                     : std::numeric_limits<float>::quiet_NaN());
    const auto* first = reinterpret_cast<const std::uint8_t*>(values.data());
    raw.bytes.assign(first, first + values.size() * sizeof(float));
    io::writeNifti(raw, file);
}

nlohmann::json presetAt(const fs::path& file)
{
    std::ifstream in(file);
    return nlohmann::json::parse(in);
}

TEST(OverlayCliTest, OverlayOptionsGoToEveryOverlayOrOneEachAndIntoTheSavedPreset)
{
    const fs::path dir = test::scratchDir("cli-overlay-flags");
    writeOverlay(dir / "a.nii", 4.0f);
    writeOverlay(dir / "b.nii.gz", -2.0f);
    std::ofstream(dir / "map.csv") << "value,colour\n0,#200000\n1,#ff4000\n";
    const CliRun run = runVolclip(
        dir, "render --size 32x32 --output out.png --overlay a.nii --overlay b.nii.gz "
             "--overlay-colours hot --overlay-colours map.csv --overlay-negative-colours cool "
             "--overlay-threshold 1,3 --overlay-threshold 0.5 --overlay-opacity 0.25 "
             "--overlay-style on-top --overlay-frame 0 --overlay-unclipped --colour-bar on "
             "--save-preset saved.json");
    ASSERT_EQ(run.exitCode, 0) << run.err;
    const nlohmann::json saved = presetAt(dir / "saved.json");
    ASSERT_EQ(saved["overlays"].size(), 2u) << saved.dump();
    const nlohmann::json& a = saved["overlays"][0];
    const nlohmann::json& b = saved["overlays"][1];
    EXPECT_EQ(a["file"], "a.nii");
    EXPECT_EQ(b["file"], "b.nii.gz");
    EXPECT_EQ(a["colours"], "hot");
    EXPECT_EQ(b["colours"], "map.csv");
    for (const nlohmann::json* overlay : {&a, &b}) {
        EXPECT_EQ((*overlay)["negative_colours"], "cool");
        EXPECT_EQ((*overlay)["opacity"].get<double>(), double(0.25f));
        EXPECT_EQ((*overlay)["style"], "on-top");
        EXPECT_EQ((*overlay)["frame"], 0);
        EXPECT_EQ((*overlay)["clipped"], false);
    }
    EXPECT_EQ(a["threshold"], nlohmann::json({1.0, 3.0}));
    EXPECT_EQ(b["threshold"], 0.5) << "LO alone: the high threshold left to its default";
    EXPECT_EQ(saved["render"]["colour_bar"], true);

    // The preset's overlays come back; options given over them apply to them.
    ASSERT_EQ(runVolclip(dir, "render --preset saved.json --size 32x32 --output again.png "
                              "--overlay-opacity 0.75 --overlay-style blend --save-preset "
                              "again.json")
                  .exitCode,
              0);
    const nlohmann::json again = presetAt(dir / "again.json");
    ASSERT_EQ(again["overlays"].size(), 2u);
    EXPECT_EQ(again["overlays"][1]["colours"], "map.csv");
    EXPECT_EQ(again["overlays"][1]["threshold"], 0.5);
    for (const nlohmann::json& overlay : again["overlays"]) {
        EXPECT_EQ(overlay["opacity"].get<double>(), double(0.75f));
        EXPECT_EQ(overlay["style"], "blend");
    }
    // --overlay replaces the preset's overlays.
    ASSERT_EQ(runVolclip(dir, "render --preset saved.json --size 32x32 --output one.png "
                              "--overlay b.nii.gz --colour-bar off --save-preset one.json")
                  .exitCode,
              0);
    const nlohmann::json one = presetAt(dir / "one.json");
    ASSERT_EQ(one["overlays"].size(), 1u);
    EXPECT_EQ(one["overlays"][0]["file"], "b.nii.gz");
    EXPECT_EQ(one["overlays"][0]["colours"], "hot");
    EXPECT_FALSE(one["overlays"][0].contains("threshold"));
    EXPECT_EQ(one["render"]["colour_bar"], false);
}

} // namespace
