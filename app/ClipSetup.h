#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/Volume.h"
#include "volclip/render/ClipObject.h"

#include <CLI/CLI.hpp>

#include <initializer_list>
#include <string>
#include <vector>

namespace volclip::app {

/// Label surfaces of up to this many triangles are decimated to it for clipping: each depth
/// layer renders the whole mesh, and a smoothed surface has far more triangles than its shape
/// needs (AAL hippocampi: 19 216 -> 6 000 changes the volume by 0.3 %).
constexpr std::size_t kAutomaticClipTriangles = 6000;
constexpr std::size_t kLargestAutomaticDecimation = 60000;

/// One clip object as a preset lists it: exactly one of labels (IDS of the label map), mesh
/// (a file) and shape (as --clip-shape); how it joins the objects before it; its technique
/// (empty: the clip set's).
struct ClipObjectOptions {
    std::string labels;
    std::string mesh;
    std::string shape;
    std::string operation = "union";
    std::string technique;
};

/// The clipping flags of CLI.md: clip objects from labels, meshes and analytic shapes, the
/// technique, probe or cut, the affine clip transform and the clip volume resolution.
struct ClipOptions {
    std::string labelsPath;    // --labels
    std::string clipLabels;    // --clip-labels IDS
    std::vector<std::string> clipMeshes;
    std::vector<std::string> clipShapes;
    std::vector<std::string> operations; // --clip-op, one per object after the first
    std::vector<std::string> planes;     // --clip-plane X,Y,Z,NX,NY,NZ: on top of the objects
    std::string technique = "depth-peel";
    std::string mode = "cut";
    std::string translate = "0,0,0";
    std::string rotate = "0,0,0";
    double scale = 1.0;
    int resolution = 0;        // 0: the volume's grid
    int peelLayers = render::kDefaultPeelLayers;
    int smooth = 20;
    std::string surfaceShading = "on";
    std::string overlay = "off";
    float overlayOpacity = 0.3f;
    /// Fraction of the triangles of a label surface kept for clipping; 0: automatic (at most
    /// kAutomaticClipTriangles for surfaces small enough to decimate quickly).
    double decimate = 0.0;
    /// Clip objects of a preset, in CSG order; the --clip-labels, --clip-mesh and --clip-shape
    /// flags replace them.
    std::vector<ClipObjectOptions> objects;

    bool anyFlagObjects() const
    {
        return !clipLabels.empty() || !clipMeshes.empty() || !clipShapes.empty();
    }
    bool any() const { return anyFlagObjects() || !objects.empty(); }
    /// The clip objects in CSG order: those of the flags (labels, then meshes, then shapes, with
    /// --clip-op), else the preset's. Throws Error when --clip-op does not fit.
    std::vector<ClipObjectOptions> objectList() const;
};

void addClipOptions(CLI::App& command, ClipOptions& options);

/// Build the clip objects for a volume: meshes for the depth techniques (and the exact
/// reference), clip volumes for the voxel techniques, the transform about the objects' centre.
/// `labelMap`: the label map of --labels when the caller has read it already, else it is read
/// here if a clip object needs it. Throws Error for bad input; prints a warning when an object
/// lies outside the volume.
render::ClipSet buildClipSet(const ClipOptions& options, const io::Volume& volume,
                             const io::LabelMap* labelMap = nullptr);

/// The transform --clip-translate, --clip-rotate and --clip-scale of `options` ask for, about the
/// centre of the clip objects' meshes (as buildClipSet places them). Throws Error when malformed.
glm::dmat4 clipTransform(const ClipOptions& options, const render::ClipSet& clips);

/// "X,Y,Z,NX,NY,NZ" (world mm; the side the normal points to is kept) -> plane; throws Error
/// naming `flag`.
render::ClipPlane parseClipPlane(const std::string& text, const std::string& flag);

/// Numbers as the flags take them, "1,2.5,-3" (9 significant digits): what parseVector and
/// parseClipPlane read back.
std::string formatNumbers(std::initializer_list<double> values);

/// "1,2,3" -> vector; throws Error naming `flag`.
glm::dvec3 parseVector(const std::string& text, const std::string& flag);

} // namespace volclip::app
