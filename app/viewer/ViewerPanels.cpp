#include "ViewerPanels.h"
#include "PanelActions.h"
#include "SliceView.h"
#include "volclip/io/OutputFiles.h"
#include "volclip/scene/Preset.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/render/ClipObject.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

namespace volclip::app {

namespace {

void buildHistogram(const scene::Scene& scene, int sceneVersion, PanelState& panel)
{
    constexpr int kBins = 128;
    std::vector<double> counts(kBins, 0.0);
    // By intensity over the volume's range: integer volumes are stored as they are (ch2 spans
    // 0..255 of the 16-bit range), others spread over it.
    const double low = scene.volume->minValue;
    const double perBin = std::max(scene.volume->maxValue - low, 1e-12) / kBins;
    for (std::uint16_t value : scene.volume->stored) {
        const int bin = int((scene.volume->intensity(value) - low) / perBin);
        counts[std::size_t(std::clamp(bin, 0, kBins - 1))] += 1.0;
    }
    double top = 1.0;
    for (double& c : counts) top = std::max(top, c = std::log1p(c));
    panel.histogram.assign(kBins, 0.0f);
    for (int i = 0; i < kBins; ++i)
        panel.histogram[std::size_t(i)] = float(counts[std::size_t(i)] / top);
    panel.histogramScene = sceneVersion;
    panel.curveMaxOpacity = 0.0;
}

/// The opacity curve over the intensity histogram: drag a point to move it, double-click to add
/// one, right-click a point to remove it.
void opacityCurve(ViewerSession& session, PanelState& panel)
{
    const scene::Scene& scene = session.scene();
    if (panel.histogramScene != session.sceneVersion())
        buildHistogram(scene, session.sceneVersion(), panel);
    std::vector<render::TfPoint> points = scene.tf.points;
    if (points.size() < 2 || scene.tf.mode != render::RenderMode::Composite) {
        ImGui::TextDisabled("(no opacity curve for this transfer function)");
        return;
    }
    const double low = scene.volume->minValue;
    const double high = std::max(scene.volume->maxValue, low + 1e-6);
    if (panel.curveMaxOpacity <= 0.0) {
        for (const render::TfPoint& p : points)
            panel.curveMaxOpacity = std::max(panel.curveMaxOpacity, p.opacity);
        panel.curveMaxOpacity = std::max(panel.curveMaxOpacity * 1.5, 0.01);
    }
    const double maxOpacity = panel.curveMaxOpacity;
    const ImVec2 size(ImGui::GetContentRegionAvail().x, 120.0f);
    const ImVec2 origin = ImGui::GetCursorScreenPos();
    ImGui::InvisibleButton("curve", size,
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight);
    ImDrawList* draw = ImGui::GetWindowDrawList();
    draw->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y),
                        IM_COL32(25, 25, 30, 255));
    const float bar = size.x / float(panel.histogram.size());
    for (std::size_t i = 0; i < panel.histogram.size(); ++i)
        draw->AddRectFilled(
            ImVec2(origin.x + bar * float(i), origin.y + size.y * (1.0f - panel.histogram[i])),
            ImVec2(origin.x + bar * float(i + 1), origin.y + size.y), IM_COL32(90, 90, 100, 255));
    const auto screenOf = [&](const render::TfPoint& p) {
        return ImVec2(origin.x + float((p.value - low) / (high - low)) * size.x,
                      origin.y + size.y * (1.0f - float(std::min(p.opacity / maxOpacity, 1.0))));
    };
    for (std::size_t i = 0; i + 1 < points.size(); ++i)
        draw->AddLine(screenOf(points[i]), screenOf(points[i + 1]), IM_COL32(255, 255, 255, 220),
                      1.5f);
    const ImGuiIO& io = ImGui::GetIO();
    int hovered = -1;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const ImVec2 at = screenOf(points[i]);
        panel.curvePointsOnScreen.push_back(at);
        const glm::dvec3 c = glm::clamp(points[i].colour, 0.0, 1.0);
        draw->AddCircleFilled(at, 5.0f,
                              IM_COL32(int(c.r * 255), int(c.g * 255), int(c.b * 255), 255));
        draw->AddCircle(at, 5.0f, IM_COL32(255, 255, 255, 255));
        if (std::hypot(io.MousePos.x - at.x, io.MousePos.y - at.y) < 7.0f) hovered = int(i);
    }
    const double valueAtMouse = low + double((io.MousePos.x - origin.x) / size.x) * (high - low);
    const double opacityAtMouse =
        std::clamp(double(1.0f - (io.MousePos.y - origin.y) / size.y), 0.0, 1.0) * maxOpacity;
    bool edited = false;
    if (ImGui::IsItemActivated() && ImGui::IsMouseDown(ImGuiMouseButton_Left))
        panel.draggedPoint = hovered;
    if (!ImGui::IsItemActive()) panel.draggedPoint = -1;
    if (panel.draggedPoint >= 0 && panel.draggedPoint < int(points.size()) &&
        (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f)) {
        render::TfPoint& p = points[std::size_t(panel.draggedPoint)];
        // A point stays between its neighbours, so dragging never reorders the curve.
        const double left = panel.draggedPoint > 0
                                ? points[std::size_t(panel.draggedPoint - 1)].value
                                : low - (high - low);
        const double right = panel.draggedPoint + 1 < int(points.size())
                                 ? points[std::size_t(panel.draggedPoint + 1)].value
                                 : high + (high - low);
        p.value = std::clamp(valueAtMouse, left, right);
        p.opacity = opacityAtMouse;
        edited = true;
    }
    if (ImGui::IsItemHovered() && ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left) &&
        hovered < 0) {
        const glm::dvec4 colour = scene.tf.evaluate(valueAtMouse);
        points.push_back({valueAtMouse, glm::dvec3(colour), opacityAtMouse});
        edited = true;
    }
    if (ImGui::IsItemHovered() && ImGui::IsMouseClicked(ImGuiMouseButton_Right) && hovered >= 0 &&
        points.size() > 2) {
        points.erase(points.begin() + hovered);
        edited = true;
    }
    if (edited) attempt(panel, [&] { session.setTfPoints(points); });
    ImGui::TextDisabled("drag points; double-click adds, right-click removes");
}

void transferFunctionPanel(ViewerSession& session, PanelState& panel)
{
    const scene::TransferFunctionSpec& tf = session.spec().tf;
    const std::string current = tf.points ? "(edited)" : nameOf(tf.preset);
    if (ImGui::BeginCombo("preset", current.c_str())) {
        for (const std::string& name : render::transferFunctionPresetNames())
            if (ImGui::Selectable(name.c_str(), name == current))
                attempt(panel, [&] { session.setTfPreset(name); });
        ImGui::EndCombo();
    }
    const render::Window& window = session.window();
    double width = window.high - window.low, level = 0.5 * (window.high + window.low);
    const float speed = float(std::max(width, 1.0) / 200.0);
    bool changed = ImGui::DragScalar("window", ImGuiDataType_Double, &width, speed);
    changed = ImGui::DragScalar("level", ImGuiDataType_Double, &level, speed) || changed;
    if (changed) attempt(panel, [&] { session.setWindow(width, level); });
    opacityCurve(session, panel);
}

void labelsPanel(ViewerSession& session, PanelState& panel)
{
    if (session.labels().empty()) {
        ImGui::TextDisabled("No label map");
        return;
    }
    bool tags = session.tagsOn();
    if (ImGui::Checkbox("tags (own transfer function per label)", &tags))
        attempt(panel, [&] { session.setTagsOn(tags); });
    ImGui::Checkbox("overlay on slices", &panel.overlayOn);
    ImGui::SameLine();
    ImGui::Checkbox("outline", &session.overlayOutline);
    ImGui::SliderFloat("overlay opacity", &session.overlayOpacity, 0.0f, 1.0f);
    panel.labelFilter.Draw("search");
    // The name column as wide as the longest name, never cut: the table scrolls sideways, its
    // columns can be widened, and a row's tooltip holds the full name and volume.
    const ImGuiTableFlags flags = ImGuiTableFlags_ScrollY | ImGuiTableFlags_ScrollX |
                                  ImGuiTableFlags_Resizable | ImGuiTableFlags_RowBg |
                                  ImGuiTableFlags_BordersInnerV;
    if (!ImGui::BeginTable("labels", 7, flags, ImVec2(0, 260))) return;
    float nameWidth = ImGui::CalcTextSize("label").x;
    for (const LabelState& label : session.labels())
        nameWidth =
            std::max(nameWidth,
                     ImGui::CalcTextSize((std::to_string(label.id) + " " + label.name).c_str()).x);
    ImGui::TableSetupScrollFreeze(1, 1);
    ImGui::TableSetupColumn("label", ImGuiTableColumnFlags_WidthFixed, nameWidth + 24.0f);
    for (const char* column : {"show", "tag", "keep", "clip"})
        ImGui::TableSetupColumn(column, ImGuiTableColumnFlags_WidthFixed);
    ImGui::TableSetupColumn("opacity", ImGuiTableColumnFlags_WidthFixed, 60.0f);
    ImGui::TableSetupColumn("mL", ImGuiTableColumnFlags_WidthFixed, 56.0f);
    ImGui::TableHeadersRow();
    std::vector<std::size_t> rows;
    for (std::size_t i = 0; i < session.labels().size(); ++i) {
        const LabelState& label = session.labels()[i];
        const std::string text = std::to_string(label.id) + " " + label.name;
        if (panel.labelFilter.PassFilter(text.c_str())) rows.push_back(i);
    }
    ImGuiListClipper clipper;
    clipper.Begin(int(rows.size()));
    while (clipper.Step())
        for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
            LabelState label = session.labels()[rows[std::size_t(row)]];
            ImGui::PushID(label.id);
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            const ImVec4 colour(label.colour.r / 255.0f, label.colour.g / 255.0f,
                                label.colour.b / 255.0f, 1.0f);
            ImGui::ColorButton("##colour", colour, ImGuiColorEditFlags_NoTooltip, ImVec2(12, 12));
            ImGui::SameLine();
            ImGui::Text("%u %s", unsigned(label.id), label.name.c_str());
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("%u %s\n%.3f mL", unsigned(label.id), label.name.c_str(),
                                  label.millilitres);
            bool edited = false;
            ImGui::TableNextColumn();
            edited = ImGui::Checkbox("##show", &label.shown) || edited;
            ImGui::TableNextColumn();
            edited = ImGui::Checkbox("##tag", &label.tagged) || edited;
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("own transfer function (its colour)");
            ImGui::TableNextColumn();
            edited = ImGui::Checkbox("##keep", &label.keptInCut) || edited;
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("kept while the clip cuts around it");
            ImGui::TableNextColumn();
            bool clips = session.labelClips(label.id);
            if (ImGui::Checkbox("##clip", &clips))
                attempt(panel, [&] { session.setLabelClips(label.id, clips); });
            if (ImGui::IsItemHovered()) ImGui::SetTooltip("use as clip object");
            ImGui::TableNextColumn();
            ImGui::SetNextItemWidth(-1);
            // Each change goes to the session at once (the row is a copy made every frame);
            // the tag builds it asks for coalesce on the worker.
            edited = ImGui::SliderFloat("##opacity", &label.opacity, 0.0f, 4.0f, "%.2f") || edited;
            if (edited) attempt(panel, [&] { session.setLabel(label); });
            ImGui::TableNextColumn();
            ImGui::Text("%.2f", label.millilitres);
            ImGui::PopID();
        }
    ImGui::EndTable();
}

/// The histogram of an overlay's |value| over [0, its largest], log counts scaled to 0..1.
std::vector<float> overlayHistogram(const render::OverlayVolume& volume)
{
    constexpr int kBins = 64;
    std::vector<double> counts(kBins, 0.0);
    const float perBin = std::max(volume.maxAbs, 1e-30f) / float(kBins);
    for (const float value : volume.values) {
        if (!std::isfinite(value)) continue;
        counts[std::size_t(std::clamp(int(std::abs(value) / perBin), 0, kBins - 1))] += 1.0;
    }
    double top = 1.0;
    for (double& c : counts) top = std::max(top, c = std::log1p(c));
    std::vector<float> histogram(kBins);
    for (int i = 0; i < kBins; ++i) histogram[std::size_t(i)] = float(counts[std::size_t(i)] / top);
    return histogram;
}

/// A combo of the built-in colour maps; a colour table file shows as its name and stays
/// unless a built-in one is chosen. True when `name` changed.
bool colourMapCombo(const char* label, std::string& name)
{
    bool changed = false;
    if (ImGui::BeginCombo(label, std::filesystem::path(name).filename().string().c_str())) {
        for (const auto& [value, builtin] : NameTable<render::ColourMapName>::entries)
            if (ImGui::Selectable(builtin, name == builtin) && name != builtin) {
                name = builtin;
                changed = true;
            }
        ImGui::EndCombo();
    }
    return changed;
}

/// One overlay's row of the Overlay panel; false when it was removed (the list changed).
bool overlayRow(ViewerSession& session, PanelState& panel, std::size_t index)
{
    scene::OverlaySpec overlay = session.overlays()[index];
    const std::vector<render::Overlay>& built = session.scene().overlays.overlays;
    const render::OverlayVolume* volume =
        built.size() == session.overlays().size() ? built[index].volume.get() : nullptr;
    ImGui::PushID(int(index));
    ImGui::Text("%zu", index + 1);
    ImGui::SameLine();
    ImGui::TextWrapped("%s", overlay.file.filename().c_str());
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", overlay.file.c_str());
    ImGui::SameLine();
    if (ImGui::SmallButton("remove")) {
        attempt(panel, [&] { session.removeOverlay(index); });
        ImGui::PopID();
        return false;
    }
    bool edited = colourMapCombo("colours", overlay.colours);
    if (!volume || volume->hasNegative)
        edited = colourMapCombo("below 0", overlay.negativeColours) || edited;
    auto [low, high] = session.overlayThresholds(index);
    if (volume) {
        std::vector<float>& histogram = panel.overlayHistograms[volume];
        if (histogram.empty()) histogram = overlayHistogram(*volume);
        const float top = std::max(volume->maxAbs, 1e-30f);
        ImGui::PlotHistogram("##|value|", histogram.data(), int(histogram.size()), 0, nullptr, 0.0f,
                             1.0f, ImVec2(ImGui::CalcItemWidth(), 50.0f));
        // The thresholds over the histogram: below `low` is transparent.
        const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
        ImDrawList* draw = ImGui::GetWindowDrawList();
        for (const float threshold : {low, high}) {
            const float x = a.x + (b.x - a.x) * std::clamp(threshold / top, 0.0f, 1.0f);
            draw->AddLine(ImVec2(x, a.y), ImVec2(x, b.y), IM_COL32(255, 220, 0, 255), 1.5f);
        }
        ImGui::SameLine();
        ImGui::TextDisabled("|value|");
        const float speed = top / 500.0f;
        bool moved = ImGui::DragFloat("low", &low, speed, 0.0f, top, "%.3g");
        moved = ImGui::DragFloat("high", &high, speed, 0.0f, top, "%.3g") || moved;
        if (moved) {
            // Dragging one past the other takes the other along.
            if (ImGui::IsItemEdited()) low = std::min(low, high);
            high = std::max(low, high);
            overlay.low = low;
            overlay.high = high;
            edited = true;
        }
    } else {
        ImGui::TextDisabled("(reading the overlay)");
    }
    edited = ImGui::SliderFloat("opacity", &overlay.opacity, 0.0f, 1.0f, "%.2f") || edited;
    int onTop = overlay.mode == render::OverlayMode::OnTop ? 1 : 0;
    bool styled = ImGui::RadioButton("blend", &onTop, 0);
    ImGui::SameLine();
    styled = ImGui::RadioButton("on top", &onTop, 1) || styled;
    if (styled) {
        overlay.mode = onTop ? render::OverlayMode::OnTop : render::OverlayMode::Blend;
        edited = true;
    }
    ImGui::SameLine();
    edited = ImGui::Checkbox("clipped", &overlay.clipped) || edited;
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("clip objects cut it as they cut the anatomy");
    if (edited)
        attemptField(panel, "overlay", [&] { session.setOverlay(index, std::move(overlay)); });
    ImGui::PopID();
    ImGui::Separator();
    return true;
}

void overlayPanel(ViewerSession& session, PanelState& panel)
{
    if (session.overlays().empty()) ImGui::TextDisabled("No overlay");
    for (std::size_t i = 0; i < session.overlays().size(); ++i)
        if (!overlayRow(session, panel, i)) break;
    fieldNote(panel, "overlay");
    ImGui::BeginDisabled(int(session.overlays().size()) >= render::kMaxOverlays);
    if (ImGui::Button("add overlay...")) {
        // Through the Data panel's path field and browser: choose the file, then "overlay".
        panel.openData = true;
        panel.focusPath = true;
        panel.addingOverlay = true;
    }
    ImGui::EndDisabled();
    if (panel.addingOverlay)
        ImGui::TextDisabled("choose the file in the Data panel, then \"as: overlay\"");
    bool bar = session.colourBar();
    if (ImGui::Checkbox("colour bar in 3D and screenshots", &bar)) session.setColourBar(bar);
    // Forget the histograms of overlays no longer open.
    if (panel.overlayHistograms.size() > std::size_t(2 * render::kMaxOverlays))
        panel.overlayHistograms.clear();
}

std::string describe(const scene::ClipObjectSpec& object)
{
    if (object.source == scene::ClipSource::Mesh) return "mesh " + object.mesh.filename().string();
    if (object.source == scene::ClipSource::Shape) return object.shape.text();
    return object.describe();
}

void clipPanel(ViewerSession& session, PanelState& panel)
{
    bool enabled = session.clipEnabled();
    if (ImGui::Checkbox("clipping", &enabled)) session.setClipEnabled(enabled);
    const scene::ClipSpec& clip = session.spec().clip;
    if (ImGui::BeginCombo("technique", nameOf(clip.technique))) {
        for (const auto& [technique, name] : NameTable<render::ClipTechnique>::entries)
            if (ImGui::Selectable(name, technique == clip.technique))
                attempt(panel, [&, technique = technique] { session.setTechnique(technique); });
        ImGui::EndCombo();
    }
    int probe = clip.mode == render::ClipMode::Probe ? 1 : 0;
    bool modeChanged = ImGui::RadioButton("cut", &probe, 0);
    ImGui::SameLine();
    modeChanged = ImGui::RadioButton("probe", &probe, 1) || modeChanged;
    if (modeChanged)
        attempt(panel,
                [&] { session.setMode(probe ? render::ClipMode::Probe : render::ClipMode::Cut); });
    bool shading = clip.surfaceShading;
    bool overlay = clip.overlay != scene::OverlayStyle::Off;
    bool surfaceChanged = ImGui::Checkbox("shade clip surface", &shading);
    ImGui::SameLine();
    surfaceChanged = ImGui::Checkbox("show clip surface", &overlay) || surfaceChanged;
    if (surfaceChanged) attempt(panel, [&] { session.setClipSurface(shading, overlay); });
    ImGui::Checkbox("cross-section on slices", &panel.clipOutline);
    ImGui::SameLine();
    ImGui::Checkbox("handles in 3D", &panel.handles3D);

    glm::dvec3 translate = session.clipTranslate();
    glm::dvec3 rotate = session.clipRotate();
    double scale = clip.scale;
    if (ImGui::DragScalarN("move mm", ImGuiDataType_Double, &translate.x, 3, 0.5f))
        attempt(panel, [&] { session.setClipTranslate(translate); });
    if (ImGui::DragScalarN("turn deg", ImGuiDataType_Double, &rotate.x, 3, 0.5f))
        attempt(panel, [&] { session.setClipRotate(rotate); });
    // Dragged within 0.05..10; a typed value (Ctrl+click) the session checks (1e-3..1e3).
    const double minScale = 0.05, maxScale = 10.0;
    if (ImGui::DragScalar("scale", ImGuiDataType_Double, &scale, 0.01f, &minScale, &maxScale))
        attemptField(panel, "scale", [&] { session.setClipScale(scale); });
    fieldNote(panel, "scale");
    ImGui::TextDisabled("Ctrl + left drag in the 3D view moves the clip");

    ImGui::Separator();
    ImGui::Text("Clip objects (CSG, in order)");
    std::vector<scene::ClipObjectSpec> objects = session.clipObjects();
    bool edited = false;
    const auto& operations = NameTable<render::ClipOperation>::entries;
    std::array<const char*, NameTable<render::ClipOperation>::entries.size()> operationNames{};
    for (std::size_t o = 0; o < operations.size(); ++o) operationNames[o] = operations[o].name;
    for (std::size_t i = 0; i < objects.size(); ++i) {
        ImGui::PushID(int(i));
        if (i > 0) {
            int op = int(objects[i].operation);
            ImGui::SetNextItemWidth(110);
            if (ImGui::Combo("##op", &op, operationNames.data(), int(operations.size()))) {
                objects[i].operation = operations[std::size_t(op)].value;
                edited = true;
            }
            ImGui::SameLine();
        }
        std::string text = describe(objects[i]);
        if (objects[i].source == scene::ClipSource::Labels) {
            char volume[32];
            std::snprintf(volume, sizeof volume, " (%.2f mL)",
                          session.labelsMillilitres(objects[i].labels));
            text += volume;
        }
        ImGui::TextWrapped("%s", text.c_str());
        ImGui::SameLine();
        if (ImGui::SmallButton("remove")) {
            objects.erase(objects.begin() + std::ptrdiff_t(i));
            edited = true;
            ImGui::PopID();
            break;
        }
        ImGui::PopID();
    }
    // A box around the tagged labels (or those that clip), 5 mm beyond them.
    if (ImGui::Button("add box around tagged labels")) {
        attempt(panel, [&] {
            std::vector<std::uint16_t> ids;
            for (const LabelState& label : session.labels())
                if (label.tagged || session.labelClips(label.id)) ids.push_back(label.id);
            session.addBoxAroundLabels(ids, 5.0);
        });
    }
    ImGui::InputText("shape", panel.shape, sizeof panel.shape);
    ImGui::SameLine();
    if (ImGui::Button("add")) {
        attempt(panel, [&] {
            objects.push_back(
                scene::ClipObjectSpec::ofShape(segmentation::Shape::parse(panel.shape, "shape")));
            session.setClipObjects(objects);
        });
    }
    if (edited) attempt(panel, [&] { session.setClipObjects(objects); });
}

void presetsPanel(ViewerSession& session, PanelState& panel)
{
    for (const std::string& name : scene::shippedPresetNames())
        if (ImGui::Button(name.c_str(), ImVec2(-1, 0)))
            attempt(panel, [&] { session.loadPreset(name); });
    ImGui::InputText("file##load", panel.presetFile, sizeof panel.presetFile);
    ImGui::SameLine();
    if (ImGui::Button("load")) attempt(panel, [&] { session.loadPreset(panel.presetFile); });
    ImGui::InputText("file##save", panel.savePresetFile, sizeof panel.savePresetFile);
    ImGui::SameLine();
    if (ImGui::Button("save"))
        attempt(panel, [&] {
            io::checkOutputPath(panel.savePresetFile, {".json"}, "preset");
            session.savePreset(panel.savePresetFile);
            panel.message = std::string("saved ") + panel.savePresetFile;
        });
}

void screenshotPanel(PanelState& panel, glm::ivec2 viewSize)
{
    // A typed value (Ctrl+click) outside 1..8 is refused, not clamped without a word.
    int multiplier = panel.screenshotMultiplier;
    if (ImGui::SliderInt("resolution x", &multiplier, 1, 8))
        attemptField(panel, "multiplier", [&] {
            if (multiplier < 1 || multiplier > 8)
                throw Error("resolution x " + std::to_string(multiplier) + ": expected 1 to 8");
            panel.screenshotMultiplier = multiplier;
        });
    fieldNote(panel, "multiplier");
    ImGui::Text("%d x %d pixels", viewSize.x * panel.screenshotMultiplier,
                viewSize.y * panel.screenshotMultiplier);
    if (ImGui::Button("save screenshot (S)")) panel.screenshotRequested = true;
    if (!panel.lastScreenshot.empty())
        ImGui::TextWrapped("%s (+ .json)", panel.lastScreenshot.c_str());
}

void measurementsPanel(ViewerSession& session, PanelState& panel)
{
    int tool = int(panel.tool);
    bool changed = ImGui::RadioButton("crosshair", &tool, int(SliceTool::Crosshair));
    ImGui::SameLine();
    changed = ImGui::RadioButton("distance", &tool, int(SliceTool::Distance)) || changed;
    ImGui::SameLine();
    changed = ImGui::RadioButton("angle", &tool, int(SliceTool::Angle)) || changed;
    if (changed) {
        panel.tool = SliceTool(tool);
        panel.pendingPoints.clear();
    }
    if (panel.tool != SliceTool::Crosshair)
        ImGui::TextDisabled(panel.tool == SliceTool::Distance
                                ? "click two points on a slice"
                                : "click three points on a slice, the angle's corner second");
    const std::vector<scene::MeasurementSpec>& measurements = session.measurements();
    for (std::size_t i = 0; i < measurements.size(); ++i) {
        ImGui::PushID(int(i));
        const scene::MeasurementSpec& m = measurements[i];
        ImGui::Text("%zu  %s %.1f %s", i + 1, nameOf(m.kind), m.value(),
                    m.kind == scene::MeasurementKind::Distance ? "mm" : "deg");
        ImGui::SameLine();
        if (ImGui::SmallButton("delete")) {
            attempt(panel, [&] { session.removeMeasurement(i); });
            ImGui::PopID();
            break;
        }
        ImGui::PopID();
    }
}

void slicesPanel(ViewerSession& session, PanelState& panel)
{
    // The slices' window: typed, or a preset; a right drag on a slice sets it too.
    const render::Window& window = session.sliceWindow;
    double width = window.high - window.low, level = 0.5 * (window.high + window.low);
    ImGui::SetNextItemWidth(90);
    bool typed = ImGui::InputDouble("W##slices", &width, 0.0, 0.0, "%.6g",
                                    ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(90);
    typed = ImGui::InputDouble("L##slices", &level, 0.0, 0.0, "%.6g",
                               ImGuiInputTextFlags_EnterReturnsTrue) ||
            typed;
    if (typed)
        attemptField(panel, "slice-window", [&] {
            if (!(width > 0.0) || !std::isfinite(width) || !std::isfinite(level))
                throw Error("slice window: the width must be above 0");
            session.sliceWindow = render::Window::fromWidthLevel(width, level);
        });
    fieldNote(panel, "slice-window");
    for (const char* preset : {"auto", "mr-brain", "full"}) {
        ImGui::SameLine();
        if (ImGui::SmallButton(preset))
            attemptField(panel, "slice-window", [&] { session.setSliceWindowPreset(preset); });
    }
    // The layout of the views (L cycles them; a double click makes a view the large one).
    int layout = int(session.layout);
    const std::vector<std::string>& layouts = viewLayoutNames();
    for (std::size_t i = 0; i < layouts.size(); ++i) {
        if (i) ImGui::SameLine();
        if (ImGui::RadioButton(layouts[i].c_str(), &layout, int(i)))
            session.layout = ViewLayout(layout);
    }
    // The crosshair's readout (the cursor's, over a slice, is at the 3D view's foot).
    const scene::Scene& scene = session.scene();
    ImGui::TextWrapped("crosshair %s",
                       readoutText(readPoint(scene, session.crosshairWorld)).c_str());
}

void viewPanel(ViewerSession& session)
{
    const auto& names = standardViewNames();
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (i % 3) ImGui::SameLine();
        if (ImGui::Button(names[i].c_str(), ImVec2(100, 0)))
            session.showStandardView(StandardView(i));
    }
    if (ImGui::Button("reset (R)")) session.resetCamera();
    ImGui::SameLine();
    ImGui::BeginDisabled(session.undoSteps() == 0);
    if (ImGui::Button("undo (Ctrl+Z)")) session.undo();
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(session.redoSteps() == 0);
    if (ImGui::Button("redo (Ctrl+Y)")) session.redo();
    ImGui::EndDisabled();
    ImGui::TextDisabled("left drag orbits, Shift/middle drag pans, right drag or wheel zooms");
}

} // namespace

void drawPanels(ViewerSession& session, PanelState& panel, ImVec2 origin, ImVec2 size,
                glm::ivec2 viewSize)
{
    ImGui::SetNextWindowPos(origin);
    ImGui::SetNextWindowSize(size);
    ImGui::Begin("volclip", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
    if (!panel.message.empty())
        ImGui::TextColored(ImVec4(1.0f, 0.5f, 0.4f, 1.0f), "%s", oneLine(panel.message).c_str());
    // Opening data shows what opened, or why it did not.
    if (panel.seenOpenVersion != session.openVersion()) {
        ImGui::SetNextItemOpen(true);
        panel.seenOpenVersion = session.openVersion();
    }
    if (panel.openData) ImGui::SetNextItemOpen(true);
    panel.openData = false;
    panel.pathFieldOnScreen = ImVec2(-1, -1);
    panel.browserRowsOnScreen.clear();
    if (ImGui::CollapsingHeader("Data")) dataPanel(session, panel);
    if (ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) viewPanel(session);
    // Closed at first: the panels below stay where they were.
    if (ImGui::CollapsingHeader("Slices")) slicesPanel(session, panel);
    if (panel.openTransferFunction) ImGui::SetNextItemOpen(true);
    panel.openTransferFunction = false;
    panel.curvePointsOnScreen.clear();
    if (ImGui::CollapsingHeader("Transfer function")) transferFunctionPanel(session, panel);
    if (ImGui::CollapsingHeader("Labels", ImGuiTreeNodeFlags_DefaultOpen))
        labelsPanel(session, panel);
    if (ImGui::CollapsingHeader("Clip", ImGuiTreeNodeFlags_DefaultOpen)) clipPanel(session, panel);
    if (ImGui::CollapsingHeader("Overlays", session.overlays().empty()
                                                ? ImGuiTreeNodeFlags_None
                                                : ImGuiTreeNodeFlags_DefaultOpen))
        overlayPanel(session, panel);
    if (ImGui::CollapsingHeader("Measurements", ImGuiTreeNodeFlags_DefaultOpen))
        measurementsPanel(session, panel);
    if (ImGui::CollapsingHeader("Presets")) presetsPanel(session, panel);
    if (ImGui::CollapsingHeader("Screenshot", ImGuiTreeNodeFlags_DefaultOpen))
        screenshotPanel(panel, viewSize);
    if (panel.openMovie) ImGui::SetNextItemOpen(true);
    panel.openMovie = false;
    if (ImGui::CollapsingHeader("Movie")) moviePanel(session, panel, viewSize);
    ImGui::End();
}

} // namespace volclip::app
