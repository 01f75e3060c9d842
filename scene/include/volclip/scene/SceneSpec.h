#pragma once

#include "volclip/render/ClipObject.h"
#include "volclip/render/Overlay.h"
#include "volclip/core/Names.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/LabelSelection.h"
#include "volclip/segmentation/Shape.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

/// What a scene is made of, as values: the volume and label files, the transfer function, the
/// camera, the clip objects with their technique, mode and transform, the tags and the fading.
/// Every front end (the command line, presets, the viewer, scripts) fills a SceneSpec; build()
/// (Scene.h) turns it into something to render. Fields left at their defaults mean what the
/// defaults of the command line mean.
namespace volclip::scene {

/// Which voxels a tag takes at a boundary between labels.
enum class TagBoundaries {
    Smooth,  ///< the trilinear vote of the 8 neighbouring voxels' tags
    Nearest, ///< the nearest voxel's tag (blocky steps)
};

/// The voxels of no tag: shown with the base transfer function, or hidden.
enum class Untagged { Shown, Hidden };

/// How the clip meshes of depth objects are drawn over the picture (paper Fig. 7d).
enum class OverlayStyle { Off, Translucent, Wireframe };

/// A transfer function: a built-in preset over a window (the volume's unless given), or control
/// points in scanner units.
struct TransferFunctionSpec {
    render::TfPreset preset = render::TfPreset::MrDefault;
    std::optional<double> window;                   ///< width, scanner units
    std::optional<double> level;                    ///< centre
    std::optional<render::TransferFunction> points; ///< when set, preset and window are unused

    /// The transfer function over `volumeWindow` for a preset without a window of its own.
    render::TransferFunction resolve(const render::Window& volumeWindow) const;
    bool operator==(const TransferFunctionSpec&) const = default;
};

/// Where a clip object's geometry comes from.
enum class ClipSource { Labels, Mesh, Shape };

/// One clip object: labels of the scene's label map, a closed mesh file (or a mesh in memory),
/// or an analytic shape; how it joins the objects before it (CSG); its own technique, else the
/// clip set's.
struct ClipObjectSpec {
    ClipSource source = ClipSource::Shape;
    LabelIds labels;
    /// Names of labels of the label table, beside `labels`: the scene builder resolves them
    /// (resolveLabels) once it has read the table.
    std::vector<std::string> labelNames;
    std::filesystem::path mesh;
    /// A mesh given in memory (world mm; the Python module's arrays) instead of the file `mesh`,
    /// which then only names it in messages. Compared by address. A preset cannot name it.
    std::shared_ptr<const io::Mesh> meshData;
    segmentation::Shape shape;
    render::ClipOperation operation = render::ClipOperation::Union;
    std::optional<render::ClipTechnique> technique;

    static ClipObjectSpec ofLabels(LabelIds ids);
    static ClipObjectSpec ofMesh(std::filesystem::path file);
    /// A mesh in memory; `name` stands for its file in messages ("mesh array").
    static ClipObjectSpec ofMesh(std::shared_ptr<const io::Mesh> mesh, std::string name);
    static ClipObjectSpec ofShape(const segmentation::Shape& shape);
    /// "labels 37,38", "mesh FILE", "shape sphere:0,0,0,9": for messages.
    std::string describe() const;
    bool operator==(const ClipObjectSpec&) const = default;
};

/// What makes a clip set's geometry (meshes, clip volumes): a change here means a rebuild.
struct ClipGeometrySpec {
    std::vector<ClipObjectSpec> objects; ///< in CSG order
    render::ClipTechnique technique = render::ClipTechnique::DepthPeel;
    int resolution =
        0; ///< voxel techniques: voxels along the clip volume's longest side; 0: the volume's grid
    int smoothIterations = 20; ///< of label surfaces
    /// Fraction of a label surface's triangles kept for clipping; 0: automatic.
    double decimate = 0.0;
    bool operator==(const ClipGeometrySpec&) const = default;
};

/// How clip geometry clips and looks: the planes on top of the objects, the mode, the transform,
/// the depth-peel cap, shading and the overlay. A change here applies to geometry already built
/// (applyClipAppearance).
struct ClipLookSpec {
    std::vector<render::ClipPlane> planes;
    render::ClipMode mode = render::ClipMode::Cut;
    /// The affine clip transform about the centre of the objects (paper §6: moved without
    /// re-voxelizing).
    glm::dvec3 translateMm{0.0};
    glm::dvec3 rotateDeg{0.0};
    double scale = 1.0;
    int peelLayers = render::kDefaultPeelLayers;
    bool surfaceShading = true;
    OverlayStyle overlay = OverlayStyle::Off;
    float overlayOpacity = 0.3f;
    bool operator==(const ClipLookSpec&) const = default;
};

/// The clip objects, the planes on top of them, and how they clip: its geometry and its look.
/// Both parts' fields are ClipSpec's own (`clip.objects`, `clip.mode`); geometry() and look()
/// give each part whole, so "does this need a rebuild" is `a.geometry() != b.geometry()`.
struct ClipSpec : ClipGeometrySpec, ClipLookSpec {
    ClipGeometrySpec& geometry() { return *this; }
    const ClipGeometrySpec& geometry() const { return *this; }
    ClipLookSpec& look() { return *this; }
    const ClipLookSpec& look() const { return *this; }
    bool any() const { return !objects.empty(); }
    bool operator==(const ClipSpec&) const = default;
};

/// How some tagged labels look, overriding the defaults; later styles override earlier ones.
struct TagStyleSpec {
    LabelIds labels;
    std::optional<glm::vec3> colour;
    std::optional<float> opacity;
    std::optional<bool> visible;
    std::optional<bool> clipped;
    std::optional<TransferFunctionSpec> tf;
    /// Names of the styled labels, beside `labels`, resolved like ClipObjectSpec::labelNames.
    std::vector<std::string> labelNames;
    bool operator==(const TagStyleSpec&) const = default;
};

/// Volume tagging (paper §7): each tagged label gets a transfer function of its own.
struct TagSpec {
    bool enabled = false;
    LabelIds labels; ///< with labelNames empty too: every label of the map
    /// Names of the tagged labels, beside `labels`, resolved like ClipObjectSpec::labelNames.
    std::vector<std::string> labelNames;
    Untagged untagged = Untagged::Shown;
    TagBoundaries boundaries = TagBoundaries::Smooth;
    LabelIds unclipped;                      ///< tagged labels the clip objects leave alone
    std::vector<std::string> unclippedNames; ///< names of more of them
    float opacity = 1.0f;
    std::vector<TagStyleSpec> styles;
    bool operator==(const TagSpec&) const = default;
};

/// Smooth fading (paper §7, focus + context): samples inside the focus labels keep their opacity;
/// outside, it falls smoothly to the context weight over the width.
struct FadeSpec {
    LabelIds labels; ///< with labelNames empty too: no fading
    float widthMm = 15.0f;
    float context = 0.15f;
    int resolution = 128; ///< voxels along the fade field's longest side
    /// Names of the focus labels, beside `labels`, resolved like ClipObjectSpec::labelNames.
    std::vector<std::string> labelNames;
    bool any() const { return !labels.empty() || !labelNames.empty(); }
    bool operator==(const FadeSpec&) const = default;
};

/// An overlay (a statistical map, a second modality) shown in colour on the anatomy, on its own
/// grid: sampled through its own worldFromVoxel, never resampled onto the volume's.
struct OverlaySpec {
    std::filesystem::path file;
    /// Values given in memory (the Python module's arrays) instead of `file`, which then only
    /// names them in messages. Compared by address. A preset cannot name it.
    std::shared_ptr<const render::OverlayVolume> data;
    std::optional<int> frame; ///< of a 4D file: required there
    /// A built-in colour map (render::ColourMapName's names) or a colour table file (.lut, or a
    /// CSV of value,#rrggbb), for values at and above 0 and for those below 0.
    std::string colours = "hot";
    std::string negativeColours = "blue-green";
    /// |value| below `low` is transparent, above `high` saturates. Default: half the largest
    /// |value| of the overlay, and the largest.
    std::optional<float> low;
    std::optional<float> high;
    float opacity = 0.5f; ///< per voxel's length of the anatomy, 0..1
    render::OverlayMode mode = render::OverlayMode::Blend;
    bool clipped = true; ///< false: clip objects leave it whole
    bool operator==(const OverlaySpec&) const = default;
};

/// A camera framed on structures: the target and zoom that make their bounding box (world mm)
/// fill the view with a margin, seen from the camera's azimuth and elevation, so that one preset
/// frames a child's head and an adult's alike.
struct CameraFrameSpec {
    /// The structures (IDs and names of the label table); none: the whole volume.
    LabelIds labels;
    std::vector<std::string> labelNames;
    /// The box's extent in the view, times this, fills the view's width or height: 1 touches.
    double margin = 1.2;
    bool volume() const { return labels.empty() && labelNames.empty(); }
    bool operator==(const CameraFrameSpec&) const = default;
};

/// The orbit camera (render::OrbitCamera) about the volume's centre or a target.
struct CameraSpec {
    double azimuthDeg = 0.0;
    double elevationDeg = 0.0;
    double zoom = 1.0;
    glm::dvec3 viewUp{0.0, 0.0, 1.0};
    std::optional<glm::dvec3> targetMm; ///< world mm; default: the volume's centre
    /// Sets the target and zoom when given (over targetMm and zoom).
    std::optional<CameraFrameSpec> frame;
    bool operator==(const CameraSpec&) const = default;
};

/// How a frame is sampled.
struct RenderSpec {
    glm::ivec2 size{512, 512};
    float stepVoxels = 0.5f;
    std::optional<bool> shading; ///< default: the transfer function preset's choice
    glm::vec3 background{0.0f};
    /// A colour bar of the overlays (their maps and thresholds) drawn onto the picture.
    bool colourBar = false;
    bool operator==(const RenderSpec&) const = default;
};

/// What a measurement measures.
enum class MeasurementKind {
    Distance, ///< between two points
    Angle,    ///< at the second of three points, between the lines to the other two
};

/// A measurement made on the slices or in the 3D view: its points in world (RAS) mm.
struct MeasurementSpec {
    MeasurementKind kind = MeasurementKind::Distance;
    std::vector<glm::dvec3> pointsMm; ///< 2 for a distance, 3 for an angle
    /// The length in mm, or the angle in degrees.
    double value() const;
    bool operator==(const MeasurementSpec&) const = default;
};

/// How a movie's values move between keyframes.
enum class Interpolation {
    Linear, ///< straight from each keyframe to the next
    Smooth, ///< Catmull-Rom: a cubic through the keyframes, its slope at each from its neighbours
};

/// The scene at one time of a movie: each value given is that of the scene then; what a
/// keyframe leaves out follows the keyframes that give it (or the scene, when none does).
struct KeyframeSpec {
    double timeS = 0.0;
    std::optional<double> azimuthDeg;
    std::optional<double> elevationDeg;
    std::optional<double> zoom;
    std::optional<glm::dvec3> targetMm;
    std::optional<glm::dvec3> translateMm; ///< the clip transform (ClipLookSpec's)
    std::optional<glm::dvec3> rotateDeg;
    std::optional<double> scale;
    /// A factor on the opacity of every tag, 0..1.
    std::optional<double> tagOpacity;
    bool operator==(const KeyframeSpec&) const = default;
};

/// A clip plane moved along its normal during a movie, from `fromMm` to `toMm` (the plane's
/// point moved by that much along the unit normal).
struct PlaneSweepSpec {
    render::ClipPlane plane;
    double fromMm = 0.0;
    double toMm = 0.0;
    bool operator==(const PlaneSweepSpec&) const = default;
};

/// A movie of the scene (Movie.h): its length and the motions, which combine. With none given,
/// a turntable of 360 degrees.
struct MovieSpec {
    /// Seconds; default: 6, or with keyframes up to the last one's time.
    std::optional<double> durationS;
    int fps = 30;
    /// Frame k of N turns the camera by k * degrees / N.
    std::optional<double> turntableDeg;
    std::optional<PlaneSweepSpec> sweepPlane;
    /// The clip objects move from their place by this vector (mm), over the whole movie.
    std::optional<glm::dvec3> sweepTranslateMm;
    bool fadeInTags = false;             ///< the tags' opacity rises from 0 to its value
    std::vector<KeyframeSpec> keyframes; ///< in increasing time
    Interpolation interpolation = Interpolation::Smooth;
    bool operator==(const MovieSpec&) const = default;
};

/// The viewer's layouts: "large", "2x2", "1x3", "single" (docs/viewer.md).
const std::vector<std::string>& viewerLayoutNames();
/// The viewer's views: "3d", "axial", "coronal", "sagittal".
const std::vector<std::string>& viewerViewNames();

/// What the viewer shows beside the 3D picture, kept in presets: `volclip render` leaves it.
struct ViewerSpec {
    std::optional<double> sliceWindow; ///< the slices' window width, scanner units
    std::optional<double> sliceLevel;  ///< its centre
    std::optional<glm::dvec3> crosshairMm;
    std::string layout; ///< one of viewerLayoutNames(); empty: the viewer's default
    std::string focus;  ///< the large view, one of viewerViewNames(); empty: the 3D view
    bool operator==(const ViewerSpec&) const = default;
};

/// A whole scene.
struct SceneSpec {
    std::filesystem::path volume;     ///< empty: the demo volume (Colin27, else a phantom)
    std::optional<int> frame;         ///< of a 4D volume (default 0, with a warning)
    std::string series;               ///< of a DICOM folder with several: "N" (from 1) or a UID
    std::filesystem::path labels;     ///< the (first) label map clip objects, tags, fading read
    std::filesystem::path labelTable; ///< default: the table beside the label map
    /// Further label maps merged into the one of `labels`, on its grid, later ones over earlier
    /// ones; ids they share with an earlier map are renumbered (docs/formats.md). Each one's
    /// names come from the table beside it.
    std::vector<std::filesystem::path> moreLabels;
    TransferFunctionSpec tf;
    RenderSpec render;
    CameraSpec camera;
    ClipSpec clip;
    TagSpec tags;
    FadeSpec fade;
    /// Up to render::kMaxOverlays, later ones drawn over earlier ones.
    std::vector<OverlaySpec> overlays;
    /// Measurements, each inside the volume's box (build() checks them).
    std::vector<MeasurementSpec> measurements;
    ViewerSpec viewer;
    /// What `volclip movie` makes of the scene (presets' `movie` key); `volclip render` leaves it.
    MovieSpec movie;
    bool operator==(const SceneSpec&) const = default;
};

/// The label map replaced by `labels`: the old map's table and further maps go with it (they
/// belong to that map), as `--labels` over a preset does; a table or further maps given after
/// this lie over it.
inline void replaceLabels(SceneSpec& spec, std::filesystem::path labels)
{
    spec.labels = std::move(labels);
    spec.labelTable.clear();
    spec.moreLabels.clear();
}

} // namespace volclip::scene

namespace volclip {

template <>
struct NameTable<scene::MeasurementKind> {
    static constexpr std::array<NamedValue<scene::MeasurementKind>, 2> entries{{
        {scene::MeasurementKind::Distance, "distance"},
        {scene::MeasurementKind::Angle, "angle"},
    }};
};

template <>
struct NameTable<scene::Interpolation> {
    static constexpr std::array<NamedValue<scene::Interpolation>, 2> entries{{
        {scene::Interpolation::Linear, "linear"},
        {scene::Interpolation::Smooth, "smooth"},
    }};
};

template <>
struct NameTable<scene::TagBoundaries> {
    static constexpr std::array<NamedValue<scene::TagBoundaries>, 2> entries{{
        {scene::TagBoundaries::Smooth, "smooth"},
        {scene::TagBoundaries::Nearest, "nearest"},
    }};
};

template <>
struct NameTable<scene::Untagged> {
    static constexpr std::array<NamedValue<scene::Untagged>, 2> entries{{
        {scene::Untagged::Shown, "shown"},
        {scene::Untagged::Hidden, "hidden"},
    }};
};

template <>
struct NameTable<scene::OverlayStyle> {
    static constexpr std::array<NamedValue<scene::OverlayStyle>, 3> entries{{
        {scene::OverlayStyle::Off, "off"},
        {scene::OverlayStyle::Translucent, "translucent"},
        {scene::OverlayStyle::Wireframe, "wireframe"},
    }};
};

template <>
struct NameTable<scene::ClipSource> {
    static constexpr std::array<NamedValue<scene::ClipSource>, 3> entries{{
        {scene::ClipSource::Labels, "labels"},
        {scene::ClipSource::Mesh, "mesh"},
        {scene::ClipSource::Shape, "shape"},
    }};
};

} // namespace volclip
