#include "volclip/batch/Report.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <system_error>

namespace volclip::batch {

namespace {

/// Shown for a volume that is not known.
constexpr std::string_view kUnknown = "\u2014";

/// Thumbnails are shown this wide (CSS pixels): five views and a few volumes fit a laptop screen.
constexpr int kThumbnailWidthPx = 160;

/// Light by default, dark when the system asks for it. The header row stays in view while the
/// cohort scrolls; failed rows carry a red bar and tint that stand out in a long table.
constexpr std::string_view kStyle = R"css(
:root {
    color-scheme: light dark;
    --background: #f5f6f7; --text: #1c2024; --muted: #5d6873; --line: #d4d8dc;
    --head: #e6e9ec; --hover: #eef1f4; --accent: #1a5fb4;
    --failed-background: #fbe9e7; --failed-text: #a3221a;
}
@media (prefers-color-scheme: dark) {
    :root {
        --background: #17191c; --text: #e3e6e9; --muted: #98a2ac; --line: #343a40;
        --head: #23272b; --hover: #1f2327; --accent: #78aeed;
        --failed-background: #3a1d1b; --failed-text: #ff9b91;
    }
}
body { margin: 0; padding: 16px 20px; background: var(--background); color: var(--text);
       font: 14px/1.4 system-ui, -apple-system, "Segoe UI", sans-serif; }
header h1 { margin: 0 0 4px; font-size: 20px; font-weight: 600; }
header p { margin: 2px 0; color: var(--muted); }
header .counts { color: var(--text); }
header .counts .failed-count { color: var(--failed-text); font-weight: 600; }
header .hint { font-size: 12px; }
table { margin-top: 12px; border-collapse: separate; border-spacing: 0; }
th, td { padding: 4px 8px; border-bottom: 1px solid var(--line); text-align: left;
         vertical-align: middle; }
thead th { position: sticky; top: 0; z-index: 1; background: var(--head); white-space: nowrap;
           font-weight: 600; }
thead th.volume { white-space: normal; max-width: 11em; overflow-wrap: break-word; }
th.sort { cursor: pointer; user-select: none; }
th.sort:hover, th.sort:focus-visible { color: var(--accent); }
th.sort::after { content: "\2195"; margin-left: 4px; opacity: 0.35; }
th.sort[aria-sort="ascending"]::after { content: "\25B2"; opacity: 1; }
th.sort[aria-sort="descending"]::after { content: "\25BC"; opacity: 1; }
tbody tr:hover td { background: var(--hover); }
td.id { font-family: ui-monospace, "DejaVu Sans Mono", monospace; white-space: nowrap; }
td.picture { padding: 3px; }
td.picture img { display: block; height: auto; background: #000; }
td.volume, th.volume { text-align: right; font-variant-numeric: tabular-nums; }
td.volume.unknown { color: var(--muted); }
tr.failed td { background: var(--failed-background); }
tr.failed td.id { box-shadow: inset 4px 0 var(--failed-text); }
td.error { color: var(--failed-text); font-weight: 600; }
.badge { margin-left: 6px; padding: 0 5px; border-radius: 3px; font: 600 11px system-ui,
         sans-serif; background: var(--failed-text); color: var(--background); }
)css";

/// Sorting by a clicked header: the subject by a numeric-aware collation ("sub-2" before
/// "sub-10"), a volume by value with unknown volumes last in both directions. Array sort is
/// stable, so ties keep their current order.
constexpr std::string_view kScript = R"js(
(() => {
    'use strict';
    const table = document.getElementById('cohort');
    const body = table.tBodies[0];
    const names = new Intl.Collator(undefined, {numeric: true, sensitivity: 'base'});
    const volumeOf = (row, column) => {
        const cell = row.querySelector(`td.volume[data-column="${column}"]`);
        return cell && cell.hasAttribute('data-value') ? Number(cell.dataset.value) : null;
    };
    const bySubject = direction => (a, b) =>
        direction * names.compare(a.dataset.subject, b.dataset.subject);
    const byVolume = (column, direction) => (a, b) => {
        const x = volumeOf(a, column), y = volumeOf(b, column);
        if (x === null || y === null) return (x === null) - (y === null);
        return direction * (x - y);
    };
    function sortBy(header) {
        const descending = header.getAttribute('aria-sort') === 'ascending';
        const direction = descending ? -1 : 1;
        const rows = Array.from(body.rows);
        rows.sort(header.classList.contains('volume') ? byVolume(header.dataset.column, direction)
                                                     : bySubject(direction));
        for (const other of table.querySelectorAll('th.sort')) other.removeAttribute('aria-sort');
        header.setAttribute('aria-sort', descending ? 'descending' : 'ascending');
        body.append(...rows);
    }
    for (const header of table.querySelectorAll('th.sort')) {
        header.addEventListener('click', () => sortBy(header));
        header.addEventListener('keydown', event => {
            if (event.key !== 'Enter' && event.key !== ' ') return;
            event.preventDefault();
            sortBy(header);
        });
    }
})();
)js";

/// `text` safe in element content and in quoted attribute values.
std::string escaped(std::string_view text)
{
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&#39;"; break;
        default: out += c;
        }
    }
    return out;
}

/// `path` with every byte but RFC 3986's unreserved ones and '/' percent-encoded, so that a
/// subject id holding '#', '?', '%', ':' or a space still links to its file, and no link can
/// become a scheme ("javascript:...") or leave the page's folder by a host ("//host/...").
std::string percentEncodedPath(std::string_view path)
{
    constexpr std::string_view kHex = "0123456789ABCDEF";
    std::string out;
    for (const char c : path) {
        const auto byte = static_cast<unsigned char>(c);
        const bool unreserved = (byte >= 'A' && byte <= 'Z') || (byte >= 'a' && byte <= 'z') ||
                                (byte >= '0' && byte <= '9') || c == '-' || c == '.' || c == '_' ||
                                c == '~';
        if (unreserved || c == '/') {
            out += c;
        } else {
            out += '%';
            out += kHex[byte >> 4];
            out += kHex[byte & 0xF];
        }
    }
    // A leading "//" would name a host; a relative "./" in front keeps it a path.
    if (out.starts_with("//")) out.insert(0, ".");
    return out;
}

/// `value` by std::to_chars (locale-independent): fixed with `decimals`, or without them the
/// shortest text that reads back as the same double.
std::string number(double value, std::optional<int> decimals = std::nullopt)
{
    std::array<char, 64> buffer{};
    const std::to_chars_result result =
        decimals ? std::to_chars(buffer.data(), buffer.data() + buffer.size(), value,
                                 std::chars_format::fixed, *decimals)
                 : std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    if (result.ec != std::errc()) return std::string(kUnknown);
    return std::string(buffer.data(), result.ptr);
}

std::string plural(std::size_t count, std::string_view one, std::string_view many)
{
    return std::to_string(count) + " " + std::string(count == 1 ? one : many);
}

/// "12 subjects, 11 rendered, 1 failed", the failed count marked when there is one.
std::string countsHtml(const std::vector<ReportRow>& rows)
{
    const auto rendered = static_cast<std::size_t>(
        std::count_if(rows.begin(), rows.end(), [](const ReportRow& row) { return row.ok; }));
    const std::size_t failed = rows.size() - rendered;
    std::string failedText = std::to_string(failed) + " failed";
    if (failed > 0) failedText = "<span class=\"failed-count\">" + failedText + "</span>";
    return plural(rows.size(), "subject", "subjects") + ", " + std::to_string(rendered) +
           " rendered, " + failedText;
}

/// The view columns a table has: one per view, and one even when there are no views, so that a
/// failed row's error has a cell of its own.
std::size_t pictureColumns(const Report& report)
{
    return std::max<std::size_t>(1, report.views.size());
}

void appendHeader(std::string& out, const Report& report)
{
    out += "<header>\n<h1>" + escaped(report.title) + "</h1>\n";
    if (!report.generated.empty())
        out += "<p class=\"generated\">" + escaped(report.generated) + "</p>\n";
    out += "<p class=\"counts\">" + countsHtml(report.rows) + "</p>\n";
    out += "<p class=\"hint\">Click a column header to sort; click a picture to open it at full "
           "size.</p>\n</header>\n";
}

/// `html` with a line-break opportunity after each '|', where a structure name joins the names
/// one structure has in several atlases ("Hippocampus_L|Left-Hippocampus").
std::string breakableAtBars(const std::string& html)
{
    std::string out;
    for (const char c : html) out += c == '|' ? std::string("|<wbr>") : std::string(1, c);
    return out;
}

void appendTableHead(std::string& out, const Report& report)
{
    out += "<thead><tr>\n<th class=\"sort subject\" tabindex=\"0\">Subject</th>\n";
    if (report.views.empty()) out += "<th class=\"view\">Pictures</th>\n";
    for (const std::string& view : report.views)
        out += "<th class=\"view\">" + escaped(view) + "</th>\n";
    for (std::size_t column = 0; column < report.structures.size(); ++column) {
        out += "<th class=\"sort volume\" tabindex=\"0\" data-column=\"" + std::to_string(column) +
               "\" title=\"" + escaped(report.structures[column]) + ", mL\">" +
               breakableAtBars(escaped(report.structures[column])) + " (mL)</th>\n";
    }
    out += "</tr></thead>\n";
}

/// The cell of one view: the thumbnail inside a link to the full picture.
void appendPictureCell(std::string& out, const std::string& subject, const ReportPicture& picture)
{
    out += "<td class=\"picture\"><a href=\"" + escaped(percentEncodedPath(picture.link)) +
           "\" target=\"_blank\" rel=\"noopener\">";
    if (picture.thumbnail.starts_with("data:image/")) {
        out += "<img src=\"" + escaped(picture.thumbnail) + "\" width=\"" +
               std::to_string(kThumbnailWidthPx) + "\" alt=\"" + escaped(subject) + ", " +
               escaped(picture.view) + "\">";
    } else {
        out += escaped(picture.view);
    }
    out += "</a></td>\n";
}

void appendPictureCells(std::string& out, const Report& report, const ReportRow& row)
{
    if (!row.ok) {
        out += "<td class=\"error\" colspan=\"" + std::to_string(pictureColumns(report)) + "\">" +
               escaped(row.error) + "</td>\n";
        return;
    }
    if (report.views.empty()) out += "<td class=\"picture\"></td>\n";
    for (const std::string& view : report.views) {
        const auto picture =
            std::find_if(row.pictures.begin(), row.pictures.end(),
                         [&](const ReportPicture& candidate) { return candidate.view == view; });
        if (picture == row.pictures.end())
            out += "<td class=\"picture\"></td>\n";
        else
            appendPictureCell(out, row.subject, *picture);
    }
}

void appendVolumeCells(std::string& out, const Report& report, const ReportRow& row)
{
    for (std::size_t column = 0; column < report.structures.size(); ++column) {
        const std::optional<double> volume =
            column < row.volumesMl.size() ? row.volumesMl[column] : std::nullopt;
        const std::string index = std::to_string(column);
        if (volume && std::isfinite(*volume)) {
            out += "<td class=\"volume\" data-column=\"" + index + "\" data-value=\"" +
                   number(*volume) + "\">" + number(*volume, 2) + "</td>\n";
        } else {
            out += "<td class=\"volume unknown\" data-column=\"" + index + "\">" +
                   std::string(kUnknown) + "</td>\n";
        }
    }
}

void appendRow(std::string& out, const Report& report, const ReportRow& row)
{
    const std::string subject = escaped(row.subject);
    out += std::string("<tr class=\"subject") + (row.ok ? "" : " failed") + "\" data-subject=\"" +
           subject + "\">\n<td class=\"id\">" + subject;
    if (!row.ok) out += "<span class=\"badge\">failed</span>";
    out += "</td>\n";
    appendPictureCells(out, report, row);
    appendVolumeCells(out, report, row);
    out += "</tr>\n";
}

void appendTable(std::string& out, const Report& report)
{
    out += "<table id=\"cohort\">\n";
    appendTableHead(out, report);
    out += "<tbody>\n";
    for (const ReportRow& row : report.rows) appendRow(out, report, row);
    out += "</tbody>\n</table>\n";
    if (report.rows.empty()) out += "<p class=\"empty\">No subjects.</p>\n";
}

} // namespace

std::string reportHtml(const Report& report)
{
    std::string out;
    // The policy holds the page to what it says it is: inline style and script, data: images,
    // nothing fetched from anywhere (the links to full pictures are navigation, not fetches).
    out += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
           "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
           "img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'\">\n"
           "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
           "<title>" +
           escaped(report.title) + "</title>\n<style>";
    out += kStyle;
    out += "</style>\n</head>\n<body>\n";
    appendHeader(out, report);
    appendTable(out, report);
    out += "<script>";
    out += kScript;
    out += "</script>\n</body>\n</html>\n";
    return out;
}

std::string base64(std::string_view bytes)
{
    constexpr std::string_view kAlphabet =
        "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes.size(); i += 3) {
        const std::size_t count = std::min<std::size_t>(3, bytes.size() - i);
        std::uint32_t group = 0;
        for (std::size_t k = 0; k < 3; ++k) {
            const auto byte = k < count ? static_cast<unsigned char>(bytes[i + k]) : 0u;
            group = group << 8 | byte;
        }
        // `count` bytes fill count + 1 of the four sextets; '=' pads the rest (§4).
        for (std::size_t k = 0; k < 4; ++k)
            out += k <= count ? kAlphabet[(group >> (18 - 6 * k)) & 0x3F] : '=';
    }
    return out;
}

} // namespace volclip::batch
