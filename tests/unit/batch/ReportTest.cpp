// The cohort contact sheet as text: what each row shows, that user data cannot become markup,
// and base64 for the thumbnails' data URIs. tests/python/report_browser.py checks the same page
// in a browser (layout, images, sorting).

#include "volclip/batch/Report.h"

#include <gtest/gtest.h>

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

using namespace volclip::batch;

namespace {

/// A PNG signature, not a whole PNG: the writer only passes the URI through.
const std::string kThumbnail = "data:image/png;base64,iVBORw0KGgo=";

ReportRow renderedRow(const std::string& subject, std::vector<std::optional<double>> volumesMl)
{
    ReportRow row;
    row.subject = subject;
    row.pictures = {{"preset", subject + "/preset.png", kThumbnail},
                    {"left", subject + "/left.png", kThumbnail}};
    row.volumesMl = std::move(volumesMl);
    return row;
}

ReportRow failedRow(const std::string& subject, const std::string& error)
{
    ReportRow row;
    row.subject = subject;
    row.ok = false;
    row.error = error;
    row.volumesMl = {std::nullopt, std::nullopt};
    return row;
}

Report cohort(std::vector<ReportRow> rows)
{
    Report report;
    report.title = "volclip cohort: hippocampi-probe";
    report.generated = "2026-12-25 10:42 UTC, volclip 0.3.0";
    report.views = {"preset", "left"};
    report.structures = {"Hippocampus_L", "Hippocampus_R"};
    report.rows = std::move(rows);
    return report;
}

std::size_t occurrences(std::string_view text, std::string_view part)
{
    std::size_t count = 0;
    for (std::size_t at = text.find(part); at != std::string_view::npos;
         at = text.find(part, at + part.size()))
        ++count;
    return count;
}

/// The <tr>...</tr> of the row whose data-subject attribute reads `escapedSubject`; empty when
/// there is none.
std::string rowOf(const std::string& html, const std::string& escapedSubject)
{
    const std::size_t attribute = html.find("data-subject=\"" + escapedSubject + "\"");
    if (attribute == std::string::npos) return {};
    const std::size_t begin = html.rfind("<tr", attribute);
    const std::size_t end = html.find("</tr>", attribute);
    return html.substr(begin, end + 5 - begin);
}

/// The cell of `row` that has data-column="column" (a volume cell).
std::string volumeCell(const std::string& row, int column)
{
    const std::size_t attribute = row.find("data-column=\"" + std::to_string(column) + "\"");
    if (attribute == std::string::npos) return {};
    const std::size_t begin = row.rfind("<td", attribute);
    const std::size_t end = row.find("</td>", attribute);
    return row.substr(begin, end + 5 - begin);
}

} // namespace

TEST(ReportTest, Base64MatchesTheTestVectorsOfRfc4648)
{
    // RFC 4648 §10.
    EXPECT_EQ(base64(""), "");
    EXPECT_EQ(base64("f"), "Zg==");
    EXPECT_EQ(base64("fo"), "Zm8=");
    EXPECT_EQ(base64("foo"), "Zm9v");
    EXPECT_EQ(base64("foob"), "Zm9vYg==");
    EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
    EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
}

TEST(ReportTest, Base64TakesEveryByteValue)
{
    EXPECT_EQ(base64(std::string_view("\x00\xff", 2)), "AP8=");
    EXPECT_EQ(base64("\xfb\xff\xbf"), "+/+/") << "the last two letters of the alphabet";
    EXPECT_EQ(base64("\x89PNG\r\n\x1a\n"), "iVBORw0KGgo=") << "a PNG's signature";
}

TEST(ReportTest, HostileSubjectIdAndErrorAreEscapedEverywhere)
{
    const std::string subject = "<script>alert(\"x\")</script>&'";
    const std::string error = "<img src=x onerror=alert(1)> \"quoted\" & 'single'";
    Report report = cohort({renderedRow(subject, {1.0, 2.0}), failedRow(subject + "2", error)});
    report.title = "<b>title</b>";
    const std::string html = reportHtml(report);

    EXPECT_EQ(occurrences(html, "<script"), 1u) << "only the page's own script";
    EXPECT_EQ(html.find("<img src=x"), std::string::npos);
    EXPECT_EQ(html.find("<b>title"), std::string::npos);
    EXPECT_NE(html.find("<title>&lt;b&gt;title&lt;/b&gt;</title>"), std::string::npos);

    const std::string escapedSubject =
        "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;&#39;";
    const std::string row = rowOf(html, escapedSubject);
    ASSERT_FALSE(row.empty()) << "the data-subject attribute holds the escaped id";
    EXPECT_NE(row.find("<td class=\"id\">" + escapedSubject + "</td>"), std::string::npos) << row;
    EXPECT_NE(row.find("alt=\"" + escapedSubject + ", left\""), std::string::npos) << row;

    const std::string failed = rowOf(html, escapedSubject + "2");
    ASSERT_FALSE(failed.empty());
    EXPECT_NE(failed.find("&lt;img src=x onerror=alert(1)&gt; &quot;quoted&quot; &amp; "
                          "&#39;single&#39;</td>"),
              std::string::npos)
        << failed;
}

TEST(ReportTest, LinksArePercentEncodedPathsAndOnlyDataThumbnailsAreShown)
{
    ReportRow row = renderedRow("sub #1?", {1.0, 2.0});
    row.pictures[0].link = "sub #1?/preset.png";
    row.pictures[1].link = "javascript:alert(1)";
    row.pictures[1].thumbnail = "https://example.org/left.png";
    const std::string html = reportHtml(cohort({row}));

    EXPECT_NE(html.find("href=\"sub%20%231%3F/preset.png\""), std::string::npos);
    EXPECT_NE(html.find("href=\"javascript%3Aalert%281%29\""), std::string::npos);
    EXPECT_EQ(html.find("example.org"), std::string::npos) << "nothing is fetched from elsewhere";
    EXPECT_EQ(occurrences(html, "<img "), 1u);
    EXPECT_EQ(occurrences(html, "src=\"data:image/png;base64,"), 1u);
}

TEST(ReportTest, FailedRowShowsItsErrorAcrossTheViewColumnsAndNoPicture)
{
    const std::string html = reportHtml(cohort(
        {renderedRow("sub-01", {1.0, 2.0}), failedRow("sub-02", "sub-02.nii.gz: not a NIfTI-1")}));
    const std::string row = rowOf(html, "sub-02");
    ASSERT_FALSE(row.empty());
    EXPECT_NE(row.find("<tr class=\"subject failed\""), std::string::npos) << row;
    EXPECT_NE(row.find("<td class=\"error\" colspan=\"2\">sub-02.nii.gz: not a NIfTI-1</td>"),
              std::string::npos)
        << row;
    EXPECT_EQ(row.find("<img"), std::string::npos) << row;
    EXPECT_EQ(row.find("href="), std::string::npos) << row;

    const std::string rendered = rowOf(html, "sub-01");
    EXPECT_EQ(rendered.find("failed"), std::string::npos) << rendered;
    EXPECT_EQ(occurrences(rendered, "<img "), 2u) << rendered;
}

TEST(ReportTest, OneBodyRowPerSubjectInTheOrderGiven)
{
    const std::string html =
        reportHtml(cohort({renderedRow("sub-10", {1.0, 2.0}), renderedRow("sub-02", {3.0, 4.0}),
                           failedRow("sub-03", "no labels"), renderedRow("sub-01", {5.0, 6.0})}));
    EXPECT_EQ(occurrences(html, "<tr class=\"subject"), 4u);
    const std::size_t first = html.find("data-subject=\"sub-10\"");
    const std::size_t second = html.find("data-subject=\"sub-02\"");
    const std::size_t third = html.find("data-subject=\"sub-03\"");
    const std::size_t fourth = html.find("data-subject=\"sub-01\"");
    ASSERT_NE(fourth, std::string::npos);
    EXPECT_LT(first, second);
    EXPECT_LT(second, third);
    EXPECT_LT(third, fourth);
    EXPECT_NE(html.find("4 subjects, 3 rendered, <span class=\"failed-count\">1 failed</span>"),
              std::string::npos);
    EXPECT_NE(html.find("<table id=\"cohort\">"), std::string::npos);
    EXPECT_NE(html.find("<th class=\"sort subject\""), std::string::npos);
    EXPECT_NE(html.find("<th class=\"sort volume\" tabindex=\"0\" data-column=\"1\""),
              std::string::npos);
}

TEST(ReportTest, VolumesHaveTwoDecimalsAndUnknownOnesADashWithoutValue)
{
    const double nan = std::numeric_limits<double>::quiet_NaN();
    Report report = cohort({renderedRow("sub-01", {3512.346, std::nullopt}),
                            renderedRow("sub-02", {2.0, nan}), renderedRow("sub-03", {0.5})});
    const std::string html = reportHtml(report);

    const std::string first = rowOf(html, "sub-01");
    EXPECT_EQ(volumeCell(first, 0),
              "<td class=\"volume\" data-column=\"0\" data-value=\"3512.346\">3512.35</td>");
    EXPECT_EQ(volumeCell(first, 1), "<td class=\"volume unknown\" data-column=\"1\">\u2014</td>");

    const std::string second = rowOf(html, "sub-02");
    EXPECT_EQ(volumeCell(second, 0),
              "<td class=\"volume\" data-column=\"0\" data-value=\"2\">2.00</td>");
    EXPECT_EQ(volumeCell(second, 1), "<td class=\"volume unknown\" data-column=\"1\">\u2014</td>")
        << "a volume that is not a number is unknown";

    const std::string third = rowOf(html, "sub-03");
    EXPECT_EQ(volumeCell(third, 1), "<td class=\"volume unknown\" data-column=\"1\">\u2014</td>")
        << "a row with fewer volumes than structures";
    EXPECT_EQ(occurrences(html, "data-value="), 3u);
}

TEST(ReportTest, PicturesGoToTheColumnOfTheirView)
{
    ReportRow row = renderedRow("sub-01", {1.0, 2.0});
    row.pictures = {{"left", "sub-01/left.png", kThumbnail}};
    const std::string html = reportHtml(cohort({row}));
    const std::string cells = rowOf(html, "sub-01");
    const std::size_t empty = cells.find("<td class=\"picture\"></td>");
    const std::size_t left = cells.find("href=\"sub-01/left.png\"");
    ASSERT_NE(empty, std::string::npos) << "no preset picture: an empty cell\n" << cells;
    EXPECT_LT(empty, left) << cells;
}

TEST(ReportTest, EmptyCohortStillHasTheTable)
{
    const std::string html = reportHtml(cohort({}));
    EXPECT_NE(html.find("0 subjects, 0 rendered, 0 failed"), std::string::npos);
    EXPECT_NE(html.find("<table id=\"cohort\">"), std::string::npos);
    EXPECT_EQ(occurrences(html, "<tr class=\"subject"), 0u);
}

TEST(ReportTest, StructureHeadersNameTheUnitAndMayBreakAfterEachBar)
{
    Report report = cohort({renderedRow("sub-01", {1.0})});
    report.structures = {"Hippocampus_L|Left-Hippocampus"};
    const std::string html = reportHtml(report);
    EXPECT_NE(html.find(">Hippocampus_L|<wbr>Left-Hippocampus (mL)</th>"), std::string::npos);
    EXPECT_EQ(occurrences(html, "<td class=\"volume"), 1u) << "one volume column";
}
