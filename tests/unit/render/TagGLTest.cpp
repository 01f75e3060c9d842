#include "ImageCompare.h"
#include "PhantomScene.h"

#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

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
    tags_.styles[6].tf = transferFunctionPreset("mr-translucent", {volume_.minValue, volume_.maxValue});
    for (bool smooth : {true, false}) {
        tags_.smoothBoundaries = smooth;
        const io::Image expected = reference({}, tags_);
        EXPECT_GT(coverage(expected), 0.05);
        VOLCLIP_EXPECT_IMAGES_CLOSE(smooth ? "tags-smooth" : "tags-nearest", gpu({}, tags_),
                                    expected, 35.0);
    }
    // Tags change the picture: without them the skin hides everything inside.
    EXPECT_LT(compareImages(gpu({}, tags_), gpu({}, {}), 8).psnrDb, 25.0);
}

TEST_F(TagGLTest, UntaggedWithTheBaseTransferFunctionLooksAsWithoutTags)
{
    TagSet plain = tags_;
    plain.untagged.visible = true;
    plain.styles.clear();
    plain.tags = std::make_shared<io::LabelMap>(io::LabelMap{volume_.grid, std::vector<std::uint16_t>(
                                                                               volume_.stored.size(), 0)});
    // One table row over the base domain: the same picture as without tags.
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-none", gpu({}, plain), gpu({}, {}), 45.0);
}

TEST_F(TagGLTest, ClipObjectsLeaveUnclippedTagsAlone)
{
    // "Keep the tumour while cutting away the skull": a box cuts the head open; tag 4 is
    // exempt and stays inside the cut-away part.
    tags_.untagged.visible = true;
    const ClipSet clips = cutBox("box:-40,-40,0,40,40,40");
    const io::Image allCut = gpu(clips, tags_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-all-clipped", allCut, reference(clips, tags_), 35.0);
    tags_.styles[3].clipped = false;
    const io::Image kept = gpu(clips, tags_);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-one-unclipped", kept, reference(clips, tags_), 35.0);
    EXPECT_LT(compareImages(kept, allCut, 8).psnrDb, 40.0);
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
    EXPECT_LT(compareImages(few, gpu({}, smooth), 8).psnrDb, 30.0); // the noise shows
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-vote-9", few, reference({}, tags_), 35.0);
    // The same picture with 300 tags, 291 of them unused: more than 255 tags take the texture
    // layout with one tag per texel and two gathers (RayCaster.cpp, tags.glsl).
    TagSet many = tags_;
    auto spread = std::make_shared<io::LabelMap>(*noisy);
    for (std::uint16_t& tag : spread->labels) tag = std::uint16_t(tag * 33);
    many.tags = spread;
    many.styles.assign(300, TagStyle{});
    for (int label = 1; label <= 9; ++label) many.styles[std::size_t(label * 33 - 1)] = tags_.styles[std::size_t(label - 1)];
    const io::Image manyImage = gpu({}, many);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-vote-300", manyImage, reference({}, many), 35.0);
    VOLCLIP_EXPECT_IMAGES_CLOSE("tags-vote-9-vs-300", manyImage, few, 45.0);
}

} // namespace
} // namespace volclip::test
