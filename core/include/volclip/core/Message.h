#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace volclip {

/// Longest message volclip prints, in characters before escaping is counted: a longer one is cut
/// and ends in "...".
inline constexpr std::size_t kMaxMessageChars = 300;

/// A message as volclip prints it, on one line whatever it holds: control characters (a newline
/// in a file name or a preset key, a library's multi-line text) become `\n`, `\t`, `\r` or
/// `\xNN`, bytes that are not UTF-8 `\xNN`, and the result is cut at kMaxMessageChars with "...".
/// Every error and warning the command line, the viewer and Python show goes through it; the
/// message itself already names the file first.
std::string oneLine(std::string_view message);

/// Text from a file (a DICOM patient name, a label's name, a path) as a terminal may be given it:
/// escaped as oneLine escapes, and cut with "..." only past `maxChars` characters.
std::string escapedText(std::string_view text, std::size_t maxChars = std::string_view::npos);

/// A warning on stderr, as "volclip: warning: <oneLine(message)>": printed at once, or, while
/// warnings are held (the command line holds them), kept until flushWarnings(), so that a warning
/// never precedes the error that ends a command (the error discards them). Thread-safe.
void warn(std::string_view message);
/// Whether warn() holds warnings (off at start; the command line turns it on for its commands,
/// the viewer off again once its window is open).
void holdWarnings(bool hold);
/// Print the warnings held so far (in order) and forget them.
void flushWarnings();
/// Forget the warnings held so far without printing them (before printing an error).
void discardWarnings();
/// The warnings held so far, in order, forgotten here: for a front end that shows them its own
/// way (the Python module issues them as UserWarning).
std::vector<std::string> takeHeldWarnings();

} // namespace volclip
