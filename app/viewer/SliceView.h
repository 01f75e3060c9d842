#pragma once

#include "volclip/io/Grid.h"
#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Mesh.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Overlay.h"
#include "volclip/render/TransferFunction.h"
#include "volclip/scene/Scene.h"

#include <glm/glm.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace volclip::app {

/// The viewer's three slice views (CPU only: no GL, no ImGui). World coordinates are RAS mm:
/// +x towards the patient's right, +y anterior, +z superior.
enum class SliceAxis { Axial, Coronal, Sagittal };

/// "axial", "coronal", "sagittal".
const char* sliceAxisName(SliceAxis axis);

/// A world-aligned slice plane through a grid's world bounding box, as a pixel raster, oriented
/// as 3D Slicer shows it (radiological convention):
/// - axial (plane z = positionMm): u towards -x (patient's right on the image's left), v towards
///   -y (anterior on top); orientation R L A P.
/// - coronal (plane y = positionMm): u towards -x, v towards -z (superior on top); R L S I.
/// - sagittal (plane x = positionMm): u towards -y (anterior on the left), v towards -z; A P S I.
struct SliceFrame {
    SliceAxis axis = SliceAxis::Axial;
    glm::ivec2 size{0};   // pixels (width, height)
    double pixelMm = 1.0; // square pixels
    /// Pixel (u, v, 0, 1) -> world; u right, v down, row 0 = top; pixel centres at integer u, v.
    /// The third column is the plane's normal (+x, +y or +z) times pixelMm.
    glm::dmat4 worldFromPixel{1.0};
    std::array<char, 4> orientation{}; // letters at the image's left, right, top, bottom edges
    double positionMm = 0.0;           // the plane's world coordinate along its normal axis
    double minPositionMm = 0.0, maxPositionMm = 0.0; // the range covering the grid's box
};

/// The slice of `grid`'s world bounding box (of voxel corners, i.e. centres +-0.5 voxel, after
/// worldFromVoxel, so oblique grids work too) on the plane at positionMm, clamped into
/// [minPositionMm, maxPositionMm]. Pixel size: the smallest voxel spacing. The raster is the
/// smallest whole number of pixels covering the box's extent, centred on it.
SliceFrame sliceFrame(const io::Grid& grid, SliceAxis axis, double positionMm);

/// World position of a pixel coordinate (pixel centres at integers).
glm::dvec3 worldOfPixel(const SliceFrame& frame, glm::dvec2 pixel);

/// Pixel coordinate of a world position, projected orthogonally onto the plane.
glm::dvec2 pixelOfWorld(const SliceFrame& frame, const glm::dvec3& world);

/// How a label map is drawn over a slice: colour and alpha per label ID (index = ID, 65 536
/// entries; alpha 0 hides the label, an ID past the end is hidden too), fill or outline, and an
/// overall opacity in 0..1. Does not own `labels`.
struct LabelOverlay {
    const io::LabelMap* labels = nullptr;
    std::vector<glm::u8vec4> colourOfLabel;
    float opacity = 0.4f;
    /// Outline: only pixels with a 4-neighbour (in the slice raster) of a different label are
    /// drawn, at the same opacity a fill would have (opacity * alpha / 255), so thin outlines
    /// are not fainter than fills.
    bool outline = false;
};

/// colourOfLabel from a table (which may be null): the table's colour where it has one, else a
/// io::paletteColour (the colour its tag gets in 3D); alpha 255 for every ID present in
/// `ids`, 0 for others and for 0. Always 65 536 entries.
std::vector<glm::u8vec4> labelColours(const io::LabelTable* table,
                                      const std::vector<std::uint16_t>& ids);

/// An RGBA8 picture, row 0 = top, alpha 255.
struct SliceImage {
    glm::ivec2 size{0};
    std::vector<glm::u8vec4> rgba;
};

/// The slice as a picture: intensity by trilinear interpolation of the volume (clamped to the
/// edge voxels, as GL_CLAMP_TO_EDGE samples) mapped through the window (grey, low -> 0,
/// high -> 255), black outside the volume's box; then each overlay of `overlays` in order, later
/// ones over earlier ones (blendOverlays); then the label overlay (nearest label at the pixel's
/// world position, through labels->grid; 0 outside its box) on top. `overlay` and `overlays` may
/// be null.
SliceImage renderSlice(const io::Volume& volume, const SliceFrame& frame,
                       const render::Window& window, const LabelOverlay* overlay,
                       const render::OverlaySet* overlays = nullptr);

/// The overlays over the picture of `frame`, in order: at each pixel the world point goes to
/// the overlay's voxel through its own grid, is sampled there (render::overlaySampleAt) and
/// coloured (render::overlayColour); a colour of alpha a (the overlay's opacity, 0..1) is blended
/// over what lies below as below * (1 - a) + 255 * colour * a, in floating point, rounded once
/// at the end. No value there (NaN, outside its grid) or |value| below its low threshold leaves
/// the pixel as it is. Clip objects do not reach the slices, so `clipped` plays no part here.
void blendOverlays(SliceImage& image, const SliceFrame& frame, const render::OverlaySet& overlays);

/// An overlay's value at a world point (its sample, render::overlaySampleAt), for readouts.
render::OverlaySample overlayValueAt(const render::OverlayVolume& volume, const glm::dvec3& world);

/// What lies at a world point, as a radiologist's cursor readout shows it: the point, the
/// volume's voxel nearest to it and that voxel's intensity in scanner units (the file's
/// rescale applied: DICOM rescale, NIfTI scl_slope; a float volume to within its 16-bit
/// quantization, 1/65535 of its range), and the label of the label map's voxel nearest to it.
struct PointReadout {
    glm::dvec3 worldMm{0.0};
    glm::ivec3 voxel{0}; // of the volume (i, j, k)
    bool insideVolume = false;
    double intensity = 0.0; // of `voxel`, when inside
    bool hasLabelMap = false;
    bool insideLabels = false;
    std::uint16_t label = 0; // 0: background, or outside the label map
    std::string labelName;   // the table's name, "label N" without one; empty for 0
    /// Each overlay's value at the point (its sample), with its file's name; none where the
    /// overlay has no value there (NaN, or outside its grid).
    struct OverlayValue {
        std::string name;
        std::optional<double> value;
    };
    std::vector<OverlayValue> overlays;
};

/// The readout at `world` (labels and table may be null).
PointReadout readPoint(const io::Volume& volume, const io::LabelMap* labels,
                       const io::LabelTable* table, const glm::dvec3& world);

/// The readout at `world` of a scene: its volume, label map and table, and its overlays' values.
PointReadout readPoint(const scene::Scene& scene, const glm::dvec3& world);

/// The readout on one line: "R -12.0 A 30.5 S 4.0 mm  voxel 78,155,75  value 92  Hippocampus_L
/// (37)  zstat1.nii.gz 3.21"; outside the volume, "outside the volume".
std::string readoutText(const PointReadout& readout);

/// A line segment in pixel coordinates.
struct Segment2 {
    glm::dvec2 a, b;
};

/// The cross-section of a closed mesh (moved by worldFromObject) with the slice plane: line
/// segments in pixel coordinates, one for each triangle that straddles the plane. A vertex
/// exactly on the plane counts as above it (as if the plane were a hair lower), so the contour
/// has no gap there; the zero-length segments this gives where only one vertex touches the
/// plane are dropped. An edge's crossing is computed the same way for both of its triangles, so
/// for a consistently oriented mesh the segments chain exactly, each b being the next one's a.
std::vector<Segment2> meshCrossSection(const io::Mesh& mesh, const glm::dmat4& worldFromObject,
                                       const SliceFrame& frame);

} // namespace volclip::app
