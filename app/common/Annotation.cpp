#include "Annotation.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"

#include <algorithm>
#include <array>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <utility>

namespace volclip::app {

namespace {

/// Dear ImGui's default font (ProggyClean) is 13 pixels; the annotations' text is that at scale 1.
constexpr float kFontPixels = 13.0f;

/// "DOE, JANE" of a DICOM person name ("DOE^JANE": family, given, middle, prefix, suffix).
std::string personName(const std::string& dicom)
{
    std::string name;
    int part = 0;
    for (char c : dicom) {
        if (c != '^') {
            name += c;
            continue;
        }
        name += part++ == 0 ? ", " : " ";
    }
    while (!name.empty() && (name.back() == ' ' || name.back() == ',')) name.pop_back();
    return name;
}

/// "T1 axial", or "MR series 3" without a description.
std::string seriesDescription(const io::DicomSeries& series)
{
    return !series.description.empty()
               ? series.description
               : series.modality + " series " + std::to_string(series.seriesNumber);
}

/// "2024-03-01" of a DICOM date "20240301" (as it is when it is not 8 digits).
std::string dicomDate(const std::string& date)
{
    if (date.size() != 8) return date;
    return date.substr(0, 4) + "-" + date.substr(4, 2) + "-" + date.substr(6, 2);
}

/// The faces of the orientation cube: outward normal in world (RAS) axes, and its letter.
struct CubeFace {
    glm::dvec3 normal;
    const char* letter;
    ImU32 colour;
};
const std::array<CubeFace, 6>& cubeFaces()
{
    static const std::array<CubeFace, 6> faces{{
        {{1, 0, 0}, "R", IM_COL32(200, 70, 70, 200)},
        {{-1, 0, 0}, "L", IM_COL32(200, 70, 70, 200)},
        {{0, 1, 0}, "A", IM_COL32(70, 180, 70, 200)},
        {{0, -1, 0}, "P", IM_COL32(70, 180, 70, 200)},
        {{0, 0, 1}, "S", IM_COL32(80, 110, 220, 200)},
        {{0, 0, -1}, "I", IM_COL32(80, 110, 220, 200)},
    }};
    return faces;
}

/// The cube's faces turned to the camera with how far (the cosine), the most frontal first.
std::vector<std::pair<double, const CubeFace*>> facesTowardCamera(const glm::dmat3& viewRotation)
{
    std::vector<std::pair<double, const CubeFace*>> facing;
    for (const CubeFace& face : cubeFaces()) {
        const double towards = (viewRotation * face.normal).z; // the camera looks down -z
        if (towards > 1e-6) facing.emplace_back(towards, &face);
    }
    std::sort(facing.begin(), facing.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    return facing;
}

/// The orientation cube at `centre`, `half` pixels from centre to face: the faces turned to the
/// camera, back to front, each lettered at its middle.
void drawOrientationCube(ImDrawList* draw, ImVec2 centre, float half,
                         const glm::dmat3& viewRotation, float scale)
{
    const auto screen = [&](const glm::dvec3& world) {
        const glm::dvec3 v = viewRotation * world;
        return ImVec2(centre.x + half * float(v.x), centre.y - half * float(v.y));
    };
    ImFont* font = ImGui::GetFont();
    const float fontSize = kFontPixels * scale;
    std::vector<std::pair<double, const CubeFace*>> facing = facesTowardCamera(viewRotation);
    std::reverse(facing.begin(), facing.end());
    for (const auto& [towards, face] : facing) {
        // The face's corners: its centre plus and minus two axes orthogonal to its normal.
        const glm::dvec3 n = face->normal;
        const glm::dvec3 u = std::abs(n.x) > 0.5 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
        const glm::dvec3 w = glm::cross(n, u);
        const ImVec2 corners[4] = {screen(n - u - w), screen(n + u - w), screen(n + u + w),
                                   screen(n - u + w)};
        draw->AddConvexPolyFilled(corners, 4, face->colour);
        draw->AddPolyline(corners, 4, IM_COL32(255, 255, 255, 160), ImDrawFlags_Closed, scale);
        if (towards > 0.3) {
            const ImVec2 middle = screen(n);
            const ImVec2 extent = font->CalcTextSizeA(fontSize, FLT_MAX, 0.0f, face->letter);
            draw->AddText(font, fontSize,
                          ImVec2(middle.x - 0.5f * extent.x, middle.y - 0.5f * extent.y),
                          IM_COL32(255, 255, 255, 255), face->letter);
        }
    }
}

/// The legend at the lower right of the rectangle: a swatch of each structure's colour and its
/// name, at most 12, then "+N more".
void drawLegend(ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                const std::vector<LegendEntry>& legend, float scale)
{
    if (legend.empty()) return;
    constexpr std::size_t kMost = 12;
    ImFont* font = ImGui::GetFont();
    const float fontSize = kFontPixels * scale;
    const float line = fontSize + 2.0f * scale;
    const std::size_t shown = std::min(legend.size(), kMost);
    const std::size_t rows = shown + (legend.size() > kMost ? 1 : 0);
    float y = topLeft.y + size.y - 8.0f * scale - line * float(rows);
    float width = 0.0f;
    for (std::size_t i = 0; i < shown; ++i)
        width =
            std::max(width, font->CalcTextSizeA(fontSize, FLT_MAX, 0.0f, legend[i].name.c_str()).x);
    const float x = topLeft.x + size.x - width - 26.0f * scale;
    for (std::size_t i = 0; i < shown; ++i, y += line) {
        const glm::u8vec3 c = legend[i].colour;
        draw->AddRectFilled(ImVec2(x, y + 2 * scale), ImVec2(x + 10 * scale, y + 12 * scale),
                            IM_COL32(c.r, c.g, c.b, 255));
        draw->AddText(font, fontSize, ImVec2(x + 16 * scale, y), IM_COL32(255, 255, 255, 230),
                      legend[i].name.c_str());
    }
    if (legend.size() > kMost) {
        const std::string more = "+" + std::to_string(legend.size() - kMost) + " more";
        draw->AddText(font, fontSize, ImVec2(x + 16 * scale, y), IM_COL32(200, 200, 200, 230),
                      more.c_str());
    }
}

// The colour bars' measures at scale 1 (pixels): a bar's width, the room right of it for its
// labels (ten characters of the 7-pixel-wide ProggyClean), the line above it for the overlay's
// name, and the gap between its positive and negative bars.
constexpr float kBarWidth = 12.0f;
constexpr float kBarLabelGap = 4.0f;
constexpr float kBarLabelWidth = 70.0f;
constexpr float kBarColumn = kBarWidth + kBarLabelGap + kBarLabelWidth + 6.0f;
constexpr float kBarNameLine = kFontPixels + 3.0f;
constexpr float kBarGap = 8.0f;

/// "3", "-4.5", "1.2e+03": a threshold as a label.
std::string thresholdText(float value)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.3g", double(value));
    return text;
}

/// A vertex of Dear ImGui's draw data, unpacked.
struct RasterVertex {
    glm::vec2 position;
    glm::vec2 uv;
    glm::vec4 colour; ///< 0..1
};

RasterVertex unpack(const ImDrawVert& v)
{
    const ImU32 c = v.col;
    return {{v.pos.x, v.pos.y},
            {v.uv.x, v.uv.y},
            glm::vec4(float((c >> IM_COL32_R_SHIFT) & 0xFF), float((c >> IM_COL32_G_SHIFT) & 0xFF),
                      float((c >> IM_COL32_B_SHIFT) & 0xFF),
                      float((c >> IM_COL32_A_SHIFT) & 0xFF)) /
                255.0f};
}

/// Twice the signed area of (a, b, c): positive when c lies to the right of a -> b in y-down
/// pixel coordinates.
float edge(glm::vec2 a, glm::vec2 b, glm::vec2 c)
{
    return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

/// A pixel centre exactly on edge a -> b belongs to the triangle when the edge points down, or
/// right on a horizontal edge: an edge two triangles share runs opposite ways in them, so its
/// pixels are blended once, not twice (a tie rule in the manner of D3D's and GL's top-left
/// rule).
bool ownsTies(glm::vec2 a, glm::vec2 b)
{
    return b.y > a.y || (b.y == a.y && b.x > a.x);
}

/// The font atlas, RGBA8.
struct Texture {
    const unsigned char* rgba = nullptr;
    int width = 0;
    int height = 0;

    glm::vec4 at(glm::vec2 uv) const
    {
        const int x = std::clamp(int(std::floor(uv.x * float(width))), 0, width - 1);
        const int y = std::clamp(int(std::floor(uv.y * float(height))), 0, height - 1);
        const unsigned char* t = rgba + (std::size_t(y) * width + x) * 4;
        return glm::vec4(t[0], t[1], t[2], t[3]) / 255.0f;
    }
};

/// Blend one triangle over `image` (straight alpha, as GL's SRC_ALPHA, ONE_MINUS_SRC_ALPHA: the
/// blending of ImGui's GL back end), inside the clip rectangle [x0, x1) x [y0, y1).
void rasterTriangle(io::Image& image, RasterVertex a, RasterVertex b, RasterVertex c,
                    const Texture& texture, glm::ivec4 clip)
{
    float area = edge(a.position, b.position, c.position);
    if (std::abs(area) < 1e-9f) return;
    if (area < 0.0f) {
        std::swap(b, c);
        area = -area;
    }
    const int x0 =
        std::max(clip.x, int(std::floor(std::min({a.position.x, b.position.x, c.position.x}))));
    const int x1 =
        std::min(clip.z, int(std::ceil(std::max({a.position.x, b.position.x, c.position.x}))));
    const int y0 =
        std::max(clip.y, int(std::floor(std::min({a.position.y, b.position.y, c.position.y}))));
    const int y1 =
        std::min(clip.w, int(std::ceil(std::max({a.position.y, b.position.y, c.position.y}))));
    const bool tieA = ownsTies(b.position, c.position);
    const bool tieB = ownsTies(c.position, a.position);
    const bool tieC = ownsTies(a.position, b.position);
    const auto inside = [](float w, bool ties) { return w > 0.0f || (w == 0.0f && ties); };
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
            const float wa = edge(b.position, c.position, p);
            const float wb = edge(c.position, a.position, p);
            const float wc = edge(a.position, b.position, p);
            if (!inside(wa, tieA) || !inside(wb, tieB) || !inside(wc, tieC)) continue;
            const float ua = wa / area, ub = wb / area, uc = wc / area;
            const glm::vec4 source = (ua * a.colour + ub * b.colour + uc * c.colour) *
                                     texture.at(ua * a.uv + ub * b.uv + uc * c.uv);
            std::uint8_t* pixel = image.pixel(x, y);
            for (int k = 0; k < 3; ++k)
                pixel[k] = std::uint8_t(std::lround(
                    std::clamp(source[k] * source.a * 255.0f + float(pixel[k]) * (1.0f - source.a),
                               0.0f, 255.0f)));
            pixel[3] = std::uint8_t(std::lround(
                std::clamp(source.a * 255.0f + float(pixel[3]) * (1.0f - source.a), 0.0f, 255.0f)));
        }
}

/// Makes a Dear ImGui context of its own current for its lifetime and the caller's again after,
/// whatever happens in between (annotateImage runs inside the viewer's frame).
class OwnImGuiContext {
public:
    OwnImGuiContext()
        : lock_(imguiMutex()), previous_(ImGui::GetCurrentContext()),
          context_(ImGui::CreateContext())
    {
        ImGui::SetCurrentContext(context_);
    }
    ~OwnImGuiContext()
    {
        // Destroyed while current, so that its allocations are counted against itself.
        ImGui::SetCurrentContext(context_);
        ImGui::DestroyContext(context_);
        ImGui::SetCurrentContext(previous_);
    }
    OwnImGuiContext(const OwnImGuiContext&) = delete;
    OwnImGuiContext& operator=(const OwnImGuiContext&) = delete;

private:
    std::lock_guard<std::recursive_mutex> lock_;
    ImGuiContext* previous_;
    ImGuiContext* context_;
};

} // namespace

std::recursive_mutex& imguiMutex()
{
    static std::recursive_mutex mutex;
    return mutex;
}

AnnotateMode annotateModeNamed(const std::string& name, const std::string& flag)
{
    if (name == "on") return AnnotateMode::On;
    if (name == "off") return AnnotateMode::Off;
    if (name == "anonymous") return AnnotateMode::Anonymous;
    throw Error(flag + " " + name + ": expected on, off or anonymous");
}

std::vector<std::string> cornerLines(const scene::Scene& scene, bool anonymous)
{
    const std::optional<io::DicomSeries>& series = scene.volume->series;
    if (!series) return {std::filesystem::path(scene.volumeName).filename().string()};
    std::vector<std::string> lines;
    if (!anonymous) {
        lines.push_back(personName(series->patientName));
        if (!series->patientId.empty()) lines.push_back("ID " + series->patientId);
        if (!series->studyDate.empty()) lines.push_back(dicomDate(series->studyDate));
    }
    if (!series->studyDescription.empty()) lines.push_back(series->studyDescription);
    lines.push_back(seriesDescription(*series));
    std::erase_if(lines, [](const std::string& line) { return line.empty(); });
    for (std::string& line : lines) line = oneLine(line);
    return lines;
}

std::string windowTitle(const scene::Scene& scene, bool anonymous)
{
    const std::optional<io::DicomSeries>& series = scene.volume->series;
    if (!series) return "volclip - " + std::filesystem::path(scene.volumeName).filename().string();
    if (anonymous) return "volclip - " + seriesDescription(*series);
    std::string patient = personName(series->patientName);
    if (!series->patientId.empty())
        patient += (patient.empty() ? "" : " ") + ("(" + series->patientId + ")");
    std::string title = "volclip - " + (patient.empty() ? "unnamed patient" : patient);
    return title + " - " + seriesDescription(*series);
}

std::vector<std::string> cubeFacesTowardCamera(const glm::dmat3& viewRotation)
{
    std::vector<std::string> letters;
    for (const auto& [towards, face] : facesTowardCamera(viewRotation))
        letters.push_back(face->letter);
    return letters;
}

std::vector<LegendEntry> tagLegend(const render::TagSet& tags)
{
    std::vector<LegendEntry> legend;
    if (tags.empty()) return legend;
    for (const render::TagStyle& style : tags.styles) {
        if (!style.visible || !(style.opacity > 0.0f)) continue;
        const glm::vec3 c = glm::clamp(style.colour, 0.0f, 1.0f) * 255.0f;
        legend.push_back({style.name, glm::u8vec3(glm::round(c))});
    }
    return legend;
}

std::vector<ColourBar> colourBars(const render::OverlaySet& overlays,
                                  const std::vector<scene::OverlaySpec>& specs)
{
    std::vector<ColourBar> bars;
    const bool named = specs.size() == overlays.overlays.size();
    for (std::size_t i = 0; i < overlays.overlays.size(); ++i) {
        const render::Overlay& overlay = overlays.overlays[i];
        ColourBar bar;
        bar.name = named && !specs[i].file.empty() ? specs[i].file.filename().string()
                                                   : "overlay " + std::to_string(i + 1);
        bar.low = overlay.low;
        bar.high = overlay.high;
        bar.positive = overlay.positive;
        if (overlay.volume && overlay.volume->hasNegative) bar.negative = overlay.negative;
        if (named) {
            bar.colours = specs[i].colours;
            if (bar.negative) bar.negativeColours = specs[i].negativeColours;
        }
        bars.push_back(std::move(bar));
    }
    return bars;
}

ColourBarFrame colourBarFrame3D(glm::vec2 topLeft, glm::vec2 size, float scale)
{
    // Below the two lines of frame time and error at the top left, above the orientation cube
    // (centred 40 pixels above the foot, its letters reaching 60); room for a negative bar too.
    const float top = 44.0f * scale;
    const float bottom = 72.0f * scale;
    const float room =
        size.y - top - bottom - (kBarNameLine + kBarGap + 0.5f * kFontPixels) * scale;
    ColourBarFrame frame;
    frame.origin = glm::round(topLeft + glm::vec2(10.0f * scale, top));
    frame.length = std::round(std::clamp(0.5f * room, 12.0f * scale, 120.0f * scale));
    frame.scale = scale;
    return frame;
}

std::vector<ColourBarPlace> colourBarPlaces(const std::vector<ColourBar>& bars,
                                            const ColourBarFrame& frame)
{
    const float s = frame.scale;
    const int length = std::max(1, int(std::lround(frame.length)));
    const int width = std::max(1, int(std::lround(kBarWidth * s)));
    const int labelLeft = width + int(std::lround(kBarLabelGap * s));
    const int labelWidth = int(std::lround(kBarLabelWidth * s));
    const int labelHeight = int(std::lround(kFontPixels * s)) + 1;
    // Each label lies inside its bar's length, against the end it names, so that the labels of
    // the two bars' facing ends (low and -low) stay apart across the gap between them.
    const auto labelBox = [&](glm::ivec2 barMin, int y, bool atTop) {
        const int from = atTop ? y : y - labelHeight;
        return std::pair{glm::ivec2(barMin.x + labelLeft, from),
                         glm::ivec2(barMin.x + labelLeft + labelWidth, from + labelHeight)};
    };
    std::vector<ColourBarPlace> places;
    for (std::size_t i = 0; i < bars.size(); ++i) {
        ColourBarPlace place;
        const int x = int(std::lround(frame.origin.x + float(i) * kBarColumn * s));
        const int top = int(std::lround(frame.origin.y + kBarNameLine * s));
        place.positiveMin = {x, top};
        place.positiveMax = {x + width, top + length};
        place.labelBoxes.push_back(labelBox(place.positiveMin, top, true));
        place.labelBoxes.push_back(labelBox(place.positiveMin, top + length, false));
        if (bars[i].negative) {
            place.hasNegative = true;
            const int negativeTop = top + length + int(std::lround(kBarGap * s));
            place.negativeMin = {x, negativeTop};
            place.negativeMax = {x + width, negativeTop + length};
            place.labelBoxes.push_back(labelBox(place.negativeMin, negativeTop, true));
            place.labelBoxes.push_back(labelBox(place.negativeMin, negativeTop + length, false));
        }
        places.push_back(std::move(place));
    }
    return places;
}

glm::vec3 colourBarRowColour(const render::ColourMap& map, int row, int length, bool negative)
{
    // The row's centre: the positive bar's top row is its high end, the negative bar's its -low.
    const float along = (float(row) + 0.5f) / float(std::max(length, 1));
    return map.at(negative ? along : 1.0f - along);
}

void drawColourBars(ImDrawList* draw, const std::vector<ColourBar>& bars,
                    const ColourBarFrame& frame)
{
    const std::vector<ColourBarPlace> places = colourBarPlaces(bars, frame);
    ImFont* font = ImGui::GetFont();
    const float fontSize = kFontPixels * frame.scale;
    const ImU32 text = IM_COL32(255, 255, 255, 230);
    // One rectangle of one colour per pixel row: the bar shows the map as the renderers look it
    // up, not a linear blend between a few stops.
    const auto bar = [&](const render::ColourMap& map, glm::ivec2 low, glm::ivec2 high,
                         bool negative) {
        const int length = high.y - low.y;
        for (int row = 0; row < length; ++row) {
            const glm::ivec3 c(glm::round(
                glm::clamp(colourBarRowColour(map, row, length, negative), 0.0f, 1.0f) * 255.0f));
            draw->AddRectFilled(ImVec2(float(low.x), float(low.y + row)),
                                ImVec2(float(high.x), float(low.y + row + 1)),
                                IM_COL32(c.r, c.g, c.b, 255));
        }
        draw->AddRect(ImVec2(float(low.x - 1), float(low.y - 1)),
                      ImVec2(float(high.x + 1), float(high.y + 1)), IM_COL32(0, 0, 0, 200));
    };
    const auto label = [&](const std::pair<glm::ivec2, glm::ivec2>& box, const std::string& line) {
        draw->AddText(font, fontSize, ImVec2(float(box.first.x), float(box.first.y)), text,
                      line.c_str());
    };
    for (std::size_t i = 0; i < bars.size(); ++i) {
        const ColourBar& b = bars[i];
        const ColourBarPlace& place = places[i];
        // The name as far as it fits the column.
        const std::size_t fits = std::size_t(std::max(1.0f, (kBarColumn - 6.0f) / 7.0f));
        const std::string name = b.name.size() > fits ? b.name.substr(0, fits - 1) + "~" : b.name;
        draw->AddText(font, fontSize, ImVec2(float(place.positiveMin.x), frame.origin.y), text,
                      name.c_str());
        bar(b.positive, place.positiveMin, place.positiveMax, false);
        label(place.labelBoxes[0], thresholdText(b.high));
        label(place.labelBoxes[1], thresholdText(b.low));
        if (place.hasNegative) {
            bar(*b.negative, place.negativeMin, place.negativeMax, true);
            label(place.labelBoxes[2], thresholdText(-b.low));
            label(place.labelBoxes[3], thresholdText(-b.high));
        }
    }
}

ViewAnnotations sceneAnnotations(const scene::Scene& scene, const render::OrbitCamera& camera,
                                 AnnotateMode mode)
{
    ViewAnnotations annotations;
    annotations.viewRotation = glm::dmat3(camera.viewFromWorld());
    annotations.cube = mode != AnnotateMode::Off;
    // Asked for by the spec, not by --annotate: a picture of a statistical map needs its scale.
    if (scene.spec.render.colourBar)
        annotations.colourBars = colourBars(scene.overlays, scene.spec.overlays);
    if (mode == AnnotateMode::Off) return annotations;
    annotations.cornerLines = cornerLines(scene, mode == AnnotateMode::Anonymous);
    annotations.legend = tagLegend(scene.tags);
    return annotations;
}

void drawAnnotations(ImDrawList* draw, ImVec2 topLeft, ImVec2 size,
                     const ViewAnnotations& annotations, float scale)
{
    if (annotations.cube)
        drawOrientationCube(draw,
                            ImVec2(topLeft.x + 40.0f * scale, topLeft.y + size.y - 40.0f * scale),
                            18.0f * scale, annotations.viewRotation, scale);
    drawLegend(draw, topLeft, size, annotations.legend, scale);
    if (!annotations.colourBars.empty())
        drawColourBars(
            draw, annotations.colourBars,
            colourBarFrame3D(glm::vec2(topLeft.x, topLeft.y), glm::vec2(size.x, size.y), scale));
    ImFont* font = ImGui::GetFont();
    const float fontSize = kFontPixels * scale;
    float y = topLeft.y + 6.0f * scale;
    for (const std::string& line : annotations.cornerLines) {
        const float width = font->CalcTextSizeA(fontSize, FLT_MAX, 0.0f, line.c_str()).x;
        draw->AddText(font, fontSize, ImVec2(topLeft.x + size.x - width - 8.0f * scale, y),
                      IM_COL32(255, 255, 255, 220), line.c_str());
        y += fontSize;
    }
}

void annotateImage(io::Image& image, const ViewAnnotations& annotations, float scale)
{
    if (image.width <= 0 || image.height <= 0) return;
    const OwnImGuiContext context;
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.LogFilename = nullptr;
    io.DisplaySize = ImVec2(float(image.width), float(image.height));
    io.DeltaTime = 1.0f / 60.0f;
    io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset; // the rasteriser honours it
    // The font rasterised at the size it is drawn, so that text at a multiplier stays sharp.
    ImFontConfig fontConfig;
    fontConfig.SizePixels = kFontPixels * std::max(scale, 1.0f);
    // As AddFontDefault sets them without a config: ProggyClean is a pixel font.
    fontConfig.OversampleH = fontConfig.OversampleV = 1;
    fontConfig.PixelSnapH = true;
    io.Fonts->AddFontDefault(&fontConfig);
    Texture font;
    unsigned char* pixels = nullptr;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &font.width, &font.height);
    font.rgba = pixels;
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(std::uintptr_t(1)));

    ImGui::NewFrame();
    drawAnnotations(ImGui::GetBackgroundDrawList(), ImVec2(0, 0), io.DisplaySize, annotations,
                    scale);
    ImGui::Render();
    const ImDrawData* data = ImGui::GetDrawData();
    for (int n = 0; n < data->CmdListsCount; ++n) {
        const ImDrawList* list = data->CmdLists[n];
        for (const ImDrawCmd& command : list->CmdBuffer) {
            if (command.UserCallback) continue;
            const glm::ivec4 clip(std::max(0, int(std::floor(command.ClipRect.x))),
                                  std::max(0, int(std::floor(command.ClipRect.y))),
                                  std::min(image.width, int(std::ceil(command.ClipRect.z))),
                                  std::min(image.height, int(std::ceil(command.ClipRect.w))));
            for (unsigned i = 0; i + 2 < command.ElemCount; i += 3) {
                const auto vertex = [&](unsigned k) {
                    return unpack(list->VtxBuffer[int(
                        command.VtxOffset + list->IdxBuffer[int(command.IdxOffset + i + k)])]);
                };
                rasterTriangle(image, vertex(0), vertex(1), vertex(2), font, clip);
            }
        }
    }
}

nlohmann::json annotationsJson(const ViewAnnotations& annotations)
{
    nlohmann::json legend = nlohmann::json::array();
    for (const LegendEntry& entry : annotations.legend)
        legend.push_back(
            {{"name", entry.name}, {"colour", {entry.colour.r, entry.colour.g, entry.colour.b}}});
    nlohmann::json bars = nlohmann::json::array();
    for (const ColourBar& bar : annotations.colourBars)
        bars.push_back({{"overlay", bar.name},
                        {"low", bar.low},
                        {"high", bar.high},
                        {"colours", bar.colours},
                        {"negative_colours", bar.negative ? nlohmann::json(bar.negativeColours)
                                                          : nlohmann::json(nullptr)}});
    return {{"corner_text", annotations.cornerLines},
            {"orientation", annotations.cube ? cubeFacesTowardCamera(annotations.viewRotation)
                                             : std::vector<std::string>{}},
            {"legend", legend},
            // A perspective view has no one scale: a bar would be true at one depth only.
            {"scale_bar", false},
            {"colour_bars", bars}};
}

} // namespace volclip::app
