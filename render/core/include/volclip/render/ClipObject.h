#pragma once

#include "volclip/io/ClipVolume.h"
#include "volclip/io/Grid.h"
#include "volclip/io/Mesh.h"
#include "volclip/render/Bindings.h"
#include "volclip/core/Names.h"

#include <glm/glm.hpp>
#include <glm/gtc/type_precision.hpp>

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

namespace volclip::render {

/// How a clip object decides which volume samples are visible (docs/clipping.md).
enum class ClipTechnique {
    DepthSingle,   ///< paper §3: one depth layer, the nearest surface
    DepthPair,     ///< paper §4/§5: nearest front face and nearest back face
    DepthPeel,     ///< beyond the paper: all depth layers, visibility by parity (concave meshes)
    VoxelBinary,   ///< paper §6: binary clip volume, nearest sampling
    VoxelDistance, ///< paper §6: signed distance clip volume, trilinear, compared with 0.5
};

/// Probe keeps the inside of the clip object, cut removes it (paper §6: 1 - v).
enum class ClipMode { Probe, Cut };

/// The two families of clip techniques. Depth layers: the clip mesh rasterized into depth layers
/// per frame, whose crossings along each ray flip its inside state (the techniques differ only
/// in how they make the layers). Voxel volumes: a clip volume looked up per sample (the
/// techniques differ in its texture and in how far a ray may skip without looking).
enum class ClipFamily { DepthLayers, VoxelVolume };

/// What is known of a technique without GL (the scene, the reference renderer): its family and,
/// for a voxel technique, the clip volume it takes and how it is looked up. The GPU side of a
/// technique is its row in render/src clip/ClipTechniques.cpp, whose family is checked against
/// this one at compile time.
struct ClipTechniqueTraits {
    ClipTechnique technique;
    ClipFamily family;
    /// The clip volume holds signed distances (else inside or outside).
    bool distanceVolume = false;
    /// The clip volume is looked up nearest (else trilinear).
    bool nearestLookup = false;
};

/// One row per technique, in the enum's order.
inline constexpr ClipTechniqueTraits kClipTechniqueTraits[] = {
    {ClipTechnique::DepthSingle, ClipFamily::DepthLayers},
    {ClipTechnique::DepthPair, ClipFamily::DepthLayers},
    {ClipTechnique::DepthPeel, ClipFamily::DepthLayers},
    {ClipTechnique::VoxelBinary, ClipFamily::VoxelVolume, false, true},
    {ClipTechnique::VoxelDistance, ClipFamily::VoxelVolume, true, false},
};

constexpr const ClipTechniqueTraits& clipTechniqueTraits(ClipTechnique technique)
{
    return kClipTechniqueTraits[std::size_t(technique)];
}

constexpr bool isDepthTechnique(ClipTechnique technique)
{
    return clipTechniqueTraits(technique).family == ClipFamily::DepthLayers;
}

/// The clip volume type the segmentation makes (one type for producer and renderer).
using ClipVolume = io::ClipVolume;

/// How a clip object joins the region of the objects before it (CSG, paper §1): the clip
/// region is ((o0 op1 o1) op2 o2) ...; the first object's operation is ignored.
enum class ClipOperation { Union, Intersection, Difference };

// kMaxClipObjects, kMaxClipPlanes and kDefaultPeelLayers: Bindings.h, the table of limits.

/// The box, in the volume's texture coordinates, outside which a clip volume is outside
/// everywhere: its voxels above 0.5 (>= 128), grown by one voxel for trilinear neighbours.
/// low > high when no voxel is inside. GPU and reference skip lookups outside it.
void clipVolumeInsideBox(const ClipVolume& volume, glm::vec3& low, glm::vec3& high);

/// The value (0..1) of a clip volume at a texture coordinate as the GPU samples it: GL_NEAREST
/// or GL_LINEAR, with a zero border (outside the volume is outside the object).
float clipVolumeAt(const ClipVolume& volume, const glm::vec3& coordinate, bool nearest);

/// The voxels of a clip volume's inside box and a margin of kClipBoxMargin voxels: the
/// distance technique's texture (GL_R8, one byte per voxel), sampled trilinearly through
/// coordinate * scale + offset from the clip volume's texture coordinates. The margin holds
/// every texel clipVolumeGradient reads at a point of the box.
struct ClipBoxField {
    glm::ivec3 first{0}; ///< the clip volume voxel of texel 0
    glm::ivec3 dims{0};
    std::vector<std::uint8_t> values;
    glm::vec3 scale{1.0f};
    glm::vec3 offset{0.0f};
    bool empty() const { return values.empty(); }
};
inline constexpr int kClipBoxMargin = 3;
ClipBoxField clipBoxField(const ClipVolume& volume);

/// Half the distance, in clip volume voxels, of the central differences of clipVolumeGradient:
/// wide enough to smooth the steps of a binary volume.
inline constexpr float kClipGradientReach = 1.5f;

/// The clip surface normal (up to sign and length) at a clip volume texture coordinate: the
/// gradient per texture coordinate of the trilinear interpolant, by central differences
/// kClipGradientReach voxels to each side, up to a common factor. clip.glsl computes the same
/// from six trilinear lookups, only where a ray enters a visible stretch.
glm::vec3 clipVolumeGradient(const ClipVolume& volume, const glm::vec3& coordinate);

/// One clip object: its geometry at identity transform (a closed mesh in world mm for the depth
/// techniques and the exact reference, and/or a clip volume for the voxel techniques), the
/// technique and mode, and an affine transform applied per frame without re-voxelizing (§6).
struct ClipObject {
    ClipTechnique technique = ClipTechnique::DepthPeel;
    ClipOperation operation = ClipOperation::Union;
    std::shared_ptr<const io::Mesh> mesh;
    std::shared_ptr<const ClipVolume> volume;
    glm::dmat4 worldFromObject{1.0};
};

/// A clip plane through `pointWorld`: the half-space `normalWorld` points into is kept, the
/// other cut away. Applied analytically, as the ray's interval (VTK's clipping planes do the
/// same), to every sample whatever the clip objects, their mode and the tags say.
struct ClipPlane {
    glm::dvec3 pointWorld{0.0};
    glm::dvec3 normalWorld{1.0, 0.0, 0.0};
    bool operator==(const ClipPlane&) const = default;
};

/// Clip objects and how their region is used: probe keeps the region, cut removes it.
struct ClipSet {
    std::vector<ClipObject> objects;
    /// Planes on top of the objects (at most kMaxClipPlanes).
    std::vector<ClipPlane> planes;
    ClipMode mode = ClipMode::Cut;
    /// Cap of depth-peel layers per object and pixel.
    int maxPeelLayers = kDefaultPeelLayers;
    /// Clip-surface shading (Weiskopf et al., TVCG 2003): samples this deep (voxels) behind a
    /// clip surface are lit with the surface's normal instead of the volume gradient; 0: off.
    float surfaceShadingVoxels = 3.0f;
    /// Clip-surface overlay (paper Fig. 7d): the clip meshes of depth objects drawn as a
    /// translucent surface of this colour and opacity; opacity 0: off. `overlayWireframe`
    /// draws only the mesh's edges (about one pixel wide) instead of its faces.
    glm::vec3 overlayColour{0.45f, 0.75f, 1.0f};
    float overlayOpacity = 0.0f;
    bool overlayWireframe = false;
    bool empty() const { return objects.empty(); }
};

/// The transform that moves, turns (degrees, about x then y then z) and scales an object about
/// `centreWorld`: what `--clip-translate`, `--clip-rotate` and `--clip-scale` ask for.
glm::dmat4 transformAboutCentre(const glm::dvec3& centreWorld, const glm::dvec3& translateMm,
                                const glm::dvec3& rotateDeg, double scale);

} // namespace volclip::render

namespace volclip {

template <>
struct NameTable<render::ClipTechnique> {
    static constexpr std::array<NamedValue<render::ClipTechnique>, 5> entries{{
        {render::ClipTechnique::DepthSingle, "depth-single"},
        {render::ClipTechnique::DepthPair, "depth-pair"},
        {render::ClipTechnique::DepthPeel, "depth-peel"},
        {render::ClipTechnique::VoxelBinary, "voxel-binary"},
        {render::ClipTechnique::VoxelDistance, "voxel-distance"},
    }};
};

namespace render::detail {
constexpr bool traitsInEnumOrder()
{
    for (std::size_t i = 0; i < std::size(kClipTechniqueTraits); ++i)
        if (kClipTechniqueTraits[i].technique != NameTable<ClipTechnique>::entries[i].value)
            return false;
    return std::size(kClipTechniqueTraits) == NameTable<ClipTechnique>::entries.size();
}
static_assert(traitsInEnumOrder(), "one trait row per clip technique, in the enum's order");
} // namespace render::detail

template <>
struct NameTable<render::ClipMode> {
    static constexpr std::array<NamedValue<render::ClipMode>, 2> entries{{
        {render::ClipMode::Probe, "probe"},
        {render::ClipMode::Cut, "cut"},
    }};
};

template <>
struct NameTable<render::ClipOperation> {
    static constexpr std::array<NamedValue<render::ClipOperation>, 3> entries{{
        {render::ClipOperation::Union, "union"},
        {render::ClipOperation::Intersection, "intersection"},
        {render::ClipOperation::Difference, "difference"},
    }};
};

} // namespace volclip

namespace volclip::render {

/// The technique's name (NameTable<ClipTechnique>).
inline const char* clipTechniqueName(ClipTechnique technique)
{
    return nameOf(technique);
}

} // namespace volclip::render
