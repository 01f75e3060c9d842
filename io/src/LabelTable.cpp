#include "volclip/io/LabelTable.h"

#include "ReaderSupport.h"

#include "volclip/io/AtomicFile.h"
#include "volclip/core/Error.h"
#include "volclip/io/SlicerSegmentation.h"

#include <cctype>
#include <cstdlib>
#include <cmath>
#include <algorithm>
#include <charconv>
#include <fstream>
#include <sstream>
#include <system_error>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io {

glm::vec3 paletteColour(std::uint16_t id)
{
    const double hue = std::fmod(double(id) * 0.618033988749895, 1.0) * 6.0;
    const double x = 1.0 - std::abs(std::fmod(hue, 2.0) - 1.0);
    const glm::dvec3 rgb = hue < 1   ? glm::dvec3(1, x, 0)
                           : hue < 2 ? glm::dvec3(x, 1, 0)
                           : hue < 3 ? glm::dvec3(0, 1, x)
                           : hue < 4 ? glm::dvec3(0, x, 1)
                           : hue < 5 ? glm::dvec3(x, 0, 1)
                                     : glm::dvec3(1, 0, x);
    return glm::vec3(0.35 + 0.65 * rgb);
}

namespace {

// mricron's binary colour table: 256 reds, then 256 greens, then 256 blues.
constexpr std::size_t kBinaryLutBytes = 768;

std::vector<std::string> tokens(const std::string& line)
{
    std::vector<std::string> result;
    std::istringstream stream(line);
    for (std::string token; stream >> token;) result.push_back(token);
    return result;
}

bool parseUnsigned(const std::string& token, long maximum, long& value)
{
    const auto result = std::from_chars(token.data(), token.data() + token.size(), value);
    return result.ec == std::errc() && result.ptr == token.data() + token.size() && value >= 0 &&
           value <= maximum;
}

bool isCommentOrBlank(const std::string& line)
{
    const std::string text = detail::trim(line);
    return text.empty() || text.front() == '#' || text.rfind("//", 0) == 0 || text.front() == ';';
}

std::vector<std::string> readLines(const fs::path& path)
{
    detail::requireRegularFile(path);
    std::ifstream file(path, std::ios::binary);
    if (!file) detail::fail(path, "cannot open");
    std::vector<std::string> lines;
    for (std::string line; std::getline(file, line);) {
        if (line.find('\0') != std::string::npos) detail::fail(path, "not a text label table");
        if (!line.empty() && line.back() == '\r') line.pop_back();
        lines.push_back(line);
    }
    return lines;
}

[[noreturn]] void badLine(const fs::path& path, std::size_t number, const std::string& expected,
                          const std::string& line)
{
    detail::fail(path, "line " + std::to_string(number) + ": expected '" + expected + "', got '" +
                           detail::trim(line) + "'");
}

void addEntry(LabelTable& table, long id, LabelEntry entry, const fs::path& path, std::size_t line)
{
    if (!table.entries.emplace(std::uint16_t(id), std::move(entry)).second)
        detail::fail(path, "line " + std::to_string(line) + ": label " + std::to_string(id) +
                               " is listed twice");
}

/// ITK-SNAP label description: IDX R G B A VIS MSH "LABEL" (A in 0..1, the name quoted).
void readItkSnapLine(LabelTable& table, const fs::path& path, std::size_t n,
                     const std::string& line)
{
    const std::size_t open = line.find('"');
    const std::size_t close = line.find('"', open + 1);
    const std::vector<std::string> fields = tokens(line.substr(0, open));
    long id = 0, r = 0, g = 0, b = 0;
    if (close == std::string::npos || fields.size() != 7 || !parseUnsigned(fields[0], 65535, id) ||
        !parseUnsigned(fields[1], 255, r) || !parseUnsigned(fields[2], 255, g) ||
        !parseUnsigned(fields[3], 255, b))
        badLine(path, n + 1, "IDX R G B A VIS MSH \"LABEL\"", line);
    LabelEntry entry;
    entry.name = line.substr(open + 1, close - open - 1);
    entry.colour = glm::u8vec3(r, g, b);
    entry.hasColour = true;
    addEntry(table, id, std::move(entry), path, n + 1);
}

/// "ID Name [extra...]" (mricron); "ID Name R G B A" (FreeSurfer *LUT.txt, 3D Slicer .ctbl) also
/// gives colours; a line with a quoted name is ITK-SNAP's label description.
LabelTable readNames(const fs::path& path)
{
    LabelTable table;
    const std::vector<std::string> lines = readLines(path);
    for (std::size_t n = 0; n < lines.size(); ++n) {
        if (isCommentOrBlank(lines[n])) continue;
        if (lines[n].find('"') != std::string::npos) {
            readItkSnapLine(table, path, n, lines[n]);
            continue;
        }
        const std::vector<std::string> fields = tokens(lines[n]);
        long id = 0;
        if (fields.size() < 2 || !parseUnsigned(fields[0], 65535, id))
            badLine(path, n + 1, "ID Name", lines[n]);
        LabelEntry entry;
        entry.name = fields[1];
        long r = 0, g = 0, b = 0, a = 0;
        if (fields.size() == 6 && parseUnsigned(fields[2], 255, r) &&
            parseUnsigned(fields[3], 255, g) && parseUnsigned(fields[4], 255, b) &&
            parseUnsigned(fields[5], 255, a)) {
            entry.colour = glm::u8vec3(r, g, b);
            entry.hasColour = true;
        }
        addEntry(table, id, std::move(entry), path, n + 1);
    }
    return table;
}

/// A BIDS segmentation's table (`*_dseg.tsv`): a header of tab-separated column names with
/// `index` and `name` among them, `color` (#RRGGBB) optional, then one label per line.
LabelTable readBidsTable(const fs::path& path)
{
    const std::vector<std::string> lines = readLines(path);
    const auto fields = [](const std::string& line) {
        std::vector<std::string> out;
        std::size_t start = 0;
        for (std::size_t tab = line.find('\t');; tab = line.find('\t', start)) {
            out.push_back(detail::trim(line.substr(start, tab - start)));
            if (tab == std::string::npos) break;
            start = tab + 1;
        }
        return out;
    };
    std::size_t n = 0;
    while (n < lines.size() && detail::trim(lines[n]).empty()) ++n;
    if (n == lines.size()) detail::fail(path, "empty (expected a header: index, name, ...)");
    const std::vector<std::string> header = fields(lines[n]);
    const auto column = [&](const char* name) {
        const auto at = std::find(header.begin(), header.end(), name);
        return at == header.end() ? std::string::npos : std::size_t(at - header.begin());
    };
    const std::size_t index = column("index");
    const std::size_t nameColumn = column("name");
    const std::size_t colour = column("color");
    if (index == std::string::npos || nameColumn == std::string::npos)
        detail::fail(path, "line " + std::to_string(n + 1) +
                               ": the header has no index and name columns (a BIDS dseg.tsv)");
    LabelTable table;
    for (++n; n < lines.size(); ++n) {
        if (detail::trim(lines[n]).empty()) continue;
        const std::vector<std::string> row = fields(lines[n]);
        long id = 0;
        if (row.size() != header.size() || !parseUnsigned(row[index], 65535, id) ||
            row[nameColumn].empty())
            badLine(path, n + 1, "index<TAB>name ... as the header says", lines[n]);
        LabelEntry entry;
        entry.name = row[nameColumn];
        long rgb = 0;
        if (colour != std::string::npos && row[colour].size() == 7 && row[colour][0] == '#') {
            const char* digits = row[colour].data() + 1;
            if (std::from_chars(digits, digits + 6, rgb, 16).ptr == digits + 6) {
                entry.colour = glm::u8vec3((rgb >> 16) & 255, (rgb >> 8) & 255, rgb & 255);
                entry.hasColour = true;
            }
        }
        addEntry(table, id, std::move(entry), path, n + 1);
    }
    return table;
}

LabelTable readColours(const fs::path& path)
{
    detail::requireRegularFile(path);
    std::error_code error;
    const auto size = fs::file_size(path, error);
    if (error) detail::fail(path, "cannot read: " + error.message());
    LabelTable table;
    if (size == kBinaryLutBytes) {
        std::ifstream file(path, std::ios::binary);
        std::vector<char> bytes(kBinaryLutBytes);
        if (!file.read(bytes.data(), std::streamsize(bytes.size())))
            detail::fail(path, "cannot read the colour table");
        for (std::size_t id = 0; id < 256; ++id) {
            LabelEntry entry;
            entry.colour = glm::u8vec3(static_cast<unsigned char>(bytes[id]),
                                       static_cast<unsigned char>(bytes[256 + id]),
                                       static_cast<unsigned char>(bytes[512 + id]));
            entry.hasColour = true;
            table.entries[std::uint16_t(id)] = entry;
        }
        return table;
    }
    const std::vector<std::string> lines = readLines(path);
    for (std::size_t n = 0; n < lines.size(); ++n) {
        if (isCommentOrBlank(lines[n])) continue;
        const std::vector<std::string> fields = tokens(lines[n]);
        long id = 0, r = 0, g = 0, b = 0;
        if (fields.size() < 4 || !parseUnsigned(fields[0], 65535, id) ||
            !parseUnsigned(fields[1], 255, r) || !parseUnsigned(fields[2], 255, g) ||
            !parseUnsigned(fields[3], 255, b))
            badLine(path, n + 1, "ID R G B", lines[n]);
        LabelEntry entry;
        entry.colour = glm::u8vec3(r, g, b);
        entry.hasColour = true;
        addEntry(table, id, std::move(entry), path, n + 1);
    }
    if (table.entries.empty()) detail::fail(path, "empty colour table");
    return table;
}

/// The first of the tables beside `labelMapPath` that is there. One that is a symlink leading out
/// of the label map's folder is refused before anything follows it, as a header's data file is
/// (whether it exists there or not tells nothing): readLimits().allowOutsideData permits it.
std::optional<fs::path> firstExisting(const fs::path& labelMapPath,
                                      const std::vector<fs::path>& candidates)
{
    for (const fs::path& candidate : candidates) {
        std::error_code error;
        if (fs::symlink_status(candidate, error).type() == fs::file_type::not_found) continue;
        const fs::path inside =
            detail::dataFileInside(labelMapPath, candidate.filename(), "label table", "label map");
        if (fs::is_regular_file(inside, error)) return inside;
    }
    return std::nullopt;
}

struct TableFiles {
    std::optional<fs::path> names;
    std::optional<fs::path> colours;
};

TableFiles tableFilesBeside(const fs::path& labelMapPath)
{
    // aal.nii.gz -> aal.nii.{txt,lut}, then aal.{txt,lut}; names also from 3D Slicer's colour
    // tables: aal.nii.ctbl, aal.ctbl, and aal_ColorTable.ctbl (the colour node Slicer makes
    // when it exports a segmentation to the label map "aal").
    fs::path withoutGz = labelMapPath;
    if (detail::toLower(withoutGz.extension().string()) == ".gz") withoutGz.replace_extension();
    std::vector<fs::path> stems{withoutGz};
    if (withoutGz.has_extension()) stems.push_back(fs::path(withoutGz).replace_extension());
    std::vector<fs::path> nameFiles, colourFiles;
    for (const fs::path& stem : stems) {
        nameFiles.push_back(fs::path(stem) += ".txt");
        colourFiles.push_back(fs::path(stem) += ".lut");
    }
    // BIDS: sub-01_dseg.nii.gz -> sub-01_dseg.tsv.
    nameFiles.push_back(fs::path(stems.back()) += ".tsv");
    for (const fs::path& stem : stems) nameFiles.push_back(fs::path(stem) += ".ctbl");
    nameFiles.push_back(fs::path(stems.back()) += "_ColorTable.ctbl");
    return {firstExisting(labelMapPath, nameFiles), firstExisting(labelMapPath, colourFiles)};
}

bool isMghPath(const fs::path& path)
{
    const std::string extension = detail::lowerExtension(path);
    return extension == ".mgz" || extension == ".mgh" || extension == ".mgh.gz";
}

} // namespace

std::optional<fs::path> freeSurferColourLut()
{
    const char* home = std::getenv("FREESURFER_HOME");
    if (!home || !*home) return std::nullopt;
    // The user's own FreeSurfer: not a file beside anything, taken where it is.
    const fs::path lut = fs::path(home) / "FreeSurferColorLUT.txt";
    std::error_code error;
    return fs::is_regular_file(lut, error) ? std::optional<fs::path>(lut) : std::nullopt;
}

std::vector<fs::path> labelTableFilesBeside(const fs::path& labelMapPath)
{
    if (isSlicerSegmentation(labelMapPath)) return {};
    const TableFiles files = tableFilesBeside(labelMapPath);
    std::vector<fs::path> result;
    if (files.names) result.push_back(*files.names);
    if (files.colours) result.push_back(*files.colours);
    return result;
}

LabelTable readLabelTable(const fs::path& path)
{
    const std::string extension = detail::toLower(path.extension().string());
    if (extension == ".lut") return readColours(path);
    detail::requireRegularFile(path);
    if (extension == ".tsv") return readBidsTable(path);
    return readNames(path);
}

std::optional<LabelTable> findLabelTableBeside(const fs::path& labelMapPath)
{
    // A segmentation names and colours its segments itself.
    if (isSlicerSegmentation(labelMapPath)) {
        SlicerSegmentation header;
        header.segments = readSlicerSegments(labelMapPath);
        return header.table();
    }
    const auto [namesPath, coloursPath] = tableFilesBeside(labelMapPath);
    if (!namesPath && !coloursPath) {
        // A FreeSurfer label map (aseg.mgz, aparc+aseg.mgz, ...): FreeSurfer's own colour table.
        if (const auto lut = freeSurferColourLut(); lut && isMghPath(labelMapPath))
            return readNames(*lut);
        return std::nullopt;
    }
    if (!namesPath) return readColours(*coloursPath);
    LabelTable table = readLabelTable(*namesPath);
    if (coloursPath) {
        const LabelTable colours = readColours(*coloursPath);
        for (auto& [id, entry] : table.entries) {
            const auto found = colours.entries.find(id);
            if (found == colours.entries.end() || entry.hasColour) continue;
            entry.colour = found->second.colour;
            entry.hasColour = true;
        }
    }
    return table;
}

void writeColourTable(const LabelTable& table, const fs::path& path)
{
    writeAtomically(path, [&](const fs::path& temporary) {
        std::ofstream out(temporary);
        out << "# Color table file " << path.filename().string() << "\n# " << table.entries.size()
            << " values\n";
        for (const auto& [id, entry] : table.entries) {
            std::string name = entry.name.empty() ? "label_" + std::to_string(id) : entry.name;
            // One token that readNames reads back: no blank, no quote (which would make the line
            // ITK-SNAP's), no control character.
            for (char& c : name) {
                const auto u = static_cast<unsigned char>(c);
                if (std::isspace(u) || u < 0x20 || u == 0x7f || c == '"') c = '_';
            }
            const glm::u8vec3 colour = entry.hasColour
                                           ? entry.colour
                                           : glm::u8vec3(glm::round(paletteColour(id) * 255.0f));
            out << id << ' ' << name << ' ' << int(colour.r) << ' ' << int(colour.g) << ' '
                << int(colour.b) << " 255\n";
        }
        out.close();
        if (!out) throw Error(path.string() + ": cannot write");
    });
}

} // namespace volclip::io
