// The overlays' colour bars: where they go, the colours their rows show, the labels, and what the
// annotations of a scene and its sidecar say of them. annotateImage rasterises them on the CPU,
// as `volclip render` and the viewer's screenshots burn them in.

#include "Annotation.h"

#include "OverlayTestData.h"

#include "volclip/io/Phantom.h"

#include <gtest/gtest.h>

#include <string>

using namespace volclip;
using namespace volclip::app;

namespace {

ColourBar zMapBar()
{
    render::Overlay overlay;
    overlay.volume = std::make_shared<const render::OverlayVolume>(test::zMapOverlayVolume());
    overlay.low = 2.5f;
    overlay.high = 6.0f;
    overlay.positive = render::builtinColourMap(render::ColourMapName::Hot);
    overlay.negative = render::builtinColourMap(render::ColourMapName::Cool);
    render::OverlaySet set;
    set.overlays = {overlay};
    scene::OverlaySpec spec;
    spec.file = "/data/zstat1.nii.gz";
    spec.colours = "hot";
    spec.negativeColours = "cool";
    const std::vector<ColourBar> bars = colourBars(set, {spec});
    EXPECT_EQ(bars.size(), 1u);
    return bars.front();
}

/// A grey picture: the bars' colours and the white labels both differ from it.
io::Image greyImage(int width, int height)
{
    io::Image image(width, height);
    for (std::size_t i = 0; i < image.rgba.size(); i += 4) {
        image.rgba[i] = image.rgba[i + 1] = image.rgba[i + 2] = 60;
        image.rgba[i + 3] = 255;
    }
    return image;
}

int changedPixels(const io::Image& image, glm::ivec2 low, glm::ivec2 high)
{
    int changed = 0;
    for (int y = std::max(low.y, 0); y < std::min(high.y, image.height); ++y)
        for (int x = std::max(low.x, 0); x < std::min(high.x, image.width); ++x)
            changed += image.pixel(x, y)[0] != 60 || image.pixel(x, y)[1] != 60 ||
                       image.pixel(x, y)[2] != 60;
    return changed;
}

/// Each row of a bar, in the middle column, has the map's colour at that row's t.
void expectRows(const io::Image& image, const render::ColourMap& map, glm::ivec2 low,
                glm::ivec2 high, bool negative, const std::string& what)
{
    const int x = (low.x + high.x) / 2;
    const int length = high.y - low.y;
    ASSERT_GT(length, 10) << what;
    for (int row = 0; row < length; ++row) {
        const glm::ivec3 expected(
            glm::round(colourBarRowColour(map, row, length, negative) * 255.0f));
        const std::uint8_t* p = image.pixel(x, low.y + row);
        for (int c = 0; c < 3; ++c)
            ASSERT_NEAR(int(p[c]), expected[c], 1) << what << " row " << row << " c" << c;
    }
}

} // namespace

TEST(ColourBarTest, ABarRunsItsMapFromHighAtTheTopToLowAtTheFoot)
{
    const render::ColourMap hot = render::builtinColourMap(render::ColourMapName::Hot);
    const auto expectColour = [](glm::vec3 actual, glm::vec3 expected, const char* what) {
        EXPECT_LT(glm::length(actual - expected), 1e-5f) << what;
    };
    // Row centres: the top row half a row below t = 1, the foot's half a row above t = 0.
    expectColour(colourBarRowColour(hot, 0, 100, false), hot.at(0.995f), "top");
    expectColour(colourBarRowColour(hot, 99, 100, false), hot.at(0.005f), "foot");
    // The negative bar goes on from -low below the positive one down to -high.
    expectColour(colourBarRowColour(hot, 0, 100, true), hot.at(0.005f), "negative top");
    expectColour(colourBarRowColour(hot, 99, 100, true), hot.at(0.995f), "negative foot");
    EXPECT_GT(glm::length(hot.at(0.995f) - hot.at(0.005f)), 0.5f);
}

TEST(ColourBarTest, AnOverlayWithNegativeValuesGetsBothBarsAndFourLabels)
{
    const ColourBar bar = zMapBar();
    EXPECT_EQ(bar.name, "zstat1.nii.gz");
    EXPECT_FLOAT_EQ(bar.low, 2.5f);
    EXPECT_FLOAT_EQ(bar.high, 6.0f);
    ASSERT_TRUE(bar.negative.has_value()) << "the z-map has values below 0";
    EXPECT_EQ(*bar.negative, render::builtinColourMap(render::ColourMapName::Cool));

    ColourBarFrame frame;
    frame.origin = {20.0f, 30.0f};
    frame.length = 80.0f;
    const std::vector<ColourBarPlace> places = colourBarPlaces({bar, bar}, frame);
    ASSERT_EQ(places.size(), 2u);
    const ColourBarPlace& first = places[0];
    EXPECT_EQ(first.positiveMin.x, 20);
    EXPECT_EQ(first.positiveMax.y - first.positiveMin.y, 80);
    ASSERT_TRUE(first.hasNegative);
    EXPECT_GT(first.negativeMin.y, first.positiveMax.y) << "below the positive bar";
    EXPECT_EQ(first.labelBoxes.size(), 4u);
    // Side by side, apart.
    EXPECT_GT(places[1].positiveMin.x, first.labelBoxes[0].second.x);

    ColourBar positiveOnly = bar;
    positiveOnly.negative.reset();
    const ColourBarPlace alone = colourBarPlaces({positiveOnly}, frame)[0];
    EXPECT_FALSE(alone.hasNegative);
    EXPECT_EQ(alone.labelBoxes.size(), 2u);
}

TEST(ColourBarTest, BurntInTheBarsShowTheirMapsAtTheirPlaceWithTheirLabels)
{
    const ColourBar bar = zMapBar();
    ViewAnnotations annotations;
    annotations.cube = false;
    annotations.colourBars = {bar};
    io::Image image = greyImage(320, 400);
    const io::Image plain = image;
    annotateImage(image, annotations);
    const ColourBarPlace place =
        colourBarPlaces({bar}, colourBarFrame3D({0.0f, 0.0f}, {320.0f, 400.0f}, 1.0f))[0];
    ASSERT_TRUE(place.hasNegative);
    expectRows(image, bar.positive, place.positiveMin, place.positiveMax, false, "positive");
    expectRows(image, *bar.negative, place.negativeMin, place.negativeMax, true, "negative");
    // Each threshold's label is written: white text on the grey.
    for (std::size_t i = 0; i < place.labelBoxes.size(); ++i)
        EXPECT_GT(changedPixels(image, place.labelBoxes[i].first, place.labelBoxes[i].second), 8)
            << "label " << i;
    // Nothing else: the right half of the picture is as it was.
    EXPECT_EQ(changedPixels(image, {200, 0}, {320, 400}), 0);
    EXPECT_NE(image.rgba, plain.rgba);
}

TEST(ColourBarTest, AtAMultiplierTheBarsGrowWithThePicture)
{
    const ColourBar bar = zMapBar();
    ViewAnnotations annotations;
    annotations.cube = false;
    annotations.colourBars = {bar};
    io::Image image = greyImage(640, 800);
    annotateImage(image, annotations, 2.0f);
    const ColourBarFrame frame = colourBarFrame3D({0.0f, 0.0f}, {640.0f, 800.0f}, 2.0f);
    const ColourBarPlace place = colourBarPlaces({bar}, frame)[0];
    EXPECT_EQ(place.positiveMax.x - place.positiveMin.x, 24);
    expectRows(image, bar.positive, place.positiveMin, place.positiveMax, false, "positive x2");
}

TEST(ColourBarTest, ASceneHasColourBarsWhenItsSpecAsksWhateverTheAnnotationsAndTheSidecarSaysSo)
{
    scene::Scene scene;
    scene.volume = std::make_shared<const io::Volume>(io::makePhantom(16).volume);
    scene.volumeName = "phantom";
    render::Overlay overlay;
    overlay.volume = std::make_shared<const render::OverlayVolume>(test::zMapOverlayVolume());
    overlay.low = 3.0f;
    overlay.high = 5.0f;
    scene.overlays.overlays = {overlay};
    scene.spec.overlays.resize(1);
    scene.spec.overlays[0].file = "z.nii";
    scene.spec.overlays[0].colours = "viridis";

    EXPECT_TRUE(sceneAnnotations(scene, scene.camera, AnnotateMode::On).colourBars.empty())
        << "render.colourBar is off";
    scene.spec.render.colourBar = true;
    for (const AnnotateMode mode : {AnnotateMode::Off, AnnotateMode::On}) {
        const ViewAnnotations annotations = sceneAnnotations(scene, scene.camera, mode);
        ASSERT_EQ(annotations.colourBars.size(), 1u);
        EXPECT_FLOAT_EQ(annotations.colourBars[0].low, 3.0f);
    }
    const nlohmann::json json =
        annotationsJson(sceneAnnotations(scene, scene.camera, AnnotateMode::Off));
    ASSERT_EQ(json["colour_bars"].size(), 1u);
    const nlohmann::json& entry = json["colour_bars"][0];
    EXPECT_EQ(entry["overlay"], "z.nii");
    EXPECT_FLOAT_EQ(entry["low"].get<float>(), 3.0f);
    EXPECT_FLOAT_EQ(entry["high"].get<float>(), 5.0f);
    EXPECT_EQ(entry["colours"], "viridis");
    EXPECT_EQ(entry["negative_colours"], "blue-green") << "the z-map has values below 0";
}
