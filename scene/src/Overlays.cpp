#include "volclip/scene/Overlays.h"

#include "volclip/core/Error.h"
#include "volclip/core/Names.h"
#include "volclip/core/Text.h"
#include "volclip/scene/Scene.h"
#include "volclip/scene/Text.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <set>
#include <tuple>

namespace volclip::scene {

namespace fs = std::filesystem;

render::OverlayVolume overlayVolumeFromRaw(const io::RawImage& raw,
                                           const std::string& nameForErrors)
{
    render::OverlayVolume volume;
    volume.grid = raw.grid;
    const std::size_t count = raw.grid.voxelCount();
    volume.values.resize(count);
    for (std::size_t i = 0; i < count; ++i) {
        const double value = raw.value(i);
        // An infinite value has no place on a colour map and would make every threshold
        // default infinite: refused, where NaN (no value) is kept.
        if (std::isinf(value) || (!std::isnan(value) && std::isinf(float(value))))
            throw Error(nameForErrors + ": holds an infinite value (voxel " + std::to_string(i) +
                        "); an overlay's voxels hold numbers, or NaN where they have none");
        volume.values[i] = float(value);
    }
    render::summarize(volume);
    return volume;
}

namespace {

std::string lowerExtension(const fs::path& file)
{
    std::string extension = file.extension().string();
    for (char& c : extension) c = char(std::tolower(static_cast<unsigned char>(c)));
    return extension;
}

std::string readBytes(const fs::path& file)
{
    std::ifstream in(file, std::ios::binary);
    if (!in) throw Error(file.string() + ": cannot be read");
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    if (in.bad()) throw Error(file.string() + ": cannot be read");
    return bytes;
}

constexpr std::size_t kLutBytes = 3 * render::kColourMapSize;
/// ImageJ's binary LUTs may carry a header ("ICOL", version, counts) before the three planes.
constexpr std::size_t kLutHeaderBytes = 32;

/// MRIcron's text form of a LUT: "*" comment lines, then lines "S index red green blue" (tabs
/// between, each 0..255, the "S" optional), one for each index 0 .. 255. Empty when `bytes` is
/// not that.
std::optional<render::ColourMap> textLutColourMap(const std::string& bytes)
{
    render::ColourMap map;
    std::vector<bool> given(render::kColourMapSize, false);
    for (const std::string& rawLine : splitAt(bytes, '\n')) {
        const std::string line = trim(rawLine, kWhiteSpace);
        if (line.empty() || line[0] == '*') continue;
        std::vector<int> numbers;
        std::size_t at = 0;
        if (line[0] == 'S' || line[0] == 's') at = 1;
        while (at < line.size()) {
            at = line.find_first_not_of(" \t", at);
            if (at == std::string::npos) break;
            int number = 0;
            const auto result =
                std::from_chars(line.data() + at, line.data() + line.size(), number);
            if (result.ec != std::errc{} || number < 0 || number > 255) return std::nullopt;
            numbers.push_back(number);
            at = std::size_t(result.ptr - line.data());
            if (at < line.size() && line[at] != ' ' && line[at] != '\t') return std::nullopt;
        }
        if (numbers.size() != 4) return std::nullopt;
        const auto index = std::size_t(numbers[0]);
        map.colours[index] =
            glm::vec3(float(numbers[1]), float(numbers[2]), float(numbers[3])) / 255.0f;
        given[index] = true;
    }
    if (std::find(given.begin(), given.end(), false) != given.end()) return std::nullopt;
    return map;
}

render::ColourMap lutColourMap(const fs::path& file, const std::string& bytes)
{
    if (bytes.size() != kLutBytes && bytes.size() != kLutBytes + kLutHeaderBytes) {
        if (const auto text = textLutColourMap(bytes)) return *text;
        throw Error(file.string() + ": a .lut colour table has " + std::to_string(kLutBytes) +
                    " bytes (256 red, 256 green, 256 blue), or " +
                    std::to_string(kLutBytes + kLutHeaderBytes) +
                    " with a 32-byte header, or is MRIcron's text of 256 lines \"S index red "
                    "green blue\"; this one has " +
                    std::to_string(bytes.size()) + " bytes and is neither");
    }
    const std::size_t start = bytes.size() - kLutBytes;
    const auto byteAt = [&](std::size_t at) {
        return float(static_cast<unsigned char>(bytes[start + at])) / 255.0f;
    };
    render::ColourMap map;
    const std::size_t n = render::kColourMapSize;
    for (std::size_t i = 0; i < n; ++i)
        map.colours[i] = glm::vec3(byteAt(i), byteAt(n + i), byteAt(2 * n + i));
    return map;
}

std::optional<double> numberOf(const std::string& text)
{
    double value = 0.0;
    const char* end = text.data() + text.size();
    const auto result = std::from_chars(text.data(), end, value);
    if (result.ec != std::errc{} || result.ptr != end || !std::isfinite(value)) return {};
    return value;
}

render::ColourMap csvColourMap(const fs::path& file, const std::string& text)
{
    std::vector<std::pair<double, glm::vec3>> points;
    std::set<double> values;
    bool firstLine = true;
    int lineNumber = 0;
    for (const std::string& rawLine : splitAt(text, '\n')) {
        ++lineNumber;
        const std::string line = trim(rawLine, kWhiteSpace);
        if (line.empty()) continue;
        const std::vector<std::string> fields = splitAt(line, ',');
        const std::string where = file.string() + ": line " + std::to_string(lineNumber);
        const std::optional<double> value =
            fields.size() == 2 ? numberOf(trim(fields[0])) : std::nullopt;
        // Only the first line may be a header ("value,colour"); any other must be a point.
        const bool header = firstLine && !value;
        firstLine = false;
        if (header) continue;
        if (!value)
            throw Error(where + ": expected value,#rrggbb (a finite number, then a colour), got " +
                        line);
        points.emplace_back(*value, parseColour(trim(fields[1]), where + ":"));
        values.insert(*value);
    }
    if (values.size() < 2)
        throw Error(file.string() +
                    ": a .csv colour table needs points of at least two distinct values (lines "
                    "value,#rrggbb), this one has " +
                    std::to_string(values.size()));
    return render::colourMapFromPoints(points);
}

} // namespace

render::ColourMap readColourTable(const fs::path& file)
{
    const std::string extension = lowerExtension(file);
    if (extension != ".lut" && extension != ".csv")
        throw Error(file.string() +
                    ": a colour table is a .lut file (MRIcron, ImageJ) or a .csv file of lines "
                    "value,#rrggbb");
    std::error_code error;
    if (!fs::is_regular_file(file, error)) throw Error(file.string() + ": not a file");
    const std::string bytes = readBytes(file);
    return extension == ".lut" ? lutColourMap(file, bytes) : csvColourMap(file, bytes);
}

render::ColourMap colourMapOf(const std::string& nameOrFile, const std::string& field)
{
    if (const auto name = valueNamed<render::ColourMapName>(nameOrFile))
        return render::builtinColourMap(*name);
    std::error_code error;
    if (nameOrFile.empty() || !fs::exists(nameOrFile, error))
        throw SpecError(field, "\"" + nameOrFile + "\" is neither a built-in colour map (" +
                                   nameList<render::ColourMapName>(", ") +
                                   ") nor a colour table file (.lut, .csv)");
    try {
        return readColourTable(nameOrFile);
    } catch (const SpecError&) {
        throw;
    } catch (const Error& e) {
        throw SpecError(field, e.what());
    }
}

std::pair<float, float> overlayThresholds(const OverlaySpec& spec, float maxAbs)
{
    const float low =
        spec.low.value_or(spec.high ? std::min(0.5f * maxAbs, *spec.high) : 0.5f * maxAbs);
    return {low, spec.high.value_or(std::max(maxAbs, low))};
}

render::Overlay overlayOf(const OverlaySpec& spec,
                          const std::shared_ptr<const render::OverlayVolume>& volume,
                          const std::string& field)
{
    render::Overlay overlay;
    overlay.volume = volume;
    overlay.positive = colourMapOf(spec.colours, field + ".colours");
    overlay.negative = colourMapOf(spec.negativeColours, field + ".negative_colours");
    std::tie(overlay.low, overlay.high) = overlayThresholds(spec, volume->maxAbs);
    overlay.opacity = spec.opacity;
    overlay.mode = spec.mode;
    overlay.clipped = spec.clipped;
    return overlay;
}

} // namespace volclip::scene
