#include "TestData.h"

#include "volclip/core/Error.h"
#include "volclip/io/LabelTable.h"
#include "volclip/segmentation/LabelSelection.h"
#include "volclip/segmentation/Mask.h"

#include <gtest/gtest.h>

using namespace volclip;
using namespace volclip::segmentation;

namespace {

std::string errorOf(const std::function<void()>& action)
{
    try {
        action();
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

io::LabelTable smallTable()
{
    io::LabelTable table;
    table.entries[37] = {"Hippocampus_L", {}, false};
    table.entries[38] = {"Hippocampus_R", {}, false};
    table.entries[71] = {"Caudate_L", {}, false};
    return table;
}

} // namespace

TEST(SelectionTest, ParsesIdsAndRanges)
{
    EXPECT_EQ(parseLabelIds("37,38,41-44"), (std::vector<std::uint16_t>{37, 38, 41, 42, 43, 44}));
    EXPECT_EQ(parseLabelIds(" 5 , 3-4,4 "), (std::vector<std::uint16_t>{3, 4, 5}));
    EXPECT_EQ(parseLabelIds("65535"), (std::vector<std::uint16_t>{65535}));
}

TEST(SelectionTest, MalformedIdsNameTheFlag)
{
    for (const std::string bad : {"", "abc", "3,,4", "0", "65536", "9-2", "-3", "4-", "1.5"}) {
        const std::string message = errorOf([&] { parseLabelIds(bad, "--clip-labels"); });
        EXPECT_NE(message.find("--clip-labels"), std::string::npos)
            << "'" << bad << "': " << message;
    }
}

TEST(SelectionTest, NamesResolveExactlyOrIgnoringCaseAndUnknownNamesListTheClosest)
{
    const io::LabelTable table = smallTable();
    EXPECT_EQ(labelIdsByName("Hippocampus_L,hippocampus_r", table),
              (std::vector<std::uint16_t>{37, 38}));
    const std::string message = errorOf([&] { labelIdsByName("Hipocampus_L", table); });
    EXPECT_NE(message.find("Hipocampus_L"), std::string::npos) << message;
    EXPECT_NE(message.find("closest: Hippocampus_L"), std::string::npos) << message;
}

TEST(SelectionTest, AbsentIdsAndEmptySelectionsAreErrors)
{
    io::LabelMap labels;
    labels.grid.dims = {4, 1, 1};
    labels.labels = {0, 3, 7, 7};
    EXPECT_NO_THROW(requirePresent({3, 7}, labels, "x.nii"));
    const std::string absent = errorOf([&] { requirePresent({3, 5}, labels, "x.nii"); });
    EXPECT_NE(absent.find("x.nii"), std::string::npos) << absent;
    EXPECT_NE(absent.find("label 5 not present"), std::string::npos) << absent;
    EXPECT_NE(absent.find("3 7"), std::string::npos) << absent;
    EXPECT_NE(errorOf([&] { requirePresent({}, labels, "x.nii"); }).find("empty"),
              std::string::npos);
}

TEST(SelectionTest, AalHippocampiByNameAndMaskCount)
{
    VOLCLIP_REQUIRE_MRICRON(aal, "aal.nii.gz");
    const auto table = io::findLabelTableBeside(aal);
    ASSERT_TRUE(table);
    const auto ids = labelIdsByName("Hippocampus_L,Hippocampus_R", *table);
    EXPECT_EQ(ids, (std::vector<std::uint16_t>{37, 38}));
    const io::LabelMap labels = io::readLabelMap(aal);
    requirePresent(ids, labels, aal.string());
    const Mask mask = maskOfLabels(labels, ids);
    std::size_t expected = 0;
    for (std::uint16_t label : labels.labels) expected += (label == 37 || label == 38);
    EXPECT_EQ(mask.count(), expected);
    EXPECT_GT(expected, 5000u); // two hippocampi of about 4 cm^3 each at 1 mm
    glm::ivec3 lo;
    glm::ivec3 hi;
    mask.bounds(lo, hi);
    EXPECT_LT(lo.x, 90);
    EXPECT_GT(hi.x, 90) << "left and right hippocampus lie on both sides of the midline";
}
