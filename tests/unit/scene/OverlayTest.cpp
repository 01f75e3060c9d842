// Overlays in the scene model: the builder reads an overlay's values (NaN kept) and re-reads
// them only when its file or frame changes, derives the thresholds it is not given, takes its
// colour maps from built-in names or colour table files, and refuses what cannot be shown,
// naming the spec field; validate's checks; overlays in presets.

#include "OverlayTestData.h"
#include "SceneTestData.h"

#include "volclip/core/Error.h"
#include "volclip/scene/Overlays.h"
#include "volclip/scene/Preset.h"
#include "volclip/scene/Scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

using namespace volclip;
namespace fs = std::filesystem;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const fs::path kMricronLut = "/usr/share/mricron/lut";

/// The SpecError `run` throws, or a failure.
template <class Run>
scene::SpecError specErrorOf(Run run)
{
    try {
        run();
    } catch (const scene::SpecError& e) {
        return e;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "not a SpecError: " << e.what();
        return scene::SpecError("", "");
    }
    ADD_FAILURE() << "no SpecError";
    return scene::SpecError("", "");
}

bool contains(const std::string& text, const std::string& part)
{
    return text.find(part) != std::string::npos;
}

/// The largest |value| of the z-map's voxels that have one, from its image.
float zMapMaxAbs()
{
    const io::RawImage raw = test::zMapImage();
    float maxAbs = 0.0f;
    for (std::size_t i = 0; i < raw.grid.voxelCount(); ++i)
        if (!std::isnan(raw.value(i))) maxAbs = std::max(maxAbs, float(std::abs(raw.value(i))));
    return maxAbs;
}

/// A float image on a 12^3 2 mm grid about the origin, every voxel `value`.
io::RawImage uniformImage(float value)
{
    io::RawImage raw;
    raw.type = io::ScalarType::Float32;
    raw.grid.dims = glm::ivec3(12);
    raw.grid.worldFromVoxel = glm::dmat4(1.0);
    for (int axis = 0; axis < 3; ++axis) raw.grid.worldFromVoxel[axis][axis] = 2.0;
    raw.grid.worldFromVoxel[3] = glm::dvec4(-11.0, -11.0, -11.0, 1.0);
    const std::vector<float> values(raw.grid.voxelCount(), value);
    raw.bytes = test::bytesOfFloats(values);
    return raw;
}

/// A 4D NIfTI file (uncompressed) of `frames` frames of uniformImage, frame f holding f + 1:
/// the writer's 3D file of frame 0 with its header made 4D and the other frames after it.
void writeFramesFile(const fs::path& file, int frames)
{
    io::writeNifti(uniformImage(1.0f), file);
    std::fstream out(file, std::ios::binary | std::ios::in | std::ios::out);
    const std::int16_t rank = 4;
    const auto count = std::int16_t(frames);
    out.seekp(40);
    out.write(reinterpret_cast<const char*>(&rank), sizeof rank);
    out.seekp(48);
    out.write(reinterpret_cast<const char*>(&count), sizeof count);
    out.seekp(0, std::ios::end);
    for (int f = 1; f < frames; ++f) {
        const io::RawImage frame = uniformImage(float(f + 1));
        out.write(reinterpret_cast<const char*>(frame.bytes.data()), long(frame.bytes.size()));
    }
    ASSERT_TRUE(out.good()) << file;
}

class OverlayBuildTest : public ::testing::Test {
protected:
    void SetUp() override
    {
        dir_ = test::scratchDir(std::string("OverlayBuildTest-") +
                                ::testing::UnitTest::GetInstance()->current_test_info()->name());
        files_ = test::writePhantomFiles(dir_);
        zmap_ = dir_ / "zmap.nii.gz";
        test::writeZMapFile(zmap_);
        spec_.volume = files_.volume;
        spec_.render.size = {32, 32};
        scene::OverlaySpec overlay;
        overlay.file = zmap_;
        spec_.overlays = {overlay};
    }

    fs::path dir_;
    test::PhantomFiles files_;
    fs::path zmap_;
    scene::SceneSpec spec_;
};

TEST_F(OverlayBuildTest, TheBuilderReadsAnOverlayWithItsNaNKept)
{
    const scene::Scene built = scene::build(spec_);
    ASSERT_EQ(built.overlays.overlays.size(), 1u);
    const render::Overlay& overlay = built.overlays.overlays[0];
    ASSERT_TRUE(overlay.volume);
    const render::OverlayVolume& volume = *overlay.volume;
    const io::Grid grid = test::mni2mmGrid();
    EXPECT_EQ(volume.grid.dims, grid.dims);
    EXPECT_EQ(volume.grid.worldFromVoxel, grid.worldFromVoxel) << "on its own grid, not resampled";
    ASSERT_EQ(volume.values.size(), grid.voxelCount());
    // NaN exactly outside the mask, the map's values inside it.
    std::size_t wrongNaN = 0;
    std::size_t wrongValue = 0;
    for (int z = 0; z < grid.dims.z; ++z)
        for (int y = 0; y < grid.dims.y; ++y)
            for (int x = 0; x < grid.dims.x; ++x) {
                const glm::dvec3 world(grid.worldFromVoxel * glm::dvec4(x, y, z, 1.0));
                const float value = volume.values[grid.index(x, y, z)];
                if (std::isnan(value) == test::inZMapMask(world)) ++wrongNaN;
                if (!std::isnan(value) && std::abs(value - float(test::zMapValueAt(world))) > 1e-5f)
                    ++wrongValue;
            }
    EXPECT_EQ(wrongNaN, 0u);
    EXPECT_EQ(wrongValue, 0u);
    EXPECT_FLOAT_EQ(volume.maxAbs, zMapMaxAbs());
    EXPECT_TRUE(volume.hasNegative);
    EXPECT_EQ(overlay.positive, render::builtinColourMap(render::ColourMapName::Hot));
    EXPECT_EQ(overlay.negative, render::builtinColourMap(render::ColourMapName::BlueGreen));
    EXPECT_EQ(overlay.opacity, 0.5f);
    EXPECT_EQ(overlay.mode, render::OverlayMode::Blend);
    EXPECT_TRUE(overlay.clipped);
}

TEST_F(OverlayBuildTest, ThresholdsNotGivenComeFromTheLargestValue)
{
    const float maxAbs = zMapMaxAbs();
    ASSERT_GT(maxAbs, 4.0f) << "the z-map's peaks are near 6";
    const auto thresholds = [&](std::optional<float> low, std::optional<float> high) {
        scene::SceneSpec spec = spec_;
        spec.overlays[0].low = low;
        spec.overlays[0].high = high;
        const render::Overlay overlay = scene::build(spec).overlays.overlays.at(0);
        return std::pair{overlay.low, overlay.high};
    };
    EXPECT_EQ(thresholds({}, {}), std::pair(0.5f * maxAbs, maxAbs));
    EXPECT_EQ(thresholds(2.0f, {}), std::pair(2.0f, maxAbs));
    EXPECT_EQ(thresholds(100.0f, {}), std::pair(100.0f, 100.0f))
        << "a low threshold above every value: the high one is no lower";
    EXPECT_EQ(thresholds({}, 1.0f), std::pair(1.0f, 1.0f))
        << "a high threshold below half the largest value: the low one is no higher";
    EXPECT_EQ(thresholds({}, 2.0f * maxAbs), std::pair(0.5f * maxAbs, 2.0f * maxAbs));
    EXPECT_EQ(thresholds(1.5f, 2.5f), std::pair(1.5f, 2.5f));
}

TEST_F(OverlayBuildTest, ALookChangeReadsNothingAgainAndAFrameChangeDoes)
{
    scene::SceneBuilder builder;
    const scene::Scene first = builder.build(spec_);
    EXPECT_EQ(builder.counts().overlayReads, 1);
    const int volumeReads = builder.counts().volumeReads;

    scene::SceneSpec look = spec_;
    scene::OverlaySpec& overlay = look.overlays[0];
    overlay.colours = "viridis";
    overlay.negativeColours = "cool";
    overlay.low = 1.0f;
    overlay.high = 3.0f;
    overlay.opacity = 0.8f;
    overlay.mode = render::OverlayMode::OnTop;
    overlay.clipped = false;
    look.render.colourBar = true;
    // The same file again, in a look of its own: one read serves both.
    look.overlays.push_back(spec_.overlays[0]);
    const scene::Scene second = builder.build(look);
    EXPECT_EQ(builder.counts().overlayReads, 1);
    EXPECT_EQ(builder.counts().volumeReads, volumeReads);
    ASSERT_EQ(second.overlays.overlays.size(), 2u);
    EXPECT_EQ(second.overlays.overlays[0].volume, first.overlays.overlays[0].volume);
    EXPECT_EQ(second.overlays.overlays[1].volume, first.overlays.overlays[0].volume);
    const render::Overlay& changed = second.overlays.overlays[0];
    EXPECT_EQ(changed.positive, render::builtinColourMap(render::ColourMapName::Viridis));
    EXPECT_EQ(changed.negative, render::builtinColourMap(render::ColourMapName::Cool));
    EXPECT_EQ(changed.low, 1.0f);
    EXPECT_EQ(changed.high, 3.0f);
    EXPECT_EQ(changed.opacity, 0.8f);
    EXPECT_EQ(changed.mode, render::OverlayMode::OnTop);
    EXPECT_FALSE(changed.clipped);
    EXPECT_EQ(second.spec.overlays, look.overlays) << "the spec kept is the one given";

    // Another frame of a 4D file is another read; going back to one read before is not.
    const fs::path series = dir_ / "series.nii";
    writeFramesFile(series, 3);
    scene::SceneSpec framed = spec_;
    framed.overlays[0].file = series;
    framed.overlays[0].frame = 1;
    EXPECT_EQ(builder.build(framed).overlays.overlays[0].volume->values.front(), 2.0f);
    framed.overlays[0].frame = 2;
    EXPECT_EQ(builder.build(framed).overlays.overlays[0].volume->values.front(), 3.0f);
    EXPECT_EQ(builder.counts().overlayReads, 3);
    framed.overlays[0].frame = 2;
    framed.overlays[0].opacity = 0.1f;
    builder.build(framed);
    EXPECT_EQ(builder.counts().overlayReads, 3);
}

TEST_F(OverlayBuildTest, ValuesInMemoryAreTakenAsGivenAndNotCountedAsReads)
{
    auto data = std::make_shared<render::OverlayVolume>(test::zMapOverlayVolume());
    scene::SceneSpec spec = spec_;
    spec.overlays[0].file = "z-map array";
    spec.overlays[0].data = data;
    scene::SceneBuilder builder;
    const scene::Scene built = builder.build(spec);
    EXPECT_EQ(built.overlays.overlays.at(0).volume, data) << "summarized already: no copy";
    EXPECT_EQ(builder.counts().overlayReads, 0);
    // Values not summarized yet are summarized (the thresholds' defaults need their maximum).
    auto raw = std::make_shared<render::OverlayVolume>(*data);
    raw->maxAbs = 0.0f;
    spec.overlays[0].data = raw;
    const render::Overlay overlay = builder.build(spec).overlays.overlays.at(0);
    EXPECT_FLOAT_EQ(overlay.volume->maxAbs, data->maxAbs);
    EXPECT_FLOAT_EQ(overlay.high, data->maxAbs);
}

TEST_F(OverlayBuildTest, WhatCannotBeShownIsRefusedNamingTheFieldAndTheFile)
{
    scene::SceneBuilder builder;
    builder.build(spec_);
    const scene::SceneBuilder::Counts before = builder.counts();

    // Away from the volume: the phantom's box is about the origin, 48 mm wide.
    io::RawImage far = uniformImage(1.0f);
    far.grid.worldFromVoxel[3] = glm::dvec4(500.0, 500.0, 500.0, 1.0);
    io::writeNifti(far, dir_ / "far.nii");
    scene::SceneSpec spec = spec_;
    spec.overlays.push_back(spec_.overlays[0]);
    spec.overlays[1].file = dir_ / "far.nii";
    scene::SpecError e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[1].file");
    EXPECT_TRUE(contains(e.problem(), "far.nii")) << e.what();
    EXPECT_TRUE(contains(e.problem(), "does not overlap the volume")) << e.what();

    // A 4D file without a frame, and a frame it does not have.
    writeFramesFile(dir_ / "series.nii", 3);
    spec = spec_;
    spec.overlays[0].file = dir_ / "series.nii";
    e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[0].frame");
    EXPECT_TRUE(contains(e.problem(), "series.nii has 3 frames")) << e.what();
    spec.overlays[0].frame = 3;
    e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[0].frame");
    EXPECT_TRUE(contains(e.problem(), "frame 3 asked for")) << e.what();
    spec.overlays[0].file = zmap_;
    spec.overlays[0].frame = 1;
    EXPECT_EQ(specErrorOf([&] { builder.build(spec); }).field(), "overlays[0].frame")
        << "a 3D file has frame 0 alone";

    // No value at all.
    io::writeNifti(uniformImage(kNaN), dir_ / "empty.nii");
    spec = spec_;
    spec.overlays[0].file = dir_ / "empty.nii";
    e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[0].file");
    EXPECT_TRUE(contains(e.problem(), "empty.nii: has no value")) << e.what();

    // Colour maps that are neither a built-in name nor a colour table.
    spec = spec_;
    spec.overlays[0].colours = "fire";
    e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[0].colours");
    EXPECT_TRUE(contains(e.problem(), "\"fire\"")) << e.what();
    EXPECT_TRUE(contains(e.problem(), "hot, cool, viridis, red-yellow, blue-green, grey"))
        << e.what();
    std::ofstream(dir_ / "short.lut", std::ios::binary) << std::string(700, '\x10');
    spec = spec_;
    spec.overlays[0].negativeColours = (dir_ / "short.lut").string();
    e = specErrorOf([&] { builder.build(spec); });
    EXPECT_EQ(e.field(), "overlays[0].negative_colours");
    EXPECT_TRUE(contains(e.problem(), "short.lut")) << e.what();
    EXPECT_TRUE(contains(e.problem(), "this one has 700")) << e.what();

    // An infinite value.
    io::RawImage infinite = uniformImage(1.0f);
    const float inf = std::numeric_limits<float>::infinity();
    std::memcpy(infinite.bytes.data() + 40, &inf, sizeof inf);
    io::writeNifti(infinite, dir_ / "infinite.nii");
    spec = spec_;
    spec.overlays[0].file = dir_ / "infinite.nii";
    try {
        builder.build(spec);
        ADD_FAILURE() << "an infinite value was taken";
    } catch (const Error& error) {
        EXPECT_TRUE(contains(error.what(), "infinite.nii: holds an infinite value"))
            << error.what();
    }

    // A failed build keeps what the builder had: no read counted, the overlay read before.
    EXPECT_EQ(builder.counts().overlayReads, before.overlayReads);
    builder.build(spec_);
    EXPECT_EQ(builder.counts().overlayReads, before.overlayReads)
        << "the overlay read before is still there";
}

TEST(OverlayColourTableTest, AnMricronLutIsItsBytes)
{
    const fs::path lut = kMricronLut / "NIH.lut";
    VOLCLIP_REQUIRE_FILE(lut, "mricron-data");
    std::ifstream in(lut, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_EQ(bytes.size(), 768u);
    const render::ColourMap map = scene::colourMapOf(lut.string(), "overlays[0].colours");
    for (std::size_t i = 0; i < 256; ++i)
        for (std::size_t c = 0; c < 3; ++c)
            ASSERT_EQ(map.colours[i][int(c)],
                      float(static_cast<unsigned char>(bytes[c * 256 + i])) / 255.0f)
                << "entry " << i << " channel " << c;
    // ImageJ's form, the same planes after a 32-byte header.
    const fs::path dir = test::scratchDir("OverlayColourTableTest-lut");
    std::ofstream(dir / "imagej.lut", std::ios::binary) << std::string(32, 'I') + bytes;
    EXPECT_EQ(scene::readColourTable(dir / "imagej.lut"), map);
    // MRIcron's text form: its lines are the entries.
    const fs::path text = kMricronLut / "red_otto.lut";
    VOLCLIP_REQUIRE_FILE(text, "mricron-data");
    const render::ColourMap red = scene::readColourTable(text);
    EXPECT_EQ(red.colours[1], glm::vec3(128.0f, 0.0f, 0.0f) / 255.0f) << "S 1 128 0 0";
    std::ofstream(dir / "cut.lut") << "* s=byte\tindex\tred\tgreen\tblue\nS\t0\t0\t0\t0\n";
    EXPECT_THROW(scene::readColourTable(dir / "cut.lut"), Error) << "one entry of 256";
    // Every LUT mricron-data ships reads (the atlases' ones beside the templates too).
    for (const fs::path& folder : {kMricronLut, fs::path(test::kMricronTemplates)})
        for (const auto& entry : fs::directory_iterator(folder)) {
            if (entry.path().extension() == ".lut") {
                EXPECT_NO_THROW(scene::readColourTable(entry.path())) << entry.path();
            }
        }
}

TEST(OverlayColourTableTest, ACsvTableSpreadsItsColoursFromItsLowestValueToItsHighest)
{
    const fs::path dir = test::scratchDir("OverlayColourTableTest-csv");
    // A header, unsorted points, blanks and a CRLF line end.
    std::ofstream(dir / "map.csv") << "value,colour\n10, #0000ff\r\n\n0,#ff0000\n5,#00ff00\n";
    const render::ColourMap map = scene::readColourTable(dir / "map.csv");
    EXPECT_EQ(map.colours.front(), glm::vec3(1.0f, 0.0f, 0.0f));
    EXPECT_EQ(map.colours.back(), glm::vec3(0.0f, 0.0f, 1.0f));
    // Entry i is at value 10 * i / 255: green peaks at 5, between entries 127 and 128.
    EXPECT_NEAR(map.colours[127].g, 1.0f - (5.0f - 10.0f * 127.0f / 255.0f) / 5.0f, 1e-5f);
    EXPECT_NEAR(map.colours[64].r, 1.0f - (10.0f * 64.0f / 255.0f) / 5.0f, 1e-5f);
    EXPECT_EQ(map.colours[64].b, 0.0f);
    EXPECT_EQ(scene::colourMapOf((dir / "map.csv").string(), "f"), map);

    const auto problem = [&](const std::string& name, const std::string& text) {
        std::ofstream(dir / name) << text;
        try {
            scene::readColourTable(dir / name);
        } catch (const Error& e) {
            return std::string(e.what());
        }
        ADD_FAILURE() << "accepted " << text;
        return std::string();
    };
    EXPECT_TRUE(contains(problem("one.csv", "0,#ff0000\n0,#00ff00\n"), "two distinct values"));
    EXPECT_TRUE(contains(problem("words.csv", "value,colour\nlow,#ff0000\n1,#00ff00\n"),
                         "words.csv: line 2: expected value,#rrggbb"));
    EXPECT_TRUE(contains(problem("colour.csv", "0,#ff0000\n1,#gg0000\n"), "colour.csv: line 2"));
    EXPECT_TRUE(contains(problem("nan.csv", "0,#ff0000\nnan,#00ff00\n"), "line 2"));
    EXPECT_TRUE(contains(problem("table.txt", "0,#ff0000\n1,#00ff00\n"), "a colour table is"));
}

TEST(OverlayValidateTest, EachOverlayValueNamesItsField)
{
    const auto fieldOf = [](const std::function<void(scene::OverlaySpec&)>& change) {
        scene::SceneSpec spec;
        spec.overlays.emplace_back();
        spec.overlays[0].file = "z.nii.gz";
        spec.overlays.push_back(spec.overlays[0]);
        change(spec.overlays[1]);
        return specErrorOf([&] { scene::validate(spec, false); }).field();
    };
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.low = kNaN; }), "overlays[1].threshold");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.high = kNaN; }), "overlays[1].threshold");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.low = -1.0f; }), "overlays[1].threshold");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.high = 1e31f; }), "overlays[1].threshold");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.low = 3.0f, o.high = 2.0f; }),
              "overlays[1].threshold");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.opacity = 1.5f; }), "overlays[1].opacity");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.opacity = kNaN; }), "overlays[1].opacity");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.frame = -1; }), "overlays[1].frame");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.file.clear(); }), "overlays[1].file");
    EXPECT_EQ(fieldOf([](scene::OverlaySpec& o) { o.colours.clear(); }), "overlays[1].colours");

    scene::SceneSpec spec;
    spec.overlays.assign(render::kMaxOverlays, scene::OverlaySpec{"z.nii.gz"});
    spec.overlays[0].low = 0.0f;
    spec.overlays[0].high = 0.0f;
    spec.overlays[1].low = 1e30f;
    spec.overlays[2].opacity = 0.0f;
    spec.overlays[3].opacity = 1.0f;
    spec.overlays[3].frame = 0;
    EXPECT_NO_THROW(scene::validate(spec, false)) << "the bounds are in";
    spec.overlays.emplace_back(scene::OverlaySpec{"z.nii.gz"});
    EXPECT_EQ(specErrorOf([&] { scene::validate(spec, false); }).field(), "overlays");
    // The message names the overlay's file and the values.
    spec.overlays.resize(1);
    spec.overlays[0].low = 5.0f;
    spec.overlays[0].high = 3.0f;
    EXPECT_TRUE(contains(specErrorOf([&] { scene::validate(spec, false); }).problem(),
                         "z.nii.gz: the low threshold 5 is above the high one 3"));
}

TEST(OverlayPresetTest, OverlaysSaveAndLoadBackEqualWithTheirFilesRelative)
{
    const fs::path dir = test::scratchDir("OverlayPresetTest-round-trip");
    fs::create_directories(dir / "maps");
    test::writeZMapFile(dir / "maps" / "zmap.nii.gz");
    std::ofstream(dir / "maps" / "fire.csv") << "0,#000000\n1,#ff8000\n";
    scene::SceneSpec spec;
    spec.render.colourBar = true;
    scene::OverlaySpec every;
    every.file = dir / "maps" / "zmap.nii.gz";
    every.frame = 0;
    every.colours = (dir / "maps" / "fire.csv").string();
    every.negativeColours = "viridis";
    every.low = 2.5f;
    every.high = 6.25f;
    every.opacity = 0.3f;
    every.mode = render::OverlayMode::OnTop;
    every.clipped = false;
    scene::OverlaySpec lowOnly{dir / "maps" / "zmap.nii.gz"};
    lowOnly.low = 0.1f;
    scene::OverlaySpec highOnly = lowOnly;
    highOnly.low.reset();
    highOnly.high = 1e30f;
    scene::OverlaySpec defaults{dir / "maps" / "zmap.nii.gz"};
    spec.overlays = {every, lowOnly, highOnly, defaults};

    const fs::path preset = dir / "overlays.json";
    scene::savePreset(spec, preset);
    const nlohmann::json saved = nlohmann::json::parse(std::ifstream(preset));
    ASSERT_EQ(saved["overlays"].size(), 4u);
    EXPECT_EQ(saved["overlays"][0]["file"], "maps/zmap.nii.gz");
    EXPECT_EQ(saved["overlays"][0]["colours"], "maps/fire.csv");
    EXPECT_EQ(saved["overlays"][0]["negative_colours"], "viridis");
    EXPECT_EQ(saved["overlays"][0]["style"], "on-top");
    EXPECT_EQ(saved["overlays"][0]["threshold"], nlohmann::json({2.5, 6.25}));
    EXPECT_EQ(saved["overlays"][1]["threshold"].get<double>(), double(0.1f));
    EXPECT_FALSE(saved["overlays"][3].contains("threshold"));
    EXPECT_EQ(saved["render"]["colour_bar"], true);

    const scene::SceneSpec loaded = scene::loadPreset(preset);
    EXPECT_EQ(loaded.overlays, spec.overlays);
    EXPECT_EQ(loaded.render, spec.render);
    EXPECT_EQ(loaded, spec);

    // Values in memory have no file to name.
    spec.overlays[1].data = std::make_shared<render::OverlayVolume>(test::zMapOverlayVolume());
    spec.overlays[1].file = "z array";
    try {
        scene::presetText(spec, preset);
        ADD_FAILURE() << "saved an overlay in memory";
    } catch (const Error& e) {
        EXPECT_TRUE(contains(e.what(), "overlay z array is values in memory")) << e.what();
    }
}

TEST(OverlayPresetTest, BadOverlayKeysAreRefusedNamingTheKey)
{
    const fs::path dir = test::scratchDir("OverlayPresetTest-bad");
    test::writeZMapFile(dir / "zmap.nii.gz");
    const auto problem = [&](const std::string& overlay) {
        std::ofstream(dir / "bad.json")
            << R"({"volclip_preset": 1, "overlays": [)" + overlay + "]}";
        try {
            scene::loadPreset(dir / "bad.json");
        } catch (const Error& e) {
            return std::string(e.what());
        }
        ADD_FAILURE() << "accepted " << overlay;
        return std::string();
    };
    EXPECT_TRUE(contains(problem(R"({"file": "zmap.nii.gz", "threshold": [5, 3]})"),
                         "overlays[0].threshold: the low threshold is above the high one"));
    EXPECT_TRUE(contains(problem(R"({"file": "zmap.nii.gz", "threshold": [-1, 3]})"),
                         "overlays[0].threshold"));
    EXPECT_TRUE(contains(problem(R"({"file": "zmap.nii.gz", "threshold": "high"})"),
                         "overlays[0].threshold"));
    const std::string colours = problem(R"({"file": "zmap.nii.gz", "colours": "fire"})");
    EXPECT_TRUE(contains(colours, "overlays[0].colours: fire not found")) << colours;
    EXPECT_TRUE(contains(colours, "hot, cool, viridis")) << colours;
    EXPECT_TRUE(contains(problem(R"({"file": "zmap.nii.gz", "style": "over"})"),
                         "overlays[0].style: \"over\" is not one of blend, on-top"));
    EXPECT_TRUE(
        contains(problem(R"({"file": "zmap.nii.gz", "opacity": 2})"), "overlays[0].opacity"));
    EXPECT_TRUE(contains(problem(R"({"file": "zmap.nii.gz", "colour": "hot"})"),
                         "overlays[0].colour: unknown key"));
    EXPECT_TRUE(contains(problem(R"({"file": "absent.nii.gz"})"), "overlays[0].file: absent"));
    EXPECT_TRUE(contains(problem(R"({"frame": 0})"), "overlays[0]: needs \"file\""));
    const std::string five(R"({"file": "zmap.nii.gz"},)");
    EXPECT_TRUE(contains(problem(five + five + five + five + R"({"file": "zmap.nii.gz"})"),
                         "overlays: at most 4"));
}

TEST(OverlayPresetTest, PresetsWithoutOverlaysLoadAsBefore)
{
    // A version 1 preset of before overlays: none, and no colour bar.
    const fs::path dir = test::scratchDir("OverlayPresetTest-old");
    std::ofstream(dir / "old.json") << R"({"volclip_preset": 1, "render": {"size": [64, 64]}})";
    const scene::SceneSpec old = scene::loadPreset(dir / "old.json");
    EXPECT_TRUE(old.overlays.empty());
    EXPECT_FALSE(old.render.colourBar);
    for (const std::string& name : scene::shippedPresetNames()) {
        const scene::SceneSpec shipped = scene::loadPreset(scene::findPreset(name));
        EXPECT_TRUE(shipped.overlays.empty()) << name;
        EXPECT_FALSE(shipped.render.colourBar) << name;
    }
    // A preset laid over a spec with overlays leaves them unless it names its own.
    scene::SceneSpec spec;
    spec.overlays = {scene::OverlaySpec{"z.nii.gz"}};
    scene::applyPreset(dir / "old.json", spec);
    EXPECT_EQ(spec.overlays.size(), 1u);
}

} // namespace
