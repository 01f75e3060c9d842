#include "volclip/scene/Text.h"

#include "volclip/core/Text.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

namespace volclip::scene {

namespace {

/// "1,2.5,-3" -> its finite numbers, or nothing when a part is not one.
std::optional<std::vector<double>> numberList(const std::string& text)
{
    std::vector<double> values;
    for (const std::string& part : splitAt(text, ',')) {
        std::size_t used = 0;
        try {
            values.push_back(std::stod(part, &used));
        } catch (const std::exception&) {
            return std::nullopt;
        }
        if (used != part.size() || !std::isfinite(values.back())) return std::nullopt;
    }
    return values;
}

} // namespace

std::string formatNumbers(std::initializer_list<double> values)
{
    std::string text;
    for (double v : values) {
        char buffer[32];
        std::snprintf(buffer, sizeof buffer, "%.9g", v);
        if (!text.empty()) text += ',';
        text += buffer;
    }
    return text;
}

glm::dvec3 parseVector(const std::string& text, const std::string& what)
{
    const auto values = numberList(text);
    if (!values || values->size() != 3)
        throw Error(what + " " + text + ": expected three numbers X,Y,Z");
    return {(*values)[0], (*values)[1], (*values)[2]};
}

render::ClipPlane parseClipPlane(const std::string& text, const std::string& what)
{
    const auto values = numberList(text);
    if (!values || values->size() != 6)
        throw Error(what + " " + text +
                    ": expected X,Y,Z,NX,NY,NZ (a point in mm and the normal of "
                    "the side kept)");
    const std::vector<double>& v = *values;
    render::ClipPlane plane{{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
    if (glm::length(plane.normalWorld) == 0.0)
        throw Error(what + " " + text + ": the normal is zero");
    return plane;
}

glm::ivec2 parseSize(const std::string& text, const std::string& what)
{
    const auto x = text.find_first_of("xX");
    glm::ivec2 size{0};
    bool ok = x != std::string::npos;
    if (ok) {
        const char* begin = text.data();
        const char* end = begin + text.size();
        const auto w = std::from_chars(begin, begin + x, size.x);
        const auto h = std::from_chars(begin + x + 1, end, size.y);
        ok = w.ec == std::errc{} && w.ptr == begin + x && h.ec == std::errc{} && h.ptr == end;
    }
    if (!ok) throw Error(what + " " + text + ": expected WIDTHxHEIGHT, for example 512x512");
    if (size.x < 1 || size.y < 1 || size.x > 16384 || size.y > 16384)
        throw Error(what + " " + text + ": width and height must be between 1 and 16384");
    return size;
}

glm::vec3 parseColour(const std::string& text, const std::string& what)
{
    const auto fail = [&] {
        return Error(what + " " + text + ": expected R,G,B with each in 0..1, or #rrggbb");
    };
    glm::vec3 colour{0.0f};
    if (text.size() == 7 && text[0] == '#') {
        for (int c = 0; c < 3; ++c) {
            unsigned value = 0;
            const char* begin = text.data() + 1 + 2 * c;
            const auto result = std::from_chars(begin, begin + 2, value, 16);
            if (result.ec != std::errc{} || result.ptr != begin + 2) throw fail();
            colour[c] = float(value) / 255.0f;
        }
        return colour;
    }
    const std::vector<std::string> parts = splitAt(text, ',');
    if (parts.size() != 3) throw fail();
    for (int c = 0; c < 3; ++c) {
        const std::string& part = parts[std::size_t(c)];
        std::size_t used = 0;
        try {
            colour[c] = std::stof(part, &used);
        } catch (const std::exception&) {
            throw fail();
        }
        if (used != part.size() || !(colour[c] >= 0.0f && colour[c] <= 1.0f)) throw fail();
    }
    return colour;
}

} // namespace volclip::scene
