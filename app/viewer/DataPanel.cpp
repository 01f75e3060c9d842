// The Data panel: what is open, a file browser (folders, files by kind, recent files, a path
// typed by hand), and the series of a DICOM folder with their thumbnails.

#include "ViewerPanels.h"

#include "volclip/core/Message.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <optional>
#include <system_error>

namespace fs = std::filesystem;

namespace volclip::app {

namespace {

struct BrowserFilter {
    const char* name;
    std::vector<const char*> endings; // empty: every file
};

const std::array<BrowserFilter, 4>& browserFilters()
{
    static const std::array<BrowserFilter, 4> filters{{
        {"all files", {}},
        {"images and label maps",
         {".nii", ".nii.gz", ".hdr", ".hdr.gz", ".nrrd", ".nhdr", ".mha", ".mhd", ".mgh", ".mgz",
          ".mgh.gz", ".dcm"}},
        {"meshes", {".stl", ".obj", ".ply", ".off"}},
        {"presets", {".json"}},
    }};
    return filters;
}

bool passes(const BrowserFilter& filter, const fs::path& path)
{
    if (filter.endings.empty()) return true;
    std::string name = path.filename().string();
    for (char& c : name) c = char(std::tolower(static_cast<unsigned char>(c)));
    return std::any_of(filter.endings.begin(), filter.endings.end(), [&](const char* end) {
        const std::size_t n = std::char_traits<char>::length(end);
        return name.size() >= n && name.compare(name.size() - n, n, end) == 0;
    });
}

/// The folder's entries (path, is a folder), folders first, by name; hidden ones left out.
/// Listed when the folder or the filter changes, not every frame (a DICOM folder holds
/// thousands of files).
const std::vector<std::pair<fs::path, bool>>& browserEntries(PanelState& panel,
                                                             const fs::path& folder, bool refresh)
{
    auto& entries = panel.listedEntries;
    if (!refresh && folder == panel.listedFolder && panel.browseFilter == panel.listedFilter)
        return entries;
    panel.listedFolder = folder;
    panel.listedFilter = panel.browseFilter;
    entries.clear();
    std::error_code error;
    fs::directory_iterator it(folder, error);
    for (; !error && it != fs::directory_iterator(); it.increment(error)) {
        const fs::path& path = it->path();
        if (path.filename().string().rfind('.', 0) == 0) continue;
        std::error_code typeError;
        const bool isFolder = it->is_directory(typeError);
        if (isFolder || passes(browserFilters()[std::size_t(panel.browseFilter)], path))
            entries.emplace_back(path, isFolder);
    }
    std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) {
        return a.second != b.second ? a.second : a.first.filename() < b.first.filename();
    });
    return entries;
}

void loadedData(const ViewerSession& session)
{
    const scene::Scene& scene = session.scene();
    const io::Grid& grid = scene.volume->grid;
    const glm::dvec3 spacing = grid.spacingMm();
    ImGui::TextWrapped("Volume: %s%s%s", scene.volumeName.c_str(),
                       session.spec().series.empty() ? "" : ", series ",
                       session.spec().series.c_str());
    ImGui::Text("Dims %d x %d x %d", grid.dims.x, grid.dims.y, grid.dims.z);
    ImGui::Text("Spacing %.3g x %.3g x %.3g mm", spacing.x, spacing.y, spacing.z);
    ImGui::Text("Range %.6g .. %.6g", scene.volume->minValue, scene.volume->maxValue);
    const std::vector<fs::path> labelMaps = session.labelMapFiles();
    if (labelMaps.empty()) {
        ImGui::TextDisabled("No label map: drop one, or open one below");
    } else {
        for (const fs::path& file : labelMaps) ImGui::TextWrapped("Labels: %s", file.c_str());
        ImGui::Text("%zu labels%s", session.labels().size(),
                    scene.labelTable ? ", with a label table" : "");
    }
    for (const scene::ClipObjectSpec& object : session.clipObjects())
        if (object.source == scene::ClipSource::Mesh)
            ImGui::TextWrapped("Clip mesh: %s", object.mesh.c_str());
}

void openBox(ViewerSession& session, PanelState& panel)
{
    ImGui::SetNextItemWidth(-60);
    if (panel.focusPath) ImGui::SetKeyboardFocusHere();
    panel.focusPath = false;
    const bool entered = ImGui::InputText("##path", panel.typedPath, sizeof panel.typedPath,
                                          ImGuiInputTextFlags_EnterReturnsTrue);
    {
        const ImVec2 low = ImGui::GetItemRectMin(), high = ImGui::GetItemRectMax();
        panel.pathFieldOnScreen = ImVec2(0.5f * (low.x + high.x), 0.5f * (low.y + high.y));
    }
    ImGui::SameLine();
    const fs::path typed = panel.typedPath;
    if ((ImGui::Button("open") || entered) && !typed.empty()) session.open({typed});
    ImGui::TextDisabled("as:");
    for (const DataKind kind : {DataKind::Volume, DataKind::LabelMap, DataKind::Mesh}) {
        ImGui::SameLine();
        if (ImGui::SmallButton(dataKindName(kind)) && !typed.empty()) session.openAs(typed, kind);
    }
    // An overlay is the volume's, on a grid of its own: added to the scene, never a new one.
    ImGui::SameLine();
    if (ImGui::SmallButton("overlay") && !typed.empty()) {
        try {
            session.addOverlay(typed);
            panel.message.clear();
            panel.addingOverlay = false;
        } catch (const Error& e) {
            panel.message = e.what();
        }
    }
}

void browser(ViewerSession& session, PanelState& panel)
{
    std::error_code error;
    const fs::path folder =
        panel.browseFolder.empty() ? fs::current_path(error) : fs::path(panel.browseFolder);
    ImGui::TextWrapped("%s", folder.c_str());
    if (ImGui::SmallButton("up")) panel.browseFolder = folder.parent_path().string();
    ImGui::SameLine();
    const bool refresh = ImGui::SmallButton("refresh");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1);
    const auto& filters = browserFilters();
    if (ImGui::BeginCombo("##filter", filters[std::size_t(panel.browseFilter)].name)) {
        for (std::size_t i = 0; i < filters.size(); ++i)
            if (ImGui::Selectable(filters[i].name, int(i) == panel.browseFilter))
                panel.browseFilter = int(i);
        ImGui::EndCombo();
    }
    ImGui::BeginChild("files", ImVec2(0, 150), true);
    // A folder is entered and a file opens by a double-click, by Enter on the selected entry,
    // or by the arrow beside a folder; Backspace goes up. "open" opens a selected (DICOM)
    // folder as data.
    const auto enterOrOpen = [&](const fs::path& path, bool isFolder) {
        if (isFolder)
            panel.browseFolder = path.string();
        else
            session.open({path});
    };
    std::optional<std::pair<fs::path, bool>> chosen;
    std::optional<std::pair<fs::path, bool>> selectedEntry;
    int row = 0;
    for (const auto& [path, isFolder] : browserEntries(panel, folder, refresh)) {
        const std::string name = path.filename().string() + (isFolder ? "/" : "");
        const bool selected = path.string() == panel.typedPath;
        if (selected) selectedEntry = {path, isFolder};
        ImGui::PushID(row++);
        const float arrow = isFolder ? ImGui::GetFrameHeight() : 0.0f;
        if (ImGui::Selectable(name.c_str(), selected, ImGuiSelectableFlags_AllowDoubleClick,
                              ImVec2(ImGui::GetContentRegionAvail().x - arrow, 0))) {
            std::snprintf(panel.typedPath, sizeof panel.typedPath, "%s", path.c_str());
            if (ImGui::IsMouseDoubleClicked(ImGuiMouseButton_Left)) chosen = {path, isFolder};
        }
        if (ImGui::IsItemVisible()) {
            const ImVec2 low = ImGui::GetItemRectMin(), high = ImGui::GetItemRectMax();
            panel.browserRowsOnScreen.emplace_back(
                name, ImVec2(0.5f * (low.x + high.x), 0.5f * (low.y + high.y)));
        }
        if (isFolder) {
            ImGui::SameLine();
            if (ImGui::ArrowButton("enter", ImGuiDir_Right)) chosen = {path, true};
        }
        ImGui::PopID();
    }
    const ImGuiIO& io = ImGui::GetIO();
    if (ImGui::IsWindowFocused() && !io.WantTextInput) {
        if (selectedEntry && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Enter), false))
            chosen = selectedEntry;
        if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Backspace), false))
            panel.browseFolder = folder.parent_path().string();
    }
    if (chosen) enterOrOpen(chosen->first, chosen->second);
    ImGui::EndChild();
    if (!session.recentFiles().empty() && ImGui::TreeNode("recent files")) {
        for (const fs::path& path : session.recentFiles())
            if (ImGui::Selectable(path.c_str())) session.open({path});
        ImGui::TreePop();
    }
}

void dicomSeriesList(ViewerSession& session, PanelState& panel)
{
    const ViewerSession::DicomListing* listing = session.dicomListing();
    if (!listing) return;
    if (panel.thumbnailsVersion != session.dicomListingVersion()) {
        panel.thumbnails.clear();
        panel.thumbnails.resize(listing->thumbnails.size());
        for (std::size_t i = 0; i < listing->thumbnails.size(); ++i) {
            const io::Image& picture = listing->thumbnails[i];
            if (picture.width > 0)
                panel.thumbnails[i].upload({picture.width, picture.height}, picture.rgba.data());
        }
        panel.thumbnailsVersion = session.dicomListingVersion();
    }
    ImGui::Separator();
    ImGui::TextWrapped("DICOM: %s", listing->folder.c_str());
    std::string patient, study;
    bool firstOfPatient = true;
    for (std::size_t i = 0; i < listing->series.size(); ++i) {
        const io::DicomSeries& series = listing->series[i];
        const std::string patientKey = series.patientName + "\x1f" + series.patientId;
        if (i == 0 || patientKey != patient) {
            patient = patientKey;
            firstOfPatient = true;
            ImGui::Text("%s (ID %s)",
                        series.patientName.empty() ? "(no name)" : series.patientName.c_str(),
                        series.patientId.empty() ? "none" : series.patientId.c_str());
        }
        if (firstOfPatient || series.studyUid != study) {
            study = series.studyUid;
            firstOfPatient = false;
            const std::string& date = series.studyDate;
            const std::string shownDate =
                date.size() == 8
                    ? date.substr(0, 4) + "-" + date.substr(4, 2) + "-" + date.substr(6)
                    : (date.empty() ? std::string("(no date)") : date);
            ImGui::Text("  %s %s", shownDate.c_str(),
                        series.studyDescription.empty()
                            ? "(no description)"
                            : ("\"" + series.studyDescription + "\"").c_str());
        }
        ImGui::PushID(int(i));
        ImGui::Indent(16.0f);
        const PictureTexture& thumbnail = panel.thumbnails[i];
        if (!thumbnail.empty()) {
            const glm::vec2 size = glm::vec2(thumbnail.size()) * (48.0f / 96.0f);
            ImGui::Image(thumbnail.id(), ImVec2(size.x, size.y));
            ImGui::SameLine();
        }
        char line[512];
        std::snprintf(line, sizeof line, "%d: %s \"%s\", %d slices, %dx%d", series.number,
                      series.modality.c_str(), series.description.c_str(), series.slices,
                      series.columns, series.rows);
        if (series.notVolume.empty()) {
            if (ImGui::Selectable(line)) session.openSeries(series.number);
        } else {
            ImGui::TextDisabled("%s: not one volume (%s)", line, series.notVolume.c_str());
        }
        ImGui::Unindent(16.0f);
        ImGui::PopID();
    }
    if (!listing->unreadable.empty()) {
        const std::string heading = std::to_string(listing->unreadable.size()) +
                                    (listing->unreadable.size() == 1 ? " file" : " files") +
                                    " could not be read###unreadable";
        if (ImGui::TreeNode(heading.c_str())) {
            for (const io::UnreadableDicomFile& file : listing->unreadable)
                ImGui::TextWrapped("%s", oneLine(file.message).c_str());
            ImGui::TreePop();
        }
    }
    if (!listing->stopped.empty()) ImGui::TextWrapped("%s", oneLine(listing->stopped).c_str());
}

} // namespace

void dataPanel(ViewerSession& session, PanelState& panel)
{
    if (panel.chooseSeries)
        ImGui::TextWrapped("No series open: choose one of the folder below.");
    else
        loadedData(session);
    if (!session.openError().empty()) {
        ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(1.0f, 0.45f, 0.4f, 1.0f));
        ImGui::TextWrapped("%s", oneLine(session.openError()).c_str());
        ImGui::PopStyleColor();
    }
    ImGui::Separator();
    ImGui::TextDisabled("Open (or drop files and folders on the window)");
    openBox(session, panel);
    browser(session, panel);
    dicomSeriesList(session, panel);
}

nlohmann::json dataPanelState(const ViewerSession& session)
{
    const scene::Scene& scene = session.scene();
    nlohmann::json state;
    state["volume"] = scene.volumeName;
    state["series"] = session.spec().series;
    const glm::ivec3 dims = scene.volume->grid.dims;
    state["dims"] = {dims.x, dims.y, dims.z};
    state["range"] = {scene.volume->minValue, scene.volume->maxValue};
    state["label_maps"] = nlohmann::json::array();
    for (const fs::path& file : session.labelMapFiles())
        state["label_maps"].push_back(file.string());
    state["labels"] = session.labels().size();
    state["label_volumes"] = nlohmann::json::array();
    for (const LabelState& label : session.labels())
        state["label_volumes"].push_back(
            {{"id", label.id}, {"name", label.name}, {"ml", label.millilitres}});
    state["clip_objects"] = nlohmann::json::array();
    for (const scene::ClipObjectSpec& object : session.clipObjects())
        state["clip_objects"].push_back(object.describe());
    state["overlays"] = nlohmann::json::array();
    for (std::size_t i = 0; i < session.overlays().size(); ++i) {
        const scene::OverlaySpec& overlay = session.overlays()[i];
        const auto [low, high] = session.overlayThresholds(i);
        state["overlays"].push_back({{"file", overlay.file.string()},
                                     {"colours", overlay.colours},
                                     {"negative_colours", overlay.negativeColours},
                                     {"low", low},
                                     {"high", high},
                                     {"opacity", overlay.opacity},
                                     {"style", nameOf(overlay.mode)},
                                     {"clipped", overlay.clipped}});
    }
    state["colour_bar"] = session.colourBar();
    state["error"] = session.openError();
    state["busy"] = session.busy();
    state["recent"] = nlohmann::json::array();
    for (const fs::path& file : session.recentFiles()) state["recent"].push_back(file.string());
    if (const ViewerSession::DicomListing* listing = session.dicomListing()) {
        nlohmann::json& dicom = state["dicom"];
        dicom["folder"] = listing->folder.string();
        dicom["series"] = nlohmann::json::array();
        for (std::size_t i = 0; i < listing->series.size(); ++i) {
            const io::DicomSeries& series = listing->series[i];
            const io::Image& thumbnail = listing->thumbnails[i];
            dicom["series"].push_back({{"number", series.number},
                                       {"patient", series.patientName},
                                       {"study", series.studyDescription},
                                       {"description", series.description},
                                       {"modality", series.modality},
                                       {"slices", series.slices},
                                       {"size", {series.columns, series.rows}},
                                       {"not_volume", series.notVolume},
                                       {"thumbnail", {thumbnail.width, thumbnail.height}}});
        }
        dicom["unreadable"] = nlohmann::json::array();
        for (const io::UnreadableDicomFile& file : listing->unreadable)
            dicom["unreadable"].push_back(
                {{"file", file.file.string()}, {"message", oneLine(file.message)}});
        dicom["stopped"] = listing->stopped;
    }
    return state;
}

} // namespace volclip::app
