// PLY and OFF without OpenMesh. OpenMesh 9.0's readers of these two formats believe a file's
// counts: they reserve memory for what a header claims, read faces past the end of the file, and
// never leave the PLY header loop on a malformed line or touch an element that was never
// declared (tests/fuzz found all of it within seconds). These readers keep what volclip uses
// (positions and triangles), check each count against the bytes there are before allocating,
// and refuse what they cannot read with an Error naming the file.

#include "MeshReaders.h"

#include "ReaderSupport.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace fs = std::filesystem;

namespace volclip::io::detail {

namespace {

/// Headers longer than this are not PLY headers (real ones are a few hundred bytes).
constexpr std::size_t kMaxPlyHeaderBytes = std::size_t(1) << 20;

std::vector<std::uint8_t> readWholeFile(const fs::path& path)
{
    FileInput input(path, 0, Compression::None);
    std::vector<std::uint8_t> bytes(std::size_t(input.maxRemaining()));
    input.readExactly(bytes.data(), bytes.size(), "mesh data");
    return bytes;
}

/// Whether a coordinate survives the conversion to float (beyond its range the conversion is
/// undefined behaviour).
bool fitsFloat(double value)
{
    return std::isfinite(value) && std::abs(value) <= double(std::numeric_limits<float>::max());
}

std::vector<std::string_view> splitWords(std::string_view text)
{
    std::vector<std::string_view> words;
    const auto isSpace = [](char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; };
    std::size_t i = 0;
    while (i < text.size()) {
        while (i < text.size() && isSpace(text[i])) ++i;
        const std::size_t start = i;
        while (i < text.size() && !isSpace(text[i])) ++i;
        if (i > start) words.push_back(text.substr(start, i - start));
    }
    return words;
}

/// Polygons become triangles as OpenMesh's triangle mesh stores them, a fan around the first
/// corner; a polygon with fewer than three corners or a corner twice is dropped, as OpenMesh
/// drops it. A corner that is not one of the vertices is an error.
class TriangleCollector {
public:
    TriangleCollector(const fs::path& path, Mesh& mesh) : path_(path), mesh_(mesh) {}

    void addPolygon(const std::vector<std::uint64_t>& corners, std::uint64_t faceNumber)
    {
        for (std::uint64_t corner : corners) {
            if (corner >= mesh_.positions.size()) {
                fail(path_, "face " + std::to_string(faceNumber) + ": vertex " +
                                std::to_string(corner) + " is not one of the " +
                                std::to_string(mesh_.positions.size()) + " vertices");
            }
        }
        if (corners.size() < 3) return;
        std::vector<std::uint64_t> sorted = corners;
        std::sort(sorted.begin(), sorted.end());
        if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return;
        for (std::size_t i = 1; i + 1 < corners.size(); ++i)
            mesh_.triangles.emplace_back(unsigned(corners[0]), unsigned(corners[i]),
                                         unsigned(corners[i + 1]));
    }

private:
    const fs::path& path_;
    Mesh& mesh_;
};

// ---- PLY

enum class PlyType { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<PlyType> plyType(std::string_view name)
{
    if (name == "char" || name == "int8") return PlyType::Int8;
    if (name == "uchar" || name == "uint8") return PlyType::UInt8;
    if (name == "short" || name == "int16") return PlyType::Int16;
    if (name == "ushort" || name == "uint16") return PlyType::UInt16;
    if (name == "int" || name == "int32") return PlyType::Int32;
    if (name == "uint" || name == "uint32") return PlyType::UInt32;
    if (name == "float" || name == "float32") return PlyType::Float32;
    if (name == "double" || name == "float64") return PlyType::Float64;
    return std::nullopt;
}

std::size_t plySize(PlyType type)
{
    switch (type) {
    case PlyType::Int8:
    case PlyType::UInt8: return 1;
    case PlyType::Int16:
    case PlyType::UInt16: return 2;
    case PlyType::Int32:
    case PlyType::UInt32:
    case PlyType::Float32: return 4;
    case PlyType::Float64: return 8;
    }
    return 1;
}

bool isIntegral(PlyType type)
{
    return type != PlyType::Float32 && type != PlyType::Float64;
}

struct PlyProperty {
    std::string name;
    PlyType type = PlyType::Float32;
    /// A list: a count of `countType`, then that many values of `type`.
    bool isList = false;
    PlyType countType = PlyType::UInt8;
};

struct PlyElement {
    std::string name;
    std::uint64_t count = 0;
    std::vector<PlyProperty> properties;
};

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    std::size_t dataOffset = 0;
};

PlyType headerType(const fs::path& path, std::size_t line, std::string_view name)
{
    const auto type = plyType(name);
    if (!type)
        fail(path,
             "header line " + std::to_string(line) + ": unknown type '" + std::string(name) + "'");
    return *type;
}

PlyHeader readPlyHeader(const fs::path& path, const std::vector<std::uint8_t>& bytes)
{
    PlyHeader header;
    bool haveFormat = false;
    std::size_t offset = 0;
    for (std::size_t lineNumber = 1;; ++lineNumber) {
        const auto begin = bytes.begin() + std::ptrdiff_t(offset);
        const auto newline = std::find(begin, bytes.end(), std::uint8_t('\n'));
        if (newline == bytes.end() || offset > kMaxPlyHeaderBytes)
            fail(path, "not a PLY file (no end_header line)");
        std::string_view line(reinterpret_cast<const char*>(bytes.data()) + offset,
                              std::size_t(newline - begin));
        offset += line.size() + 1;
        const std::vector<std::string_view> words = splitWords(line);
        const std::string where = "header line " + std::to_string(lineNumber) + ": ";
        if (lineNumber == 1) {
            if (words.size() != 1 || words[0] != "ply") fail(path, "not a PLY file (no 'ply')");
            continue;
        }
        if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
        if (words[0] == "end_header") break;
        if (words[0] == "format") {
            if (words.size() != 3) fail(path, where + "expected 'format ENCODING VERSION'");
            if (words[1] == "ascii") {
                header.encoding = PlyEncoding::Ascii;
            } else if (words[1] == "binary_little_endian") {
                header.encoding = PlyEncoding::BinaryLittleEndian;
            } else if (words[1] == "binary_big_endian") {
                header.encoding = PlyEncoding::BinaryBigEndian;
            } else {
                fail(path, where + "unknown encoding '" + std::string(words[1]) + "'");
            }
            haveFormat = true;
        } else if (words[0] == "element") {
            PlyElement element;
            const auto parsed =
                words.size() == 3
                    ? std::from_chars(words[2].data(), words[2].data() + words[2].size(),
                                      element.count)
                    : std::from_chars_result{};
            if (words.size() != 3 || parsed.ec != std::errc() ||
                parsed.ptr != words[2].data() + words[2].size())
                fail(path, where + "expected 'element NAME COUNT'");
            element.name = std::string(words[1]);
            header.elements.push_back(std::move(element));
        } else if (words[0] == "property") {
            if (header.elements.empty()) fail(path, where + "a property before any element");
            PlyProperty property;
            if (words.size() == 5 && words[1] == "list") {
                property.isList = true;
                property.countType = headerType(path, lineNumber, words[2]);
                property.type = headerType(path, lineNumber, words[3]);
                property.name = std::string(words[4]);
                if (!isIntegral(property.countType))
                    fail(path, where + "a list count must be of an integer type");
            } else if (words.size() == 3) {
                property.type = headerType(path, lineNumber, words[1]);
                property.name = std::string(words[2]);
            } else {
                fail(path, where + "expected 'property TYPE NAME' or 'property list COUNT_TYPE "
                                   "TYPE NAME'");
            }
            header.elements.back().properties.push_back(std::move(property));
        } else {
            fail(path, where + "unexpected '" + std::string(words[0]) + "'");
        }
    }
    if (!haveFormat) fail(path, "PLY header without a format line");
    header.dataOffset = offset;
    return header;
}

/// The values of a PLY file's data, one at a time: text words or binary scalars.
class PlyValues {
public:
    PlyValues(const fs::path& path, const std::vector<std::uint8_t>& bytes, std::size_t offset,
              PlyEncoding encoding)
        : path_(path), bytes_(bytes), offset_(offset), encoding_(encoding)
    {
    }

    /// Bytes not read yet; each value takes at least one.
    std::size_t bytesLeft() const { return bytes_.size() - offset_; }
    bool isBinary() const { return encoding_ != PlyEncoding::Ascii; }
    /// Names the element being read in messages.
    void setElement(const std::string& name) { element_ = name; }

    double next(PlyType type) { return isBinary() ? nextBinary(type) : nextText(type); }

    /// A list count or vertex index: a whole number from 0 up.
    std::uint64_t nextIndex(PlyType type)
    {
        const double value = next(type);
        if (value < 0.0) fail(path_, "negative count or index in element '" + element_ + "'");
        return std::uint64_t(value);
    }

private:
    [[noreturn]] void truncated() const
    {
        fail(path_, "truncated: the data ends inside element '" + element_ + "'");
    }

    double nextBinary(PlyType type)
    {
        const std::size_t size = plySize(type);
        if (bytesLeft() < size) truncated();
        std::uint8_t raw[8];
        std::copy_n(bytes_.begin() + std::ptrdiff_t(offset_), size, raw);
        offset_ += size;
        const bool bigEndian = encoding_ == PlyEncoding::BinaryBigEndian;
        if (bigEndian != (std::endian::native == std::endian::big)) std::reverse(raw, raw + size);
        switch (type) {
        case PlyType::Int8: return loadScalar<std::int8_t>(raw);
        case PlyType::UInt8: return loadScalar<std::uint8_t>(raw);
        case PlyType::Int16: return loadScalar<std::int16_t>(raw);
        case PlyType::UInt16: return loadScalar<std::uint16_t>(raw);
        case PlyType::Int32: return loadScalar<std::int32_t>(raw);
        case PlyType::UInt32: return loadScalar<std::uint32_t>(raw);
        case PlyType::Float32: return loadScalar<float>(raw);
        case PlyType::Float64: return loadScalar<double>(raw);
        }
        return 0.0;
    }

    double nextText(PlyType type)
    {
        const auto isSpace = [](std::uint8_t c) { return std::isspace(c) != 0; };
        while (offset_ < bytes_.size() && isSpace(bytes_[offset_])) ++offset_;
        const std::size_t start = offset_;
        while (offset_ < bytes_.size() && !isSpace(bytes_[offset_])) ++offset_;
        if (offset_ == start) truncated();
        const char* first = reinterpret_cast<const char*>(bytes_.data()) + start;
        const char* last = reinterpret_cast<const char*>(bytes_.data()) + offset_;
        double value = 0.0;
        bool ok = false;
        if (isIntegral(type)) {
            std::int64_t integer = 0;
            const auto result = std::from_chars(first, last, integer);
            ok = result.ec == std::errc() && result.ptr == last;
            value = double(integer);
            const std::size_t bits = 8 * plySize(type);
            const bool isSigned =
                type == PlyType::Int8 || type == PlyType::Int16 || type == PlyType::Int32;
            const std::int64_t lo = isSigned ? -(std::int64_t(1) << (bits - 1)) : 0;
            const std::int64_t hi = (std::int64_t(1) << (isSigned ? bits - 1 : bits)) - 1;
            ok = ok && integer >= lo && integer <= hi;
        } else {
            const auto result = std::from_chars(first, last, value);
            ok = result.ec == std::errc() && result.ptr == last;
        }
        if (!ok) {
            fail(path_,
                 "invalid value '" + std::string(first, last) + "' in element '" + element_ + "'");
        }
        return value;
    }

    const fs::path& path_;
    const std::vector<std::uint8_t>& bytes_;
    std::size_t offset_;
    PlyEncoding encoding_;
    std::string element_;
};

std::optional<std::size_t> propertyIndex(const PlyElement& element, std::string_view name)
{
    for (std::size_t i = 0; i < element.properties.size(); ++i)
        if (element.properties[i].name == name) return i;
    return std::nullopt;
}

} // namespace

Mesh readPly(const fs::path& path)
{
    const std::vector<std::uint8_t> bytes = readWholeFile(path);
    const PlyHeader header = readPlyHeader(path, bytes);
    PlyValues values(path, bytes, header.dataOffset, header.encoding);
    Mesh mesh;
    TriangleCollector triangles(path, mesh);
    bool haveVertices = false;
    bool haveFaces = false;
    std::vector<std::uint64_t> corners;
    for (const PlyElement& element : header.elements) {
        // What follows the faces is not kept: it need not even be readable.
        if (haveVertices && haveFaces) break;
        values.setElement(element.name);
        if (element.properties.empty()) continue; // nothing to read, however many it claims
        // Each property takes at least one byte (binary: its size; a list at least its count).
        std::size_t recordBytes = 0;
        for (const PlyProperty& property : element.properties)
            recordBytes += values.isBinary()
                               ? plySize(property.isList ? property.countType : property.type)
                               : 1;
        if (element.count > values.bytesLeft() / recordBytes) {
            fail(path, "element '" + element.name + "' claims " + std::to_string(element.count) +
                           " entries, more than the " + std::to_string(values.bytesLeft()) +
                           " bytes of data can hold");
        }

        const bool isVertex = element.name == "vertex";
        const bool isFace = element.name == "face";
        std::optional<std::size_t> axes[3];
        std::optional<std::size_t> cornerList;
        if (isVertex) {
            if (haveVertices) fail(path, "a second 'vertex' element");
            for (int axis = 0; axis < 3; ++axis) {
                axes[axis] = propertyIndex(element, std::string(1, char('x' + axis)));
                if (!axes[axis] || element.properties[*axes[axis]].isList)
                    fail(path, "the 'vertex' element has no x, y and z");
            }
            mesh.positions.reserve(std::size_t(element.count));
        } else if (isFace) {
            if (!haveVertices) fail(path, "the 'face' element comes before the 'vertex' element");
            if (haveFaces) fail(path, "a second 'face' element");
            cornerList = propertyIndex(element, "vertex_indices");
            if (!cornerList) cornerList = propertyIndex(element, "vertex_index");
            if (!cornerList || !element.properties[*cornerList].isList ||
                !isIntegral(element.properties[*cornerList].type))
                fail(path, "the 'face' element has no vertex_indices list of integers");
        }

        for (std::uint64_t entry = 0; entry < element.count; ++entry) {
            glm::dvec3 position{0.0};
            for (std::size_t p = 0; p < element.properties.size(); ++p) {
                const PlyProperty& property = element.properties[p];
                if (!property.isList) {
                    const double value = values.next(property.type);
                    for (int axis = 0; axis < 3; ++axis)
                        if (axes[axis] == p) position[axis] = value;
                    continue;
                }
                const std::uint64_t count = values.nextIndex(property.countType);
                if (count > values.bytesLeft())
                    fail(path, "a list in element '" + element.name + "' claims " +
                                   std::to_string(count) + " values, more than there are bytes");
                if (cornerList == p) {
                    corners.clear();
                    for (std::uint64_t i = 0; i < count; ++i)
                        corners.push_back(values.nextIndex(property.type));
                } else {
                    for (std::uint64_t i = 0; i < count; ++i) values.next(property.type);
                }
            }
            if (isVertex) {
                if (!fitsFloat(position.x) || !fitsFloat(position.y) || !fitsFloat(position.z))
                    fail(path, "vertex " + std::to_string(entry) + " is not at a finite position");
                mesh.positions.emplace_back(glm::vec3(position));
            } else if (isFace) {
                triangles.addPolygon(corners, entry);
            }
        }
        haveVertices = haveVertices || isVertex;
        haveFaces = haveFaces || isFace;
    }
    return mesh;
}

Mesh readOff(const fs::path& path)
{
    const std::vector<std::uint8_t> bytes = readWholeFile(path);
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (text.find('\0') != std::string_view::npos)
        fail(path, "not an OFF file (binary data; binary OFF is not supported)");
    std::size_t offset = 0;
    std::size_t lineNumber = 0;
    // The next line with words on it, without its comment; empty at the end of the file.
    const auto nextLine = [&]() -> std::string_view {
        while (offset < text.size()) {
            const std::size_t end = std::min(text.find('\n', offset), text.size());
            std::string_view line = text.substr(offset, end - offset);
            offset = end + 1;
            ++lineNumber;
            line = line.substr(0, line.find('#'));
            if (!splitWords(line).empty()) return line;
        }
        return {};
    };
    const auto numbers = [&](std::string_view line, const std::string& what) {
        return parseNumbers(path, "line " + std::to_string(lineNumber) + " (" + what + ")", line);
    };

    const std::string_view headerLine = nextLine();
    const std::vector<std::string_view> words = splitWords(headerLine);
    // [ST][C][N][4][n]OFF [BINARY]: texture coordinates, colours and normals follow a vertex's
    // position on its line and are ignored; 4D and binary files are refused.
    const std::string_view keyword = words.empty() ? std::string_view() : words[0];
    if (keyword.size() < 3 || keyword.substr(keyword.size() - 3) != "OFF")
        fail(path, "not an OFF file (no OFF keyword)");
    const std::string_view prefix = keyword.substr(0, keyword.size() - 3);
    if (prefix.find_first_of("4n") != std::string_view::npos)
        fail(path, "only 3D OFF files are supported ('" + std::string(keyword) + "')");
    if (prefix.find_first_not_of("STCN") != std::string_view::npos)
        fail(path, "not an OFF file ('" + std::string(keyword) + "')");
    if (words.size() > 1 && words[1] == "BINARY") fail(path, "binary OFF is not supported");
    // The counts may share the keyword's line.
    const std::vector<double> counts =
        words.size() > 1
            ? numbers(headerLine.substr(std::size_t(words[1].data() - headerLine.data())), "counts")
            : numbers(nextLine(), "counts");
    if (counts.size() < 2 || counts.size() > 3)
        fail(path, "expected the counts 'VERTICES FACES EDGES' after the OFF keyword");
    for (double count : counts)
        if (!(count >= 0.0 && count == std::floor(count)))
            fail(path, "the counts must be whole numbers from 0 up");
    // Each vertex and face takes a line of at least two bytes.
    const std::size_t linesLeft = (text.size() - std::min(offset, text.size())) / 2 + 1;
    if (counts[0] > double(linesLeft) || counts[1] > double(linesLeft)) {
        fail(path, "the counts claim " + numberText(counts[0]) + " vertices and " +
                       numberText(counts[1]) + " faces, more than the file can hold");
    }
    const auto vertexCount = std::size_t(counts[0]);
    const auto faceCount = std::size_t(counts[1]);

    Mesh mesh;
    mesh.positions.reserve(vertexCount);
    for (std::size_t v = 0; v < vertexCount; ++v) {
        const std::string_view line = nextLine();
        if (line.empty())
            fail(path, "truncated: " + std::to_string(v) + " of " + std::to_string(vertexCount) +
                           " vertices");
        const std::vector<double> values = numbers(line, "vertex " + std::to_string(v));
        if (values.size() < 3 || !fitsFloat(values[0]) || !fitsFloat(values[1]) ||
            !fitsFloat(values[2]))
            fail(path, "line " + std::to_string(lineNumber) + ": vertex " + std::to_string(v) +
                           " needs a finite x, y and z");
        mesh.positions.emplace_back(float(values[0]), float(values[1]), float(values[2]));
    }
    TriangleCollector triangles(path, mesh);
    std::vector<std::uint64_t> corners;
    for (std::size_t f = 0; f < faceCount; ++f) {
        const std::string_view line = nextLine();
        if (line.empty())
            fail(path,
                 "truncated: " + std::to_string(f) + " of " + std::to_string(faceCount) + " faces");
        const std::vector<double> values = numbers(line, "face " + std::to_string(f));
        const double size = values[0];
        if (!(size >= 0.0 && size == std::floor(size)) || double(values.size() - 1) < size)
            fail(path, "line " + std::to_string(lineNumber) + ": face " + std::to_string(f) +
                           " lists fewer corners than its count");
        corners.clear();
        for (std::size_t i = 1; i <= std::size_t(size); ++i) {
            if (!(values[i] >= 0.0 && values[i] == std::floor(values[i])))
                fail(path, "line " + std::to_string(lineNumber) + ": face " + std::to_string(f) +
                               ": a corner is not a vertex number");
            corners.push_back(std::uint64_t(std::min(values[i], 1e18)));
        }
        triangles.addPolygon(corners, f);
    }
    return mesh;
}

Mesh readObj(const fs::path& path)
{
    const std::vector<std::uint8_t> bytes = readWholeFile(path);
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (text.find('\0') != std::string_view::npos) fail(path, "not an OBJ file (binary data)");
    Mesh mesh;
    TriangleCollector triangles(path, mesh);
    std::vector<std::uint64_t> corners;
    std::uint64_t faceNumber = 0;
    std::size_t lineNumber = 0;
    for (std::size_t offset = 0; offset < text.size();) {
        const std::size_t end = std::min(text.find('\n', offset), text.size());
        std::string_view line = text.substr(offset, end - offset);
        offset = end + 1;
        ++lineNumber;
        line = line.substr(0, line.find('#'));
        const std::vector<std::string_view> words = splitWords(line);
        const std::string where = "line " + std::to_string(lineNumber);
        // Texture coordinates, normals, groups, materials and the rest are not kept.
        if (words.empty() || (words[0] != "v" && words[0] != "f")) continue;
        if (words[0] == "v") {
            const std::vector<double> values = parseNumbers(
                path, where, line.substr(std::size_t(words[0].data() + 1 - line.data())));
            if (values.size() < 3 || !fitsFloat(values[0]) || !fitsFloat(values[1]) ||
                !fitsFloat(values[2]))
                fail(path, where + ": a vertex needs a finite x, y and z");
            mesh.positions.emplace_back(float(values[0]), float(values[1]), float(values[2]));
            continue;
        }
        // Corners are v, v/vt, v//vn or v/vt/vn; v counts from 1, or back from the last vertex
        // when negative.
        corners.clear();
        for (std::size_t i = 1; i < words.size(); ++i) {
            const std::string_view vertex = words[i].substr(0, words[i].find('/'));
            std::int64_t index = 0;
            const auto parsed =
                std::from_chars(vertex.data(), vertex.data() + vertex.size(), index);
            if (parsed.ec != std::errc() || parsed.ptr != vertex.data() + vertex.size() ||
                index == 0)
                fail(path, where + ": '" + std::string(words[i]) + "' is not a face corner");
            const auto count = std::int64_t(mesh.positions.size());
            const std::int64_t zeroBased = index > 0 ? index - 1 : count + index;
            // Out of range either way: addPolygon names it.
            corners.push_back(zeroBased < 0 ? std::numeric_limits<std::uint64_t>::max()
                                            : std::uint64_t(zeroBased));
        }
        triangles.addPolygon(corners, faceNumber++);
    }
    return mesh;
}

} // namespace volclip::io::detail
