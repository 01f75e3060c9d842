#pragma once

#include "ViewerSession.h"

#include "volclip/gl/GlObject.h"

#include <epoxy/gl.h>
#include <imgui.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace volclip::app {

/// A GL texture showing an RGBA8 picture (row 0 = top) through ImGui::Image.
class PictureTexture {
public:
    void upload(glm::ivec2 size, const void* rgba)
    {
        if (size != size_) {
            texture_ = gl::createTexture(GL_TEXTURE_2D);
            glTextureStorage2D(texture_.id(), 1, GL_RGBA8, size.x, size.y);
            glTextureParameteri(texture_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
            glTextureParameteri(texture_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
            glTextureParameteri(texture_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
            glTextureParameteri(texture_.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
            size_ = size;
        }
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage2D(texture_.id(), 0, 0, 0, size.x, size.y, GL_RGBA, GL_UNSIGNED_BYTE,
                            rgba);
    }
    ImTextureID id() const { return reinterpret_cast<ImTextureID>(std::uintptr_t(texture_.id())); }
    glm::ivec2 size() const { return size_; }
    bool empty() const { return size_.x == 0; }

private:
    gl::Texture texture_;
    glm::ivec2 size_{0};
};

/// What a left click on a slice does: move the crosshair, or place a measurement's point.
enum class SliceTool { Crosshair, Distance, Angle };

/// What the side panel keeps between frames: the choices that are not scene options, text
/// being typed, and requests the viewer carries out after the panel is drawn.
struct PanelState {
    SliceTool tool = SliceTool::Crosshair;
    /// The points of the measurement being placed (world mm), before its last.
    std::vector<glm::dvec3> pendingPoints;
    bool overlayOn = true;   // label overlay on the slices
    bool clipOutline = true; // clip objects' cross-sections on the slices
    /// The clip handles in the 3D view (off: a left drag there always orbits; the slices have
    /// theirs either way).
    bool handles3D = false;
    int screenshotMultiplier = 1;
    std::string lastScreenshot;
    bool screenshotRequested = false;
    std::string windowScreenshot; // a window screenshot to take after this frame
    char presetFile[512] = "";
    char savePresetFile[512] = "volclip-preset.json";
    char shape[256] = "sphere:0,0,0,30";
    ImGuiTextFilter labelFilter;
    std::string message;
    /// The views wait for a series of the DICOM folder listed to be chosen (Viewer).
    bool chooseSeries = false;
    // A value a field refused, and why, shown next to that field (fieldId) until it takes one.
    std::string fieldId;
    std::string fieldMessage;
    // Opacity curve editor.
    int histogramScene = -1;      // the session's sceneVersion() it was made for
    std::vector<float> histogram; // log counts, 0..1
    double curveMaxOpacity = 0.0;
    int draggedPoint = -1;
    /// Where the curve's points were drawn this frame (window pixels; empty when the panel is
    /// closed), and a request to open the panel (the script's mouse-drag tf-point:N).
    std::vector<ImVec2> curvePointsOnScreen;
    bool openTransferFunction = false;
    /// The Data panel opened, and the path field given the keyboard, at the next frame (script
    /// verbs open-panel and focus-path); where the path field and the browser's rows were drawn
    /// (window pixels, centres), for the `layout` verb.
    bool openData = false;
    bool focusPath = false;
    ImVec2 pathFieldOnScreen{-1, -1};
    std::vector<std::pair<std::string, ImVec2>> browserRowsOnScreen;
    // Data panel: the file browser, and the thumbnails of the DICOM listing.
    std::string browseFolder; // empty: the current folder
    char typedPath[1024] = "";
    int browseFilter = 0;       // index into the filters of the browser
    int seenOpenVersion = 0;    // the session's openVersion() the panel last showed itself for
    int thumbnailsVersion = -1; // the session's dicomListingVersion() they were made for
    std::vector<PictureTexture> thumbnails;
    // The browser's folder as last listed (listed again when it or the filter changes).
    std::filesystem::path listedFolder;
    int listedFilter = -1;
    std::vector<std::pair<std::filesystem::path, bool>> listedEntries; // path, is a folder
    /// The Overlay panel's histograms of |value| (log counts, 0..1), by the overlay volume they
    /// were counted from.
    std::map<const void*, std::vector<float>> overlayHistograms;
    bool addingOverlay = false; // "add overlay..." pressed: the Data panel's note says how
    // Movie panel (MoviePanel.cpp).
    /// Keyframes set aside while the movie is a turntable or a sweep, back in keyframes mode.
    std::vector<scene::KeyframeSpec> keptKeyframes;
    float turntableDeg = 360.0f;
    scene::PlaneSweepSpec sweep; ///< the sweep mode's plane; no normal yet: made from the volume
    double scrubS = 0.0;
    char movieFile[512] = "volclip-movie.mp4";
    glm::ivec2 movieSize{0}; ///< 0: the 3D view's size (made even)
    /// The export, as the viewer tells it before each frame, and what the panel asks of it.
    bool movieRunning = false;
    int movieDone = 0;
    int movieFrames = 0;
    std::string movieOutcome; ///< of the last export: "wrote FILE", "cancelled", an error
    bool movieExportRequested = false;
    bool movieCancelRequested = false;
    bool openMovie = false; ///< the Movie panel opened at the next frame (open-panel movie)
};

/// What a movie shows: a turntable, a clip plane sweep or keyframes (the Movie panel's modes).
enum class MovieMode { Turntable, Sweep, Keyframes };
/// The mode the session's movie is in: keyframes when it has any, a sweep when it sweeps a
/// plane, else a turntable.
MovieMode movieModeOf(const scene::MovieSpec& movie);
/// Make the session's movie one of `mode` (the panel's turntable degrees or sweep; the
/// keyframes set aside come back).
void setMovieMode(ViewerSession& session, PanelState& panel, MovieMode mode);
/// The Movie panel: mode, length, keyframes with add and remove, the scrub slider, export with
/// progress and cancel.
void moviePanel(ViewerSession& session, PanelState& panel, glm::ivec2 viewSize);
/// What the Movie panel shows, as JSON (the `movie-state` script verb): the mode, duration, fps,
/// frames, keyframes, and the export (running, frames done, outcome).
nlohmann::json moviePanelState(const ViewerSession& session, const PanelState& panel);
/// The size a movie of the panel is written at: its own, else the 3D view's made even.
glm::ivec2 movieSizeOf(const PanelState& panel, glm::ivec2 viewSize);

/// The Data panel (DataPanel.cpp): what is open, the file browser, a DICOM folder's series.
void dataPanel(ViewerSession& session, PanelState& panel);
/// What the Data panel shows, as JSON (the `panel-state` script verb): the volume, label maps,
/// clip meshes, the overlays (file, maps, thresholds as they apply, opacity, style, clipped) and
/// whether the colour bar is on, the open error, whether the worker is busy, recent files, the
/// DICOM listing.
nlohmann::json dataPanelState(const ViewerSession& session);

/// The side panel (data, transfer function, labels, clip, presets, screenshot) at `origin`.
/// Every change goes through `session`.
void drawPanels(ViewerSession& session, PanelState& panel, ImVec2 origin, ImVec2 size,
                glm::ivec2 viewSize);

} // namespace volclip::app
