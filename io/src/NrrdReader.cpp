// NRRD (teem's format): attached .nrrd and detached .nhdr headers, raw and gzip encodings.

#include "ReaderSupport.h"

#include <glm/glm.hpp>

#include <cmath>
#include <map>
#include <optional>
#include <sstream>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

std::optional<ScalarType> nrrdScalarType(const std::string& name)
{
    static const std::map<std::string, ScalarType> kTypes = {
        {"signed char", ScalarType::Int8},
        {"int8", ScalarType::Int8},
        {"int8_t", ScalarType::Int8},
        {"uchar", ScalarType::UInt8},
        {"unsigned char", ScalarType::UInt8},
        {"uint8", ScalarType::UInt8},
        {"uint8_t", ScalarType::UInt8},
        {"short", ScalarType::Int16},
        {"short int", ScalarType::Int16},
        {"signed short", ScalarType::Int16},
        {"signed short int", ScalarType::Int16},
        {"int16", ScalarType::Int16},
        {"int16_t", ScalarType::Int16},
        {"ushort", ScalarType::UInt16},
        {"unsigned short", ScalarType::UInt16},
        {"unsigned short int", ScalarType::UInt16},
        {"uint16", ScalarType::UInt16},
        {"uint16_t", ScalarType::UInt16},
        {"int", ScalarType::Int32},
        {"signed int", ScalarType::Int32},
        {"int32", ScalarType::Int32},
        {"int32_t", ScalarType::Int32},
        {"uint", ScalarType::UInt32},
        {"unsigned int", ScalarType::UInt32},
        {"uint32", ScalarType::UInt32},
        {"uint32_t", ScalarType::UInt32},
        {"float", ScalarType::Float32},
        {"double", ScalarType::Float64},
    };
    const auto found = kTypes.find(name);
    if (found == kTypes.end()) return std::nullopt;
    return found->second;
}

/// Vectors written as "(x,y,z)" or the word "none", separated by spaces.
std::vector<std::optional<glm::dvec3>> parseVectors(const fs::path& path, const std::string& field,
                                                    const std::string& text)
{
    std::vector<std::optional<glm::dvec3>> vectors;
    std::size_t i = 0;
    while (i < text.size()) {
        if (std::isspace(static_cast<unsigned char>(text[i]))) {
            ++i;
        } else if (toLower(text.substr(i, 4)) == "none") {
            vectors.emplace_back(std::nullopt);
            i += 4;
        } else if (text[i] == '(') {
            const std::size_t close = text.find(')', i);
            if (close == std::string::npos) fail(path, "missing ')' in " + field);
            std::string inside = text.substr(i + 1, close - i - 1);
            for (char& c : inside)
                if (c == ',') c = ' ';
            const std::vector<double> numbers = parseNumbers(path, field, inside);
            if (numbers.size() != 3) {
                fail(path, field + ": expected 3 components per vector, got " +
                               std::to_string(numbers.size()) + " (only 3D space is supported)");
            }
            for (double n : numbers)
                if (!std::isfinite(n)) fail(path, field + ": component is not a finite number");
            vectors.emplace_back(glm::dvec3(numbers[0], numbers[1], numbers[2]));
            i = close + 1;
        } else {
            fail(path, "cannot parse " + field + " '" + text + "'");
        }
    }
    return vectors;
}

/// Rows to negate to turn a NRRD space into RAS.
glm::dvec3 rasFlip(const fs::path& path, const std::string& space)
{
    const std::string s = toLower(space);
    if (s == "right-anterior-superior" || s == "ras" || s == "scanner-xyz" ||
        s == "3d-right-handed")
        return {1.0, 1.0, 1.0};
    if (s == "left-anterior-superior" || s == "las") return {-1.0, 1.0, 1.0};
    if (s == "left-posterior-superior" || s == "lps") return {-1.0, -1.0, 1.0};
    fail(path, "unsupported space '" + space +
                   "' (supported: right-anterior-superior, left-anterior-superior, "
                   "left-posterior-superior)");
}

std::uint64_t offsetAfterLines(const fs::path& path, std::uint64_t start, std::int64_t lines)
{
    FileInput input(path, start, Compression::None);
    std::uint64_t offset = start;
    std::int64_t seen = 0;
    char c = 0;
    while (seen < lines) {
        if (input.read(&c, 1) == 0)
            fail(path, "truncated: fewer than " + std::to_string(lines) + " lines to skip");
        ++offset;
        if (c == '\n') ++seen;
    }
    return offset;
}

} // namespace

NrrdContents readNrrdContents(const fs::path& path, const NrrdReadOptions& options)
{
    const TextHeader header = readTextHeader(path, true);
    if (header.lines.empty() || header.lines.front().rfind("NRRD000", 0) != 0)
        fail(path, "not a NRRD file (missing NRRD000x magic)");

    NrrdContents contents;
    std::map<std::string, std::string> fields;
    for (std::size_t n = 1; n < header.lines.size(); ++n) {
        const std::string& line = header.lines[n];
        if (line.empty() || line.front() == '#') continue;
        const std::size_t assign = line.find(":=");
        if (assign != std::string::npos) {
            // Key/value pairs carry no geometry; 3D Slicer keeps its segments in them.
            contents.keyValues[line.substr(0, assign)] = line.substr(assign + 2);
            continue;
        }
        const std::size_t colon = line.find(": ");
        if (colon == std::string::npos)
            fail(path, "line " + std::to_string(n + 1) + ": expected 'field: value'");
        fields[toLower(trim(line.substr(0, colon)))] = trim(line.substr(colon + 2));
    }
    const auto field = [&](std::initializer_list<const char*> names) -> std::optional<std::string> {
        for (const char* name : names) {
            const auto found = fields.find(name);
            if (found != fields.end()) return found->second;
        }
        return std::nullopt;
    };
    const auto required = [&](const char* name) {
        const auto value = field({name});
        if (!value) fail(path, std::string("missing required field '") + name + "'");
        return *value;
    };

    const std::string typeName = toLower(required("type"));
    const auto type = nrrdScalarType(typeName);
    if (!type) {
        fail(path, "unsupported type '" + typeName +
                       "' (supported: uchar, char, short, ushort, int, uint, float, double)");
    }
    const std::int64_t dimension = parseInteger(path, "dimension", required("dimension"));
    const std::vector<double> sizes = parseNumbers(path, "sizes", required("sizes"));
    if (dimension < 1 || std::int64_t(sizes.size()) != dimension)
        fail(path, "sizes has " + std::to_string(sizes.size()) + " values for dimension " +
                       std::to_string(dimension));

    std::vector<std::optional<glm::dvec3>> directions;
    if (const auto text = field({"space directions"}))
        directions = parseVectors(path, "space directions", *text);
    if (!directions.empty() && std::int64_t(directions.size()) != dimension)
        fail(path, "space directions has " + std::to_string(directions.size()) +
                       " entries for dimension " + std::to_string(dimension));

    if (const auto text = field({"kinds"})) {
        std::istringstream words(toLower(*text));
        for (std::string kind; words >> kind;) contents.kinds.push_back(kind);
    }

    // Find the three spatial axes; a single non-spatial axis of size 1 (a list of one value) may
    // stand anywhere, as it does not change the data layout. A leading list of more values (the
    // layers of a 3D Slicer segmentation) is read only when the caller asks for it.
    std::vector<int> spatial;
    for (int axis = 0; axis < int(dimension); ++axis) {
        const bool leadingList = options.allowLeadingList && axis == 0 && dimension == 4;
        const bool isList = directions.empty() ? (dimension == 4 &&
                                                  (sizes[std::size_t(axis)] == 1 || leadingList) &&
                                                  spatial.size() == std::size_t(axis))
                                               : !directions[std::size_t(axis)].has_value();
        if (!isList) {
            spatial.push_back(axis);
        } else if (leadingList) {
            const double size = sizes[0];
            if (size != std::floor(size) || size < 1 || size > 65535)
                fail(path, "invalid size " + numberText(size) + " of the list axis");
            contents.listSize = std::int64_t(size);
        } else if (sizes[std::size_t(axis)] != 1) {
            fail(path, "only 3D scalar images are supported (axis " + std::to_string(axis) +
                           " is a list of more than one value)");
        }
    }
    if (spatial.size() != 3) {
        fail(path, "only 3D images are supported (dimension " + std::to_string(dimension) + ", " +
                       std::to_string(spatial.size()) + " spatial axes)");
    }
    std::array<std::int64_t, 3> dims{};
    for (int i = 0; i < 3; ++i) {
        const double size = sizes[std::size_t(spatial[std::size_t(i)])];
        if (size != std::floor(size) || size < -1e18 || size > 1e18)
            fail(path, "invalid size in sizes");
        dims[std::size_t(i)] = std::int64_t(size);
    }
    const std::uint64_t voxels = checkedVoxelCount(path, dims);
    if (voxels * std::uint64_t(contents.listSize) > kMaxVoxels)
        fail(path, "too large: " + std::to_string(voxels) + " voxels x " +
                       std::to_string(contents.listSize) + " layers");

    RawImage& raw = contents.image;
    raw.format = ImageFormat::Nrrd;
    raw.type = *type;
    raw.grid.dims = glm::ivec3(int(dims[0]), int(dims[1]), int(dims[2]));

    glm::dmat4 m(1.0);
    if (!directions.empty()) {
        for (int i = 0; i < 3; ++i)
            m[i] = glm::dvec4(*directions[std::size_t(spatial[std::size_t(i)])], 0.0);
        if (const auto origin = field({"space origin"})) {
            const auto vectors = parseVectors(path, "space origin", *origin);
            if (vectors.size() != 1 || !vectors[0]) fail(path, "invalid space origin");
            m[3] = glm::dvec4(*vectors[0], 1.0);
        }
        glm::dvec3 flip{1.0};
        if (const auto space = field({"space"})) {
            flip = rasFlip(path, *space);
        } else if (const auto spaceDimension = field({"space dimension"})) {
            if (parseInteger(path, "space dimension", *spaceDimension) != 3)
                fail(path, "only a 3D space is supported");
        } else {
            fail(path, "space directions given without 'space' or 'space dimension'");
        }
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) m[c][r] *= flip[r];
        if (std::abs(glm::determinant(glm::dmat3(m))) < 1e-12)
            fail(path, "degenerate space directions");
        raw.geometrySource = "space directions";
    } else {
        std::vector<double> spacings;
        if (const auto text = field({"spacings"})) spacings = parseNumbers(path, "spacings", *text);
        if (!spacings.empty() && std::int64_t(spacings.size()) != dimension)
            fail(path, "spacings has " + std::to_string(spacings.size()) +
                           " values for dimension " + std::to_string(dimension));
        for (int i = 0; i < 3; ++i) {
            double spacing =
                spacings.empty() ? 1.0 : spacings[std::size_t(spatial[std::size_t(i)])];
            if (!std::isfinite(spacing) || spacing == 0.0) spacing = 1.0;
            m[i][i] = spacing;
        }
        raw.geometrySource = spacings.empty() ? "default" : "spacings";
    }
    raw.grid.worldFromVoxel = m;

    const std::string encoding = toLower(field({"encoding"}).value_or("raw"));
    Compression compression = Compression::None;
    if (encoding == "gzip" || encoding == "gz") {
        compression = Compression::Deflate;
    } else if (encoding != "raw") {
        fail(path, "unsupported encoding '" + encoding + "' (supported: raw, gzip)");
    }
    const std::size_t elementSize = scalarTypeSize(raw.type);
    bool bigEndian = false;
    if (const auto endian = field({"endian"})) {
        const std::string e = toLower(*endian);
        if (e != "little" && e != "big") fail(path, "invalid endian '" + *endian + "'");
        bigEndian = e == "big";
    }

    fs::path dataPath = path;
    std::uint64_t offset = header.dataOffset;
    if (const auto dataFile = field({"data file", "datafile"})) {
        if (dataFile->find(' ') != std::string::npos || toLower(*dataFile) == "list" ||
            dataFile->find('%') != std::string::npos)
            fail(path, "multi-file data ('data file: " + *dataFile + "') is not supported");
        dataPath = dataFileInside(path, *dataFile, "data file");
        offset = 0;
        requireRegularFile(dataPath);
    } else if (!header.endedByBlankLine) {
        fail(path, "no data: the header ends without a blank line and names no data file");
    }
    if (const auto lineSkip = field({"line skip", "lineskip"})) {
        const std::int64_t lines = parseInteger(path, "line skip", *lineSkip);
        if (lines < 0) fail(path, "invalid line skip");
        offset = offsetAfterLines(dataPath, offset, lines);
    }
    if (!options.readVoxels) return contents;
    const std::uint64_t dataBytes = voxels * std::uint64_t(contents.listSize) * elementSize;
    std::int64_t byteSkip = 0;
    if (const auto text = field({"byte skip", "byteskip"})) {
        byteSkip = parseInteger(path, "byte skip", *text);
        if (byteSkip < -1) fail(path, "invalid byte skip");
    }
    if (byteSkip == -1) {
        if (compression != Compression::None) fail(path, "byte skip -1 needs raw encoding");
        std::error_code error;
        const std::uint64_t fileSize = fs::file_size(dataPath, error);
        if (error || fileSize < dataBytes) {
            fail(dataPath, "truncated: expected " + std::to_string(dataBytes) +
                               " bytes of voxel data, got " + std::to_string(error ? 0 : fileSize));
        }
        offset = fileSize - dataBytes;
    } else if (compression == Compression::None) {
        offset += std::uint64_t(byteSkip);
    }
    FileInput input(dataPath, offset, compression);
    if (compression == Compression::Deflate && byteSkip > 0)
        input.skip(std::uint64_t(byteSkip), "byte skip");
    raw.bytes = readVoxelBytes(input, dataBytes, dataPath);
    if (bigEndian != (std::endian::native == std::endian::big)) swapBytes(raw.bytes, elementSize);
    return contents;
}

RawImage readNrrd(const fs::path& path)
{
    return readNrrdContents(path, {}).image;
}

} // namespace volclip::io::detail
