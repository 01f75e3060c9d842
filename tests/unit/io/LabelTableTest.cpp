#include "IoTestUtil.h"
#include "TestData.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"

#include <gtest/gtest.h>

namespace volclip::test {
namespace {

using io::LabelTable;

Bytes binaryLut(const std::vector<std::pair<int, glm::u8vec3>>& colours)
{
    Bytes lut(768, 0);
    for (const auto& [id, c] : colours) {
        lut[std::size_t(id)] = c.r;
        lut[256 + std::size_t(id)] = c.g;
        lut[512 + std::size_t(id)] = c.b;
    }
    return lut;
}

TEST(LabelTableTest, NamesSkipBlankAndCommentLinesAndCrlf)
{
    const auto dir = scratchDir("LabelNames");
    writeText(dir / "n.txt", "# names\r\n1 Precentral_L 2001\r\n\r\n  2\tPrecentral_R\r\n"
                             "   \n40 Hippocampus_L 4101 extra\n");
    const LabelTable table = io::readLabelTable(dir / "n.txt");
    ASSERT_EQ(table.entries.size(), 3u);
    EXPECT_EQ(table.entries.at(1).name, "Precentral_L");
    EXPECT_EQ(table.entries.at(2).name, "Precentral_R");
    EXPECT_EQ(table.entries.at(40).name, "Hippocampus_L");
    EXPECT_FALSE(table.entries.at(1).hasColour);
}

TEST(LabelTableTest, WrittenNamesWithQuotesAndControlCharactersReadBack)
{
    const auto dir = scratchDir("LabelWriteOdd");
    LabelTable table;
    table.entries[3] = io::LabelEntry{"the \"left\" one", glm::u8vec3(1, 2, 3), true};
    table.entries[7] = io::LabelEntry{"tab\there\x01\x7f", glm::u8vec3(4, 5, 6), true};
    table.entries[9] = io::LabelEntry{"Gyr\xc3\xa9", glm::u8vec3(7, 8, 9), true};
    io::writeColourTable(table, dir / "odd.ctbl");
    const LabelTable back = io::readLabelTable(dir / "odd.ctbl");
    ASSERT_EQ(back.entries.size(), 3u);
    EXPECT_EQ(back.entries.at(3).name, "the__left__one");
    EXPECT_EQ(back.entries.at(3).colour, glm::u8vec3(1, 2, 3));
    EXPECT_EQ(back.entries.at(7).name, "tab_here__");
    EXPECT_EQ(back.entries.at(7).colour, glm::u8vec3(4, 5, 6));
    EXPECT_EQ(back.entries.at(9).name, "Gyr\xc3\xa9"); // UTF-8 is kept
}

TEST(LabelTableTest, FreeSurferLinesCarryColours)
{
    const auto dir = scratchDir("LabelFreeSurfer");
    writeText(dir / "FreeSurferColorLUT.txt", "#No. Label Name: R G B A\n"
                                              "0   Unknown    0   0   0   0\n"
                                              "17  Left-Hippocampus  220 216 20  0\n");
    const LabelTable table = io::readLabelTable(dir / "FreeSurferColorLUT.txt");
    EXPECT_EQ(table.entries.at(17).name, "Left-Hippocampus");
    EXPECT_TRUE(table.entries.at(17).hasColour);
    EXPECT_EQ(table.entries.at(17).colour, glm::u8vec3(220, 216, 20));
}

TEST(LabelTableTest, ABidsSegmentationTableIsFoundBesideItsLabelMapAndRead)
{
    const auto dir = scratchDir("LabelBids");
    writeText(dir / "sub-01_dseg.tsv", "index\tname\tabbreviation\tcolor\n"
                                       "17\tLeft-Hippocampus\tLHip\t#dcd814\n"
                                       "53\tRight Hippocampus\tRHip\tn/a\n");
    writeText(dir / "sub-01_dseg.nii.gz", "");
    const auto found = io::findLabelTableBeside(dir / "sub-01_dseg.nii.gz");
    ASSERT_TRUE(found.has_value());
    ASSERT_EQ(found->entries.size(), 2u);
    EXPECT_EQ(found->entries.at(17).name, "Left-Hippocampus");
    EXPECT_EQ(found->entries.at(17).colour, glm::u8vec3(220, 216, 20));
    EXPECT_EQ(found->entries.at(53).name, "Right Hippocampus"); // a field may hold blanks
    EXPECT_FALSE(found->entries.at(53).hasColour);
    writeText(dir / "bad.tsv", "id\tlabel\n1\tA\n");
    EXPECT_THROW(io::readLabelTable(dir / "bad.tsv"), Error);
    writeText(dir / "short.tsv", "index\tname\n1\n");
    EXPECT_THROW(io::readLabelTable(dir / "short.tsv"), Error);
}

TEST(LabelTableTest, MalformedLineNamesFileAndLine)
{
    const auto dir = scratchDir("LabelMalformed");
    const auto path = dir / "bad.txt";
    writeText(path, "1 A\n2 B\nthree C\n");
    expectError([&] { io::readLabelTable(path); }, path.string(), "line 3");
    const auto lut = dir / "bad.lut";
    writeText(lut, "1 255 0 0\n2 300 0 0\n");
    expectError([&] { io::readLabelTable(lut); }, lut.string(), "line 2");
}

TEST(LabelTableTest, BinaryAndTextColourTables)
{
    const auto dir = scratchDir("LabelLut");
    writeBytes(dir / "b.lut", binaryLut({{1, {10, 20, 30}}, {255, {1, 2, 3}}}));
    const LabelTable binary = io::readLabelTable(dir / "b.lut");
    EXPECT_EQ(binary.entries.size(), 256u);
    EXPECT_EQ(binary.entries.at(1).colour, glm::u8vec3(10, 20, 30));
    EXPECT_EQ(binary.entries.at(255).colour, glm::u8vec3(1, 2, 3));
    EXPECT_TRUE(binary.entries.at(255).hasColour);

    writeText(dir / "t.lut", "# id r g b\n5 100 150 200\n300 1 2 3\n");
    const LabelTable text = io::readLabelTable(dir / "t.lut");
    EXPECT_EQ(text.entries.size(), 2u);
    EXPECT_EQ(text.entries.at(300).colour, glm::u8vec3(1, 2, 3));
}

TEST(LabelTableTest, BesideMergesNamesWithColours)
{
    const auto dir = scratchDir("LabelBeside");
    writeText(dir / "atlas.nii.txt", "1 One\n3 Three\n");
    writeBytes(dir / "atlas.nii.lut",
               binaryLut({{1, {200, 0, 0}}, {2, {0, 200, 0}}, {3, {0, 0, 9}}}));
    const auto table = io::findLabelTableBeside(dir / "atlas.nii.gz");
    ASSERT_TRUE(table.has_value());
    // Colours only for the IDs that have names.
    ASSERT_EQ(table->entries.size(), 2u);
    EXPECT_EQ(table->entries.at(1).name, "One");
    EXPECT_EQ(table->entries.at(1).colour, glm::u8vec3(200, 0, 0));
    EXPECT_EQ(table->entries.at(3).colour, glm::u8vec3(0, 0, 9));
    EXPECT_TRUE(table->entries.at(3).hasColour);

    writeText(dir / "plain.txt", "7 Seven\n");
    const auto plain = io::findLabelTableBeside(dir / "plain.nii");
    ASSERT_TRUE(plain.has_value());
    EXPECT_EQ(plain->entries.at(7).name, "Seven");
    EXPECT_FALSE(plain->entries.at(7).hasColour);

    EXPECT_FALSE(io::findLabelTableBeside(dir / "nothing.nii.gz").has_value());
}

TEST(LabelTableTest, ItkSnapAndSlicerTables)
{
    const auto dir = scratchDir("LabelItkSnapSlicer");
    writeText(dir / "labels.txt", "################################################\n"
                                  "# ITK-SnAP Label Description File\n"
                                  "#    IDX   -R-  -G-  -B-  -A--  VIS MSH  LABEL\n"
                                  "    0     0    0    0        0  0  0    \"Clear Label\"\n"
                                  "    1   255    0    0        1  1  1    \"Left hippocampus\"\n"
                                  "  1605   0  128  255      0.5  1  1    \"Area 1605\"\n");
    const LabelTable snap = io::readLabelTable(dir / "labels.txt");
    ASSERT_EQ(snap.entries.size(), 3u);
    EXPECT_EQ(snap.entries.at(1).name, "Left hippocampus");
    EXPECT_EQ(snap.entries.at(1).colour, glm::u8vec3(255, 0, 0));
    EXPECT_EQ(snap.entries.at(1605).name, "Area 1605");
    EXPECT_EQ(snap.entries.at(1605).colour, glm::u8vec3(0, 128, 255));

    writeText(dir / "brain.ctbl", "# Color table file brain.ctbl\n# 3 values\n"
                                  "0 Background 0 0 0 0\n1 grey_matter 128 174 128 255\n"
                                  "2 white_matter 241 214 145 255\n");
    const LabelTable slicer = io::readLabelTable(dir / "brain.ctbl");
    ASSERT_EQ(slicer.entries.size(), 3u);
    EXPECT_EQ(slicer.entries.at(2).name, "white_matter");
    EXPECT_EQ(slicer.entries.at(2).colour, glm::u8vec3(241, 214, 145));
    EXPECT_TRUE(slicer.entries.at(2).hasColour);

    const auto broken = dir / "broken.txt";
    writeText(broken, "    1   255    0    0        1  1    \"Missing a column\"\n");
    expectError([&] { io::readLabelTable(broken); }, broken.string(), "line 1");
}

TEST(LabelTableTest, DuplicateIdsAreAnError)
{
    const auto dir = scratchDir("LabelDuplicates");
    const auto names = dir / "dup.txt";
    writeText(names, "1 A\n2 B\n1 C\n");
    expectError([&] { io::readLabelTable(names); }, names.string(), "listed twice");
    const auto colours = dir / "dup.lut";
    writeText(colours, "4 1 2 3\n4 1 2 3\n");
    expectError([&] { io::readLabelTable(colours); }, colours.string(), "line 2");
}

TEST(LabelTableTest, AalNamesAndColours)
{
    VOLCLIP_REQUIRE_MRICRON(path, "aal.nii.gz");
    const auto table = io::findLabelTableBeside(path);
    ASSERT_TRUE(table.has_value());
    ASSERT_EQ(table->entries.size(), 116u);
    EXPECT_EQ(table->entries.at(1).name, "Precentral_L");
    EXPECT_EQ(table->entries.at(116).name, "Vermis_10");
    // aal.nii.lut bytes at index 1 and 3 (red, green, blue planes).
    EXPECT_TRUE(table->entries.at(1).hasColour);
    EXPECT_EQ(table->entries.at(1).colour, glm::u8vec3(204, 204, 204));
    EXPECT_EQ(table->entries.at(3).colour, glm::u8vec3(203, 149, 149));
    for (std::uint16_t id : io::readLabelMap(path).distinctLabels())
        EXPECT_TRUE(table->entries.count(id)) << "label " << id << " has no name";
}

} // namespace
} // namespace volclip::test
