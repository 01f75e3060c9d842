// 3D Slicer segmentations: a NRRD file whose key/value pairs describe the segments
// (Segment<i>_ID, _Name, _Color, _LabelValue, _Layer, _Extent, _Tags) and the segmentation
// (Segmentation_*), in a 3D layout (one layer) or a 4D one (a leading `list` axis of layers).

#include "volclip/io/SlicerSegmentation.h"

#include "ReaderSupport.h"

#include "volclip/core/Error.h"
#include "volclip/io/ImageWriter.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <sstream>

namespace fs = std::filesystem;

namespace volclip::io {

namespace {

using detail::fail;

std::optional<std::string> keyValue(const detail::NrrdContents& contents, const std::string& key)
{
    const auto found = contents.keyValues.find(key);
    if (found == contents.keyValues.end()) return std::nullopt;
    return detail::trim(found->second);
}

long parseWhole(const fs::path& path, const std::string& key, const std::string& text, long low,
                long high)
{
    long value = 0;
    const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
    if (result.ec != std::errc() || result.ptr != text.data() + text.size() || value < low ||
        value > high)
        fail(path, key + " '" + text + "' is not a whole number in " + std::to_string(low) + ".." +
                       std::to_string(high));
    return value;
}

void checkKinds(const fs::path& path, const detail::NrrdContents& contents, int dimension)
{
    const auto isSpatial = [](const std::string& kind) {
        return kind == "domain" || kind == "space";
    };
    if (dimension == 4) {
        if (contents.kinds.size() != 4 || contents.kinds[0] != "list" ||
            !std::all_of(contents.kinds.begin() + 1, contents.kinds.end(), isSpatial)) {
            std::string given;
            for (const std::string& kind : contents.kinds)
                given += (given.empty() ? "" : " ") + kind;
            fail(path, "a 4D segmentation needs axis kinds 'list domain domain domain', got '" +
                           (given.empty() ? std::string("none") : given) + "'");
        }
    } else if (!contents.kinds.empty() &&
               !std::all_of(contents.kinds.begin(), contents.kinds.end(), isSpatial)) {
        fail(path, "a 3D segmentation needs axis kinds 'domain domain domain'");
    }
}

struct ParsedHeader {
    detail::NrrdContents contents;
    std::vector<SlicerSegment> segments;
    int layers = 1;
};

ParsedHeader parseHeader(const fs::path& path, bool readVoxels)
{
    detail::NrrdReadOptions options;
    options.allowLeadingList = true;
    options.readVoxels = readVoxels;
    ParsedHeader parsed{detail::readNrrdContents(path, options), {}, 1};
    const detail::NrrdContents& contents = parsed.contents;
    const bool fourD = contents.kinds.size() == 4 || contents.listSize > 1;
    checkKinds(path, contents, fourD ? 4 : 3);
    parsed.layers = int(contents.listSize);
    if (!isIntegerType(contents.image.type))
        fail(path, std::string("a segmentation holds integers, not ") +
                       scalarTypeName(contents.image.type));

    // Segment<i>_ID for i = 0, 1, ... without gaps.
    int count = 0;
    for (const auto& [key, value] : contents.keyValues) {
        if (key.rfind("Segment", 0) != 0 || key.size() < 11) continue;
        const std::size_t underscore = key.find('_');
        if (underscore == std::string::npos || underscore == 7) continue;
        const std::string digits = key.substr(7, underscore - 7);
        if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; }))
            continue;
        if (digits.size() > 5) fail(path, "too many segments (" + key + ")");
        count = std::max(count, std::stoi(digits) + 1);
    }
    if (count == 0) fail(path, "no Segment0_ID: not a 3D Slicer segmentation");
    // Segments become 16-bit labels 1..65535.
    if (count > 65535)
        fail(path, std::to_string(count) + " segments (Segment" + std::to_string(count - 1) +
                       "_ID): at most 65535 are supported");
    int withLabelValue = 0;
    for (int i = 0; i < count; ++i)
        withLabelValue +=
            keyValue(contents, "Segment" + std::to_string(i) + "_LabelValue").has_value();
    const bool legacy = withLabelValue == 0;
    if (legacy && parsed.layers != count)
        fail(path, "no Segment<i>_LabelValue keys, and " + std::to_string(parsed.layers) +
                       " layer(s) for " + std::to_string(count) +
                       " segments (old files hold one layer per segment)");

    // (layer, LabelValue) -> the segment that has it.
    std::map<std::pair<int, int>, int> valueOwners;
    for (int i = 0; i < count; ++i) {
        const std::string prefix = "Segment" + std::to_string(i) + "_";
        SlicerSegment segment;
        const auto id = keyValue(contents, prefix + "ID");
        if (!id) fail(path, prefix + "ID is missing (segments are numbered from 0 without gaps)");
        segment.id = *id;
        segment.name = keyValue(contents, prefix + "Name").value_or(segment.id);
        if (const auto colour = keyValue(contents, prefix + "Color")) {
            const std::vector<double> rgb = detail::parseNumbers(path, prefix + "Color", *colour);
            if (rgb.size() != 3 || !std::all_of(rgb.begin(), rgb.end(), [](double c) {
                    return std::isfinite(c) && c >= 0.0 && c <= 1.0;
                }))
                fail(path, prefix + "Color '" + *colour + "': expected 'R G B' in 0..1");
            segment.colour = glm::u8vec3(std::lround(rgb[0] * 255.0), std::lround(rgb[1] * 255.0),
                                         std::lround(rgb[2] * 255.0));
            segment.hasColour = true;
        }
        if (legacy) {
            segment.layer = i;
            segment.labelValue = 1;
        } else {
            const auto value = keyValue(contents, prefix + "LabelValue");
            if (!value) fail(path, prefix + "LabelValue is missing (other segments have one)");
            segment.labelValue = int(parseWhole(path, prefix + "LabelValue", *value, 1, 65535));
            const auto layer = keyValue(contents, prefix + "Layer");
            if (!layer && parsed.layers > 1)
                fail(path, prefix + "Layer is missing in a file of " +
                               std::to_string(parsed.layers) + " layers");
            segment.layer = layer ? int(parseWhole(path, prefix + "Layer", *layer, 0, 65535)) : 0;
            if (segment.layer >= parsed.layers)
                fail(path, prefix + "Layer " + std::to_string(segment.layer) + ": the file has " +
                               std::to_string(parsed.layers) + " layer(s)");
        }
        const auto [previous, isNew] =
            valueOwners.emplace(std::make_pair(segment.layer, segment.labelValue), i);
        if (!isNew)
            fail(path, prefix + "LabelValue " + std::to_string(segment.labelValue) +
                           " is also Segment" + std::to_string(previous->second) + "'s in layer " +
                           std::to_string(segment.layer));
        parsed.segments.push_back(segment);
    }
    // Label values keep the IDs a user sees in Slicer when they tell the segments apart.
    std::vector<int> values;
    for (const SlicerSegment& segment : parsed.segments) values.push_back(segment.labelValue);
    std::sort(values.begin(), values.end());
    const bool distinct = std::adjacent_find(values.begin(), values.end()) == values.end();
    for (std::size_t i = 0; i < parsed.segments.size(); ++i)
        parsed.segments[i].label =
            std::uint16_t(distinct ? parsed.segments[i].labelValue : int(i + 1));
    return parsed;
}

std::string colourText(glm::u8vec3 colour)
{
    char text[64];
    std::snprintf(text, sizeof text, "%.6g %.6g %.6g", colour.r / 255.0, colour.g / 255.0,
                  colour.b / 255.0);
    return text;
}

} // namespace

LabelTable SlicerSegmentation::table() const
{
    LabelTable result;
    for (const SlicerSegment& segment : segments) {
        LabelEntry entry;
        entry.name = segment.name;
        entry.colour = segment.hasColour
                           ? segment.colour
                           : glm::u8vec3(glm::round(paletteColour(segment.label) * 255.0f));
        entry.hasColour = true;
        result.entries[segment.label] = entry;
    }
    return result;
}

bool isSlicerSegmentation(const fs::path& path)
{
    const std::string extension = detail::lowerExtension(path);
    if (extension != ".nrrd" && extension != ".nhdr") return false;
    try {
        const detail::TextHeader header = detail::readTextHeader(path, true);
        for (const std::string& line : header.lines)
            if (line.rfind("Segment0_ID:=", 0) == 0) return true;
    } catch (const Error&) {
    }
    return false;
}

std::vector<SlicerSegment> readSlicerSegments(const fs::path& path)
{
    return parseHeader(path, false).segments;
}

SlicerSegmentation readSlicerSegmentation(const fs::path& path)
{
    ParsedHeader parsed = parseHeader(path, true);
    const RawImage& raw = parsed.contents.image;
    SlicerSegmentation result;
    result.segments = parsed.segments;
    result.layers = parsed.layers;
    result.labels.grid = raw.grid;
    result.geometrySource = raw.geometrySource;

    // Per layer, (stored value, segment index) sorted by value: a few entries each, and no
    // memory a header's layer count or label values could inflate.
    const std::size_t layers = std::size_t(parsed.layers);
    std::vector<std::vector<std::pair<int, int>>> byLayer(layers);
    for (std::size_t i = 0; i < parsed.segments.size(); ++i)
        byLayer[std::size_t(parsed.segments[i].layer)].emplace_back(parsed.segments[i].labelValue,
                                                                    int(i));
    for (auto& entries : byLayer) std::sort(entries.begin(), entries.end());
    const auto segmentOf = [&](std::size_t layer, double stored) {
        const auto& entries = byLayer[layer];
        const auto found =
            std::lower_bound(entries.begin(), entries.end(), std::pair<int, int>(int(stored), -1));
        return found != entries.end() && double(found->first) == stored ? found->second : -1;
    };
    const std::size_t voxels = raw.grid.voxelCount();
    result.labels.labels.assign(voxels, 0);
    std::vector<int> winner(voxels, -1);
    std::size_t overlaps = 0;
    detail::forEachStored(raw, [&](std::size_t index, double stored) {
        if (stored == 0.0) return;
        const std::size_t voxel = index / layers;
        const std::size_t layer = index % layers;
        const int segment = stored > 0.0 && stored <= 65535.0 ? segmentOf(layer, stored) : -1;
        if (segment < 0) {
            const std::size_t nx = std::size_t(raw.grid.dims.x), ny = std::size_t(raw.grid.dims.y);
            fail(path, "value " + detail::numberText(stored) + " in layer " +
                           std::to_string(layer) + " at voxel (" + std::to_string(voxel % nx) +
                           ", " + std::to_string((voxel / nx) % ny) + ", " +
                           std::to_string(voxel / (nx * ny)) + ") is no segment's LabelValue");
        }
        int& current = winner[voxel];
        if (current >= 0) ++overlaps;
        // Later segments win, whatever layer holds them.
        if (segment > current) current = segment;
    });
    for (std::size_t voxel = 0; voxel < voxels; ++voxel)
        if (winner[voxel] >= 0)
            result.labels.labels[voxel] = parsed.segments[std::size_t(winner[voxel])].label;
    result.overlapVoxels = overlaps;
    return result;
}

void writeSlicerSegmentation(const LabelMap& labels, const LabelTable& table, const fs::path& path)
{
    VOLCLIP_CHECK(labels.labels.size() == labels.grid.voxelCount());
    const std::vector<std::uint16_t> ids = labels.distinctLabels();
    // Extent of each label, in voxels: x0 x1 y0 y1 z0 z1.
    std::map<std::uint16_t, std::pair<glm::ivec3, glm::ivec3>> extent;
    for (std::uint16_t id : ids) extent[id] = {glm::ivec3(1 << 30), glm::ivec3(-1)};
    const glm::ivec3 dims = labels.grid.dims;
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                const std::uint16_t id = labels.labels[labels.grid.index(i, j, k)];
                if (id == 0) continue;
                auto& [low, high] = extent[id];
                low = glm::min(low, glm::ivec3(i, j, k));
                high = glm::max(high, glm::ivec3(i, j, k));
            }
    NrrdWriteOptions options;
    options.gzip = true;
    // Slicer writes its keys sorted, as its metadata dictionary holds them.
    std::map<std::string, std::string> keys;
    for (std::size_t n = 0; n < ids.size(); ++n) {
        const std::uint16_t id = ids[n];
        const std::string prefix = "Segment" + std::to_string(n) + "_";
        const auto entry = table.entries.find(id);
        const bool named = entry != table.entries.end() && !entry->second.name.empty();
        const glm::u8vec3 colour = entry != table.entries.end() && entry->second.hasColour
                                       ? entry->second.colour
                                       : glm::u8vec3(glm::round(paletteColour(id) * 255.0f));
        const auto& [low, high] = extent[id];
        keys[prefix + "Color"] = colourText(colour);
        keys[prefix + "ColorAutoGenerated"] = "0";
        keys[prefix + "Extent"] = std::to_string(low.x) + " " + std::to_string(high.x) + " " +
                                  std::to_string(low.y) + " " + std::to_string(high.y) + " " +
                                  std::to_string(low.z) + " " + std::to_string(high.z);
        keys[prefix + "ID"] = "Segment_" + std::to_string(id);
        keys[prefix + "LabelValue"] = std::to_string(id);
        keys[prefix + "Layer"] = "0";
        keys[prefix + "Name"] = named ? entry->second.name : "Segment_" + std::to_string(id);
        keys[prefix + "NameAutoGenerated"] = "0";
    }
    keys["Segmentation_ContainedRepresentationNames"] = "Binary labelmap|";
    keys["Segmentation_MasterRepresentation"] = "Binary labelmap";
    keys["Segmentation_ReferenceImageExtentOffset"] = "0 0 0";
    options.keyValues.assign(keys.begin(), keys.end());

    RawImage image;
    image.format = ImageFormat::Nrrd;
    image.grid = labels.grid;
    const bool small = ids.empty() || ids.back() <= 255;
    image.type = small ? ScalarType::UInt8 : ScalarType::UInt16;
    image.bytes.resize(labels.labels.size() * (small ? 1 : 2));
    if (small) {
        for (std::size_t i = 0; i < labels.labels.size(); ++i)
            image.bytes[i] = std::uint8_t(labels.labels[i]);
    } else {
        std::memcpy(image.bytes.data(), labels.labels.data(), image.bytes.size());
    }
    writeNrrd(image, path, options);
}

} // namespace volclip::io
