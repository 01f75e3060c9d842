// The base library: what every message goes through, the warnings the command line holds, the
// name tables' lookups, trimming and splitting text, and parallelForChunks' cover of its range.

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/core/Names.h"
#include "volclip/core/ParallelFor.h"
#include "volclip/core/Text.h"

#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <vector>

namespace volclip {

enum class Fruit { Apple, Pear, Quince };

template <>
struct NameTable<Fruit> {
    static constexpr std::array<NamedValue<Fruit>, 3> entries{
        {{Fruit::Apple, "apple"}, {Fruit::Pear, "pear"}, {Fruit::Quince, "quince"}}};
};

} // namespace volclip

using namespace volclip;

TEST(CoreTest, OneLineEscapesControlCharactersAndBadBytesAndCutsLongMessages)
{
    EXPECT_EQ(oneLine("plain"), "plain");
    EXPECT_EQ(oneLine("two\nlines\tand\ra"), "two\\nlines\\tand\\ra");
    EXPECT_EQ(oneLine(std::string("nul\0byte", 8)), "nul\\x00byte");
    EXPECT_EQ(oneLine("bad \xff byte"), "bad \\xff byte");
    EXPECT_EQ(oneLine("caf\xc3\xa9"), "caf\xc3\xa9") << "UTF-8 stays";
    const std::string longMessage(kMaxMessageChars + 50, 'x');
    const std::string cut = oneLine(longMessage);
    EXPECT_EQ(cut.size(), kMaxMessageChars + 3);
    EXPECT_EQ(cut.substr(cut.size() - 3), "...");
    EXPECT_EQ(escapedText("a\nb", 10), "a\\nb");
}

TEST(CoreTest, HeldWarningsWaitInOrderUntilTakenAndDiscardedOnesAreGone)
{
    holdWarnings(true);
    warn("first");
    warn("second\nline");
    // As given: a front end that shows them its own way escapes them its own way.
    EXPECT_EQ(takeHeldWarnings(), (std::vector<std::string>{"first", "second\nline"}));
    warn("dropped");
    discardWarnings();
    EXPECT_TRUE(takeHeldWarnings().empty());
    holdWarnings(false);
}

TEST(CoreTest, NameTablesNameEachValueAndReadNamesBack)
{
    EXPECT_STREQ(nameOf(Fruit::Pear), "pear");
    EXPECT_EQ(valueNamed<Fruit>("quince"), Fruit::Quince);
    EXPECT_FALSE(valueNamed<Fruit>("plum").has_value());
    EXPECT_EQ(namesOf<Fruit>(), (std::vector<std::string>{"apple", "pear", "quince"}));
    EXPECT_EQ(nameList<Fruit>(" | "), "apple | pear | quince");
}

TEST(CoreTest, TrimTakesOffBlanksAtBothEndsOnly)
{
    EXPECT_EQ(trim("  Left-Hippocampus\t "), "Left-Hippocampus");
    EXPECT_EQ(trim("a b"), "a b") << "blanks inside stay";
    EXPECT_EQ(trim(" \t "), "");
    EXPECT_EQ(trim(""), "");
    EXPECT_EQ(trim("x"), "x");
    // Spaces and tabs by default; other white space only when asked for.
    EXPECT_EQ(trim(" name\n"), "name\n");
    EXPECT_EQ(trim("\r\n name\n\v\f", kWhiteSpace), "name");
    EXPECT_EQ(trim("--x--", "-"), "x");
}

TEST(CoreTest, SplitAtKeepsEveryPartEmptyOnesIncluded)
{
    using Parts = std::vector<std::string>;
    EXPECT_EQ(splitAt("37,38,41-44", ','), (Parts{"37", "38", "41-44"}));
    EXPECT_EQ(splitAt("a,,b", ','), (Parts{"a", "", "b"}));
    EXPECT_EQ(splitAt("", ','), (Parts{""}));
    EXPECT_EQ(splitAt("a,", ','), (Parts{"a", ""}));
    EXPECT_EQ(splitAt(",a", ','), (Parts{"", "a"}));
    EXPECT_EQ(splitAt("no separator", ','), (Parts{"no separator"}));
    EXPECT_EQ(splitAt(" a , b ", ','), (Parts{" a ", " b "})) << "parts are not trimmed";
    EXPECT_EQ(splitAt("1x2x3", 'x'), (Parts{"1", "2", "3"}));
}

TEST(CoreTest, ParallelForChunksVisitsEveryIndexOnce)
{
    for (const int count : {0, 1, 7, 1000}) {
        std::vector<std::atomic<int>> visits(static_cast<std::size_t>(count));
        parallelForChunks(count, 3, [&](int begin, int end) {
            for (int i = begin; i < end; ++i) ++visits[std::size_t(i)];
        });
        for (int i = 0; i < count; ++i) EXPECT_EQ(visits[std::size_t(i)].load(), 1) << i;
    }
}

TEST(CoreTest, ErrorsCarryTheirMessage)
{
    try {
        throw Error("file.nii: truncated");
    } catch (const std::exception& e) {
        EXPECT_STREQ(e.what(), "file.nii: truncated");
    }
    try {
        throw InternalError("a broken invariant");
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("a broken invariant"), std::string::npos);
    }
    EXPECT_DEATH(VOLCLIP_CHECK(1 + 1 == 3), "CHECK\\(1 \\+ 1 == 3\\) failed");
}
