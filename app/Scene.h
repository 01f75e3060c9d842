#pragma once

#include "ClipSetup.h"
#include "FadeSetup.h"
#include "TagSetup.h"
#include "TfChoice.h"

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Camera.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/TransferFunction.h"

#include <CLI/CLI.hpp>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace volclip::render {
class RayCaster;
}

namespace volclip::app {

/// The scene flags that `render`, `view` and `bench` share (CLI.md), clipping included.
struct SceneOptions {
    std::string presetPath; // the --preset file laid under the flags, if any
    std::string volumePath; // empty: the demo volume
    std::optional<int> frame; // --frame: of a 4D volume, this frame (default 0, with a warning)
    std::string series; // --series: of a DICOM folder with several series, "N" (from 1) or a UID
    /// --tf, --window, --level; a preset may give control points instead.
    TfChoice tf;
    std::string size = "512x512";
    double azimuthDeg = 0.0;
    double elevationDeg = 0.0;
    double zoom = 1.0;
    float stepVoxels = 0.5f;
    std::string shading; // "on", "off", or empty: the transfer function preset's choice
    std::string background = "0,0,0";
    std::string viewUp = "0,0,1";
    std::string target; // --camera-target X,Y,Z (world mm); empty: the volume's centre
    ClipOptions clip;
    TagOptions tags;
    FadeOptions fade;
};

/// The scene flags, `--preset` first: CLI11 runs option callbacks in the order the options were
/// added, so the preset is laid over the defaults and the other flags given then override it.
void addSceneOptions(CLI::App& command, SceneOptions& options);

/// A volume ready to render, with the transfer function, camera and settings the flags ask for.
struct Scene {
    io::Volume volume;
    std::string volumeName; // the file, or "phantom"
    render::TransferFunction tf;
    render::Window window;
    render::OrbitCamera camera;
    render::RenderSettings settings;
    render::ClipSet clips;
    render::TagSet tags;
    render::FadeField fade;
    /// The label map of --labels and its table (--label-table, or the one beside the map), when
    /// --labels is given: for the viewer's slices and label list.
    std::shared_ptr<const io::LabelMap> labelMap;
    std::optional<io::LabelTable> labelTable;
};

/// The most voxels along an axis of a volume the renderers take: GL_MAX_3D_TEXTURE_SIZE is at
/// least this on every OpenGL 4.5 GPU (llvmpipe's is this; NVIDIA's 16384). A fixed limit, not
/// this GPU's, so that a scene renders alike everywhere.
inline constexpr int kMaxVolumeSide = 2048;

/// Load the volume (or the demo volume) and resolve the flags; a volume longer than
/// kMaxVolumeSide along an axis is downsampled to fit, with a warning. Throws Error on bad input.
Scene loadScene(const SceneOptions& options);

/// Give the ray caster the scene's transfer function, clip objects, tags and fade field.
void uploadScene(render::RayCaster& rayCaster, const Scene& scene);

/// Colin27 from mricron-data when installed, else empty (the phantom stands in).
std::filesystem::path demoVolumePath();

/// "512x512" -> (512, 512); throws Error naming `flag` when malformed or out of range.
glm::ivec2 parseSize(const std::string& text, const std::string& flag);

/// "0.1,0.2,0.3" (each 0..1) or "#1a334d" -> colour; throws Error naming `flag` when malformed.
glm::vec3 parseColour(const std::string& text, const std::string& flag);

/// The default intensity window of a volume: from its darkest voxels to the 99.9th percentile.
render::Window defaultWindow(const io::Volume& volume);

} // namespace volclip::app
