#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace volclip::batch {

/// One rendered view of a subject, as the contact sheet shows it.
struct ReportPicture {
    std::string view;      ///< the view's name: "preset", "left", ...
    std::string link;      ///< the full picture, relative to index.html: "sub-01/left.png"
    std::string thumbnail; ///< a data: URI ("data:image/png;base64,...") shown in the sheet
};

/// One subject of the cohort: its pictures and structure volumes, or why it failed.
struct ReportRow {
    std::string subject;
    bool ok = true;
    std::string error;                            ///< one line, when !ok
    std::vector<ReportPicture> pictures;          ///< in the report's view order; empty when failed
    std::vector<std::optional<double>> volumesMl; ///< one per Report::structures; nullopt: unknown
};

/// What `volclip batch` writes to DIR/index.html.
struct Report {
    std::string title;                   ///< "volclip cohort: hippocampi-probe"
    std::string generated;               ///< e.g. "2026-12-25 10:42 UTC, volclip 0.3.0"
    std::vector<std::string> views;      ///< column order
    std::vector<std::string> structures; ///< volume columns, e.g. "Hippocampus_L|Left-Hippocampus"
    std::vector<ReportRow> rows;         ///< the writer sorts nothing: rows as given
};

/// The page: one self-contained HTML5 file (inline CSS and JS, no network access, no external
/// files except the links to full pictures), for quality control of a cohort at a glance.
///
/// A header (title, generated line, counts) over a table `<table id="cohort">` with a column for
/// the subject, one per view and one per structure's volume in mL. Each body row is
/// `<tr class="subject" data-subject="ID">`; a failed subject's row also has class `failed` and
/// shows its error in a `<td class="error">` across the view columns. Volume cells carry
/// `data-value` (absent when the volume is unknown or not finite, shown as "—"). Clicking the
/// subject header (`th.sort.subject`) or a volume header (`th.sort.volume[data-column=N]`, N the
/// index in Report::structures) sorts the rows, ascending then descending; unknown volumes stay
/// last.
///
/// Every text is HTML-escaped: subject ids and errors are user data. Links are percent-encoded
/// (a subject id may hold '#', '?' or ':'), so a link is always a relative path. A thumbnail
/// that is not a data:image/ URI is not shown (the page loads nothing from elsewhere); its cell
/// then holds a text link to the full picture. A picture is placed in the column of its view;
/// a view a subject has no picture for shows an empty cell.
std::string reportHtml(const Report& report);

/// Standard base64 (RFC 4648 §4, with padding) of bytes, for data URIs.
std::string base64(std::string_view bytes);

} // namespace volclip::batch
