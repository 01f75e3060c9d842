#include "ImageCompare.h"
#include "Tolerances.h"
#include "PhantomScene.h"

#include "volclip/segmentation/ClipField.h"
#include "volclip/segmentation/Mask.h"
#include "volclip/segmentation/Resample.h"
#include "volclip/segmentation/Shape.h"

#include <gtest/gtest.h>

#include <iostream>

namespace volclip::test {
namespace {

using namespace volclip::render;

/// Smooth fading (paper §7) on the phantom: focus + context around its hippocampi (labels 8
/// and 9), deep inside the head, on a fade grid coarser than the volume's.
class FadeGLTest : public PhantomSceneTest {
protected:
    FadeField focusOnHippocampi(float widthMm, float context) const
    {
        const io::Grid grid = segmentation::gridWithResolution(volume_.grid, 40);
        const segmentation::Mask focus = segmentation::maskOfLabels(
            segmentation::resampleNearest(phantom_.labels, grid), {8, 9});
        FadeField fade;
        fade.grid = grid;
        fade.weights = segmentation::fadeWeights(segmentation::distanceFromMask(focus, widthMm),
                                                 widthMm, context);
        return fade;
    }
};

TEST_F(FadeGLTest, FadedRenderMatchesTheReference)
{
    fade_ = focusOnHippocampi(12.0f, 0.05f);
    const io::Image expected = reference({});
    VOLCLIP_EXPECT_IMAGES_CLOSE("fade", gpu({}), expected, test::kRoundingOnly);
    // Fading changes the picture: without it the skin hides the hippocampi.
    const io::Image faded = gpu({});
    fade_ = {};
    EXPECT_LT(compareImages(faded, gpu({}), 8).psnrDb, 18.0); // measured 12.7 dB
}

TEST_F(FadeGLTest, ContextFadesAwayAndTheWidthBringsItBack)
{
    const double full = coverage(gpu({}));
    ASSERT_GT(full, 0.1); // the head
    // No context: only the focus and what lies within the width of it show.
    fade_ = focusOnHippocampi(3.0f, 0.0f);
    const double narrow = coverage(gpu({}));
    fade_ = focusOnHippocampi(15.0f, 0.0f);
    const double wide = coverage(gpu({}));
    std::cout << "coverage: no fade " << full << ", width 3 mm " << narrow << ", 15 mm " << wide
              << "\n";
    EXPECT_GT(narrow, 0.005); // the hippocampi themselves
    EXPECT_LT(narrow, 0.5 * full);
    EXPECT_GT(wide, 1.5 * narrow);
    // A context of 1 is no fading at all.
    fade_ = focusOnHippocampi(15.0f, 1.0f);
    const io::Image unfaded = gpu({});
    fade_ = {};
    VOLCLIP_EXPECT_IMAGES_CLOSE("fade-context-one", unfaded, gpu({}), test::kSameScene);
}

TEST_F(FadeGLTest, FadesTagsAndClippedScenesToo)
{
    TagSet tags;
    tags.tags = std::make_shared<io::LabelMap>(phantom_.labels);
    for (int label = 1; label <= 9; ++label) tags.styles.push_back({});
    tags.styles[7].colour = {1.0f, 0.8f, 0.1f};
    ClipSet clips;
    ClipObject object;
    object.mesh =
        std::make_shared<io::Mesh>(segmentation::Shape::parse("box:-40,-40,10,40,40,40").mesh());
    clips.objects.push_back(object);
    fade_ = focusOnHippocampi(10.0f, 0.1f);
    VOLCLIP_EXPECT_IMAGES_CLOSE("fade-tags-clip", gpu(clips, tags), reference(clips, tags),
                                test::kRoundingOnly);
}

} // namespace
} // namespace volclip::test
