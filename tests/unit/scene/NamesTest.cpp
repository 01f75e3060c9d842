// The name tables: every enumerator named once, in the enum's order, and read back; the text
// forms of specs read back to the same values.

#include "volclip/core/Error.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/SceneSpec.h"
#include "volclip/scene/Text.h"
#include "volclip/segmentation/LabelSelection.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

using namespace volclip;

namespace {

/// Entry i names the enumerator of value i, no name twice, and each name reads back.
template <class Enum>
void expectCompleteTable(std::size_t enumerators)
{
    const auto& entries = NameTable<Enum>::entries;
    EXPECT_EQ(entries.size(), enumerators);
    std::set<std::string> names;
    for (std::size_t i = 0; i < entries.size(); ++i) {
        EXPECT_EQ(int(entries[i].value), int(i)) << entries[i].name;
        EXPECT_TRUE(names.insert(entries[i].name).second) << "named twice: " << entries[i].name;
        EXPECT_EQ(valueNamed<Enum>(entries[i].name), entries[i].value);
        EXPECT_STREQ(nameOf(entries[i].value), entries[i].name);
    }
    EXPECT_FALSE(valueNamed<Enum>("no-such-name").has_value());
    EXPECT_STREQ(nameOf(Enum(int(enumerators))), "?");
}

TEST(NamesTest, EveryEnumHasACompleteTableInItsOrder)
{
    expectCompleteTable<render::ClipTechnique>(5);
    expectCompleteTable<render::ClipMode>(2);
    expectCompleteTable<render::ClipOperation>(3);
    expectCompleteTable<render::TfPreset>(4);
    expectCompleteTable<scene::TagBoundaries>(2);
    expectCompleteTable<scene::Untagged>(2);
    expectCompleteTable<scene::OverlayStyle>(3);
    expectCompleteTable<scene::ClipSource>(3);
    expectCompleteTable<scene::Interpolation>(2);
}

TEST(NamesTest, TheNamesAreTheOnesUsersWrite)
{
    EXPECT_EQ(nameList<render::ClipTechnique>("|"),
              "depth-single|depth-pair|depth-peel|voxel-binary|voxel-distance");
    EXPECT_EQ(nameList<render::TfPreset>(), "mr-default, mr-brain, mr-translucent, mip");
    EXPECT_EQ(render::transferFunctionPresetNames(), namesOf<render::TfPreset>());
}

TEST(NamesTest, EachTransferFunctionPresetIsTheOneItsNameSays)
{
    const render::Window window{100.0, 900.0};
    for (const auto& [preset, name] : NameTable<render::TfPreset>::entries) {
        const render::TransferFunction byValue = render::transferFunctionPreset(preset, window);
        EXPECT_EQ(byValue, render::transferFunctionPreset(std::string(name), window)) << name;
        EXPECT_EQ(byValue.minValue(), window.low) << name;
        EXPECT_EQ(byValue.maxValue(), window.high) << name;
        EXPECT_EQ(byValue.mode == render::RenderMode::MaximumIntensity,
                  preset == render::TfPreset::Mip)
            << name;
    }
    EXPECT_THROW(render::transferFunctionPreset(std::string("ct-lung"), window), Error);
}

TEST(NamesTest, AnUnknownNameIsAnErrorListingTheKnownOnes)
{
    try {
        scene::parseNamed<render::ClipMode>("slice", "--clip-mode");
        FAIL() << "accepted";
    } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()), "--clip-mode slice: expected one of probe, cut");
    }
    EXPECT_EQ(scene::parseNamed<scene::OverlayStyle>("wireframe", "overlay"),
              scene::OverlayStyle::Wireframe);
}

TEST(NamesTest, LabelListsAndShapesReadBackToTheSameValues)
{
    for (const std::vector<std::uint16_t>& ids :
         {std::vector<std::uint16_t>{37, 38}, {1, 2, 3, 5}, {41, 42, 43, 44, 60}, {65535}, {}}) {
        const std::string text = segmentation::formatLabelIds(ids);
        EXPECT_EQ(ids.empty() ? std::vector<std::uint16_t>{} : segmentation::parseLabelIds(text),
                  ids)
            << text;
    }
    EXPECT_EQ(segmentation::formatLabelIds({5, 3, 1, 2}), "1-3,5");
    EXPECT_EQ(segmentation::formatLabelIds({37, 38}), "37,38");
    for (const std::string text : {"sphere:0,0,20,40", "box:0,-130,0,100,100,100",
                                   "cylinder:1.5,-2,3,7,y", "sphere:0.333333333,1e-05,-7,2"}) {
        const segmentation::Shape shape = segmentation::Shape::parse(text);
        EXPECT_EQ(shape.text(), text);
        EXPECT_EQ(segmentation::Shape::parse(shape.text()), shape) << text;
    }
}

TEST(NamesTest, TextFormsNameWhatAsked)
{
    EXPECT_EQ(scene::parseSize("640x480", "--size"), glm::ivec2(640, 480));
    EXPECT_EQ(scene::parseColour("#ff8000", "--background"),
              glm::vec3(1.0f, 128.0f / 255.0f, 0.0f));
    EXPECT_EQ(scene::parseVector("1,-2.5,3e2", "--view-up"), glm::dvec3(1.0, -2.5, 300.0));
    const render::ClipPlane plane = scene::parseClipPlane("1,2,3,0,0,-1", "--clip-plane");
    EXPECT_EQ(plane, (render::ClipPlane{{1.0, 2.0, 3.0}, {0.0, 0.0, -1.0}}));
    for (const auto& [parse, what] :
         std::initializer_list<std::pair<std::function<void()>, std::string>>{
             {[] { scene::parseSize("12", "--size"); }, "--size 12:"},
             {[] { scene::parseColour("1,2", "--background"); }, "--background 1,2:"},
             {[] { scene::parseVector("1,x,3", "camera.view_up"); }, "camera.view_up 1,x,3:"},
             {[] { scene::parseClipPlane("0,0,0,0,0,0", "--clip-plane"); },
              "--clip-plane 0,0,0,0,0,0: the normal is zero"}}) {
        try {
            parse();
            ADD_FAILURE() << "accepted: " << what;
        } catch (const Error& e) {
            EXPECT_EQ(std::string(e.what()).rfind(what, 0), 0u) << e.what();
        }
    }
}

} // namespace
