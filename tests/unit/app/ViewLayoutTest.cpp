// The viewer's layouts: every view inside the area, none overlapping, the focus the large one,
// and the default layout where the viewer has always put its views.

#include "ViewLayout.h"

#include "volclip/core/Error.h"

#include <gtest/gtest.h>

#include <algorithm>

using namespace volclip::app;

namespace {

const ViewRect kArea{{360.0f, 0.0f}, {900.0f, 700.0f}};

bool inside(const ViewRect& r, const ViewRect& area)
{
    return r.origin.x >= area.origin.x && r.origin.y >= area.origin.y &&
           r.origin.x + r.size.x <= area.origin.x + area.size.x + 1e-3f &&
           r.origin.y + r.size.y <= area.origin.y + area.size.y + 1e-3f;
}

/// Overlapping by more than float rounding (views that touch share an edge).
bool overlap(const ViewRect& a, const ViewRect& b)
{
    const float e = 0.01f;
    return a.origin.x + e < b.origin.x + b.size.x && b.origin.x + e < a.origin.x + a.size.x &&
           a.origin.y + e < b.origin.y + b.size.y && b.origin.y + e < a.origin.y + a.size.y;
}

float area(const ViewRect& r)
{
    return r.size.x * r.size.y;
}

} // namespace

TEST(ViewLayoutTest, EveryLayoutKeepsItsViewsInsideTheAreaWithoutOverlapAndTheFocusLargest)
{
    for (std::size_t l = 0; l < viewLayoutNames().size(); ++l)
        for (std::size_t f = 0; f < viewNames().size(); ++f) {
            const ViewLayout layout = ViewLayout(l);
            const ViewId focus = ViewId(f);
            const auto views = layoutViews(layout, focus, kArea);
            const std::string what = viewLayoutNames()[l] + " " + viewNames()[f];
            int shown = 0;
            for (std::size_t a = 0; a < views.size(); ++a) {
                if (!views[a].shown()) continue;
                ++shown;
                EXPECT_TRUE(inside(views[a], kArea)) << what << " view " << a;
                for (std::size_t b = a + 1; b < views.size(); ++b) {
                    if (views[b].shown()) {
                        EXPECT_FALSE(overlap(views[a], views[b])) << what << " " << a << " " << b;
                    }
                }
            }
            EXPECT_EQ(shown, layout == ViewLayout::Single ? 1 : 4) << what;
            if (layout == ViewLayout::Large || layout == ViewLayout::Single)
                for (std::size_t a = 0; a < views.size(); ++a) {
                    if (a != f) {
                        EXPECT_GT(area(views[f]), area(views[a])) << what << " " << a;
                    }
                }
        }
}

TEST(ViewLayoutTest, TheLargeLayoutOfThe3DViewIsTheViewersFirstOne)
{
    // The 3D view left of a column of three square slices, a third of the height wide (at most
    // 30 % of the width beyond 120 pixels).
    const auto views = layoutViews(ViewLayout::Large, ViewId::ThreeD, kArea);
    const float slice = std::min(700.0f / 3.0f, std::max(120.0f, 900.0f * 0.3f));
    EXPECT_EQ(views[0].origin, glm::vec2(360.0f, 0.0f));
    EXPECT_EQ(views[0].size, glm::vec2(900.0f - slice, 700.0f));
    for (int i = 1; i < 4; ++i) {
        EXPECT_EQ(views[std::size_t(i)].origin,
                  glm::vec2(360.0f + 900.0f - slice, slice * float(i - 1)));
        EXPECT_EQ(views[std::size_t(i)].size, glm::vec2(slice, slice));
    }
}

TEST(ViewLayoutTest, NamesParseAndOthersAreRefusedListingTheKnownOnes)
{
    EXPECT_EQ(parseViewLayout("2x2"), ViewLayout::Grid);
    EXPECT_EQ(parseViewName("coronal"), ViewId::Coronal);
    try {
        parseViewLayout("3x3");
        FAIL() << "3x3 accepted";
    } catch (const volclip::Error& e) {
        EXPECT_STREQ(e.what(), "layout 3x3: expected one of large, 2x2, 1x3, single");
    }
    EXPECT_THROW(parseViewName("3D"), volclip::Error);
}
