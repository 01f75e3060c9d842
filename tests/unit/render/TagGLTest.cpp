#include "ImageCompare.h"
#include "Tolerances.h"
#include "PhantomScene.h"

#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

#include <iostream>

namespace volclip::test {
namespace {

using namespace volclip::render;

class TagGLTest : public PhantomSceneTest {
protected:
    void SetUp() override
    {
        PhantomSceneTest::SetUp();
        // The phantom's 9 labels as tags 1..9, each tinted by its colour, the untagged skin
        // and background hidden so the tags show.
        tags_.tags = std::make_shared<io::LabelMap>(phantom_.labels);
        for (int label = 1; label <= 9; ++label) {
            TagStyle style;
            const auto entry = phantom_.table.entries.find(std::uint16_t(label));
            if (entry != phantom_.table.entries.end())
                style.colour = glm::vec3(entry->second.colour) / 255.0f;
            tags_.styles.push_back(style);
        }
        tags_.untagged.visible = false;
    }

    ClipSet cutBox(const std::string& box)
    {
        ClipSet clips;
        ClipObject object;
        object.technique = ClipTechnique::DepthPeel;
        object.mesh = std::make_shared<io::Mesh>(segmentation::Shape::parse(box).mesh());
        clips.objects.push_back(object);
        return clips;
    }

    TagSet tags_;
};

TEST_F(TagGLTest, TaggedRenderMatchesTheReference)
{
    tags_.styles[2].visible = false;
    tags_.styles[4].opacity = 0.3f;
    tags_.styles[6].tf =
        transferFunctionPreset("mr-translucent", {volume_.minValue, volume_.maxValue});
    for (bool smooth : {true, false}) {
        tags_.smoothBoundaries = smooth;
        const io::Image expected = reference({}, tags_);
        EXPECT_GT(coverage(expected), 0.05);
        VOLCLIP_EXPECT_IMAGES_CLOSE(smooth ? "tags-smooth" : "tags-nearest", gpu({}, tags_),
                                    expected, test::kRoundingOnly);
    }
    // Tags change the picture: without them the skin hides everything inside.
    EXPECT_LT(compareImages(gpu({}, tags_), gpu({}, {}), 8).psnrDb, 22.0); // measured 16.3 dB
}

TEST_F(TagGLTest, TheImageCheckFailsWhenOneTagLosesItsColour)
{
    // A seeded defect: one tag drawn with the base transfer function's own colours (white tint)
    // instead of its label's colour. Whenever the tag shows, the check of the test above must
    // catch it. The skin (tag 1) hides most others, so the tags are seen with it and without it.
    std::vector<std::size_t> shown;
    for (const bool skin : {true, false}) {
        TagSet tags = tags_;
        tags.styles[0].visible = skin;
        const io::Image expected = reference({}, tags);
        const io::Image intact = gpu({}, tags);
        ASSERT_TRUE(imagesWithin(intact, expected, kRoundingOnly));
        for (std::size_t tag = 0; tag < tags.styles.size(); ++tag) {
            if (!tags.styles[tag].visible) continue;
            TagSet dropped = tags;
            dropped.styles[tag].colour = glm::vec3(1.0f);
            const io::Image defective = gpu({}, dropped);
            // The defect's own size: the most it changes a pixel. A tag hidden inside others
            // changes nothing, and one seen through them can change the picture by 1 level,
            // the rounding by which the GPU and the reference differ (measured), which no
            // check can tell from a correct render. Every larger change must fail the check:
            // changes of 4 to 104 levels are measured, so the check's bound of 3 levels is what
            // this guards.
            const int change = compareImages(defective, intact, 0).maxChannelDelta;
            if (change <= 1) continue;
            shown.push_back(tag + 1);
            EXPECT_FALSE(imagesWithin(defective, expected, kRoundingOnly)) << "tag " << tag + 1;
        }
    }
    std::cout << "[ mutation ] tags whose colour was dropped where they show:";
    for (std::size_t tag : shown) std::cout << " " << tag;
    std::cout << "\n";
    EXPECT_GE(shown.size(), 6u) << "(tag, picture) pairs where the tag shows"; // measured 7
}

TEST_F(TagGLTest, UntaggedWithTheBaseTransferFunctionLooksAsWithoutTags)
{
    TagSet plain = tags_;
    plain.untagged.visible = true;
    plain.styles.clear();
    plain.tags = std::make_shared<io::LabelMap>(
        io::LabelMap{volume_.grid, std::vector<std::uint16_t>(volume_.stored.size(), 0)});
    // One table row over the base domain: the same picture as without tags.
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-none", gpu({}, plain), gpu({}, {}), test::kSameScene);
}

TEST_F(TagGLTest, ClipObjectsLeaveUnclippedTagsAlone)
{
    // "Keep the tumour while cutting away the skull": a box cuts the head open; tag 4 is
    // exempt and stays inside the cut-away part.
    tags_.untagged.visible = true;
    const ClipSet clips = cutBox("box:-40,-40,0,40,40,40");
    const io::Image allCut = gpu(clips, tags_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-all-clipped", allCut, reference(clips, tags_),
                                test::kRoundingOnly);
    tags_.styles[3].clipped = false;
    const io::Image kept = gpu(clips, tags_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-one-unclipped", kept, reference(clips, tags_),
                                test::kRoundingOnly);
    EXPECT_LT(compareImages(kept, allCut, 8).psnrDb, 22.0); // measured 16.0 dB
}

TEST_F(TagGLTest, SmoothVoteMatchesTheReferenceWithFewAndManyTags)
{
    // Cells of three and more tags everywhere: a noise of 9 tags fills the middle of the head.
    auto noisy = std::make_shared<io::LabelMap>(phantom_.labels);
    std::uint32_t state = 12345u;
    const glm::ivec3 dims = volume_.grid.dims;
    for (int z = dims.z / 4; z < 3 * dims.z / 4; ++z)
        for (int y = dims.y / 4; y < 3 * dims.y / 4; ++y)
            for (int x = 0; x < dims.x / 2; ++x) {
                state = state * 1664525u + 1013904223u;
                noisy->labels[volume_.grid.index(x, y, z)] = std::uint16_t(1 + (state >> 16) % 9);
            }
    tags_.tags = noisy;
    tags_.styles[0].visible = false; // skin and skull, so the noise inside shows
    tags_.styles[1].visible = false;
    const io::Image few = gpu({}, tags_);
    TagSet smooth = tags_;
    smooth.tags = std::make_shared<io::LabelMap>(phantom_.labels);
    EXPECT_LT(compareImages(few, gpu({}, smooth), 8).psnrDb,
              25.0); // the noise shows: measured 19.0 dB
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-vote-9", few, reference({}, tags_), test::kRoundingOnly);
    // The same picture with 200 and 300 tags, most of them unused: up to 255 tags take the
    // texture layout with two slices per texel, more than that one tag per texel and two
    // gathers (RayCaster.cpp, tags.glsl).
    for (const int count : {200, 300}) {
        const int spacing = count / 9;
        TagSet many = tags_;
        auto spread = std::make_shared<io::LabelMap>(*noisy);
        for (std::uint16_t& tag : spread->labels) tag = std::uint16_t(tag * spacing);
        many.tags = spread;
        many.styles.assign(std::size_t(count), TagStyle{});
        for (int label = 1; label <= 9; ++label)
            many.styles[std::size_t(label * spacing - 1)] = tags_.styles[std::size_t(label - 1)];
        const io::Image manyImage = gpu({}, many);
        const std::string name = "tags-vote-" + std::to_string(count);
        VOLCLIP_EXPECT_IMAGES_CLOSE(name, manyImage, reference({}, many), test::kRoundingOnly);
        VOLCLIP_EXPECT_IMAGES_CLOSE(name + "-vs-9", manyImage, few, test::kSameScene);
    }
}

TEST_F(TagGLTest, SmoothTagsBelowTheFirstSliceClampToIt)
{
    // Samples in the half voxel below slice 0 clamp to it (Tags.cpp tagAt): the texel's second
    // tag, slice 1's, must not take part. An opaque block seen from below: slice 0 red, the
    // rest green, so the picture is the colour of the samples in that half voxel.
    io::Volume block;
    block.grid.dims = {16, 16, 16};
    block.stored.assign(16 * 16 * 16, 40000);
    block.minValue = block.maxValue = 40000;
    TransferFunction opaque;
    opaque.points = {{0.0, {1, 1, 1}, 0.0}, {1000.0, {1, 1, 1}, 0.9}};
    TagSet tags;
    auto map = std::make_shared<io::LabelMap>(
        io::LabelMap{block.grid, std::vector<std::uint16_t>(block.stored.size(), 2)});
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) map->labels[block.grid.index(x, y, 0)] = 1;
    tags.tags = map;
    tags.styles.resize(2);
    tags.styles[0].colour = {1.0f, 0.0f, 0.0f};
    tags.styles[1].colour = {0.0f, 1.0f, 0.0f};
    render::OrbitCamera below = render::OrbitCamera::framing(block.grid);
    below.elevationDeg = -89.0;
    settings_.shading = false;
    render::RayCaster rayCaster(block);
    rayCaster.setTransferFunction(opaque);
    rayCaster.setTagSet(tags);
    const io::Image image = rayCaster.render(below, settings_);
    const io::Image expected = reference::renderReference(
        {.volume = block, .tf = opaque, .camera = below, .settings = settings_, .tags = tags});
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-first-slice", image, expected, test::kRoundingOnly);
    const std::uint8_t* centre = image.pixel(settings_.size.x / 2, settings_.size.y / 2);
    EXPECT_GT(int(centre[0]), 2 * int(centre[1])); // red: slice 0 seen first
}

TEST_F(TagGLTest, ATransferFunctionChangedAfterTheTagsTakesEffect)
{
    // The blocks' occupancy with tags comes from the tags each block holds: a new transfer
    // function must update it, else blocks it makes visible stay skipped.
    render::RayCaster rayCaster(volume_);
    rayCaster.setTransferFunction(tf_);
    rayCaster.setTagSet(tags_);
    rayCaster.render(camera_, settings_);
    const TransferFunction other =
        transferFunctionPreset("mr-translucent", {volume_.minValue, volume_.maxValue});
    rayCaster.setTransferFunction(other);
    const io::Image changed = rayCaster.render(camera_, settings_);
    const io::Image expected = reference::renderReference(
        {.volume = volume_, .tf = other, .camera = camera_, .settings = settings_, .tags = tags_});
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-new-tf", changed, expected, test::kRoundingOnly);
    EXPECT_LT(compareImages(changed, gpu({}, tags_), 8).psnrDb,
              20.0); // a different picture: measured 14.3 dB
}

TEST_F(TagGLTest, ANewLookOfTheSameTagsIsTheirPictureWithoutANewTagVolume)
{
    // A movie fading tags in sets the same tag volume with other opacities and colours each
    // frame: the stage keeps its tag texture and bakes new tables. The picture must be what a
    // ray caster given that look from the start renders, and what the reference renders.
    render::RayCaster rayCaster(volume_);
    rayCaster.setTransferFunction(tf_);
    rayCaster.setTagSet(tags_);
    const io::Image first = rayCaster.render(camera_, settings_);
    TagSet faded = tags_;
    for (TagStyle& style : faded.styles) style.opacity *= 0.4f;
    faded.styles[3].colour = glm::vec3(0.0f, 1.0f, 0.0f);
    faded.styles[5].visible = false;
    rayCaster.setTagSet(faded);
    const io::Image again = rayCaster.render(camera_, settings_);
    const io::Image expected = reference({}, faded);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-new-look", again, expected, test::kRoundingOnly);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-new-look-fresh", again, gpu({}, faded), test::kRoundingOnly);
    EXPECT_LT(compareImages(again, first, 8).psnrDb, 30.0) << "the look changed the picture";
    // Other tags clipped: the texels change, and so does what the clip objects leave.
    TagSet unclipped = faded;
    unclipped.styles[0].clipped = false;
    const ClipSet cut = cutBox("box:-20,-20,-20,20,20,20");
    rayCaster.setClipSet(cut);
    rayCaster.setTagSet(unclipped);
    const io::Image clipped = rayCaster.render(camera_, settings_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-new-clipped", clipped, gpu(cut, unclipped),
                                test::kRoundingOnly);
    EXPECT_LT(compareImages(clipped, again, 8).psnrDb, 30.0) << "the cut shows";
}

} // namespace
} // namespace volclip::test
