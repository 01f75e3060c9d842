#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

/// The one table of the numbers that the C++ side and the shaders share: limits, bit layouts,
/// and the texture units, image units, buffer binding points, vertex attributes and fragment
/// outputs of every program. shaderPrelude() writes it (and the clip technique and operation
/// numbers, which are their enums' values) as `#define VOLCLIP_...` lines that gl::buildProgram
/// puts at the top of every shader, so no shader spells one of these numbers itself
/// (BindingsTest checks that, and that no two bindings of one program share a number).
namespace volclip::render {

// ---- Limits --------------------------------------------------------------------------------

/// The most clip objects one render combines (the shaders' uniform arrays are this long).
inline constexpr int kMaxClipObjects = 4;
/// The most clip planes one render takes.
inline constexpr int kMaxClipPlanes = 6;
/// The most depth layers depth-peel extracts per object and pixel unless asked otherwise.
inline constexpr int kDefaultPeelLayers = 16;
/// The most tags one render holds: the GPU's 16-bit tag texture holds tag 0 (untagged) and
/// these (a GPU also limits them to its GL_MAX_ARRAY_TEXTURE_LAYERS - 1). Label IDs up to
/// 65 535 map onto tags, so any label map fits as long as it has no more labels than this.
inline constexpr int kMaxTags = 65535;
/// Smooth tag boundaries with few tags: each texel of the tag volume holds its voxel's tag row
/// and, this many bits up, the next slice's (tags.glsl), for up to kMaxSlicePairTags tags.
inline constexpr int kTagPairBits = 8;
inline constexpr int kMaxSlicePairTags = (1 << kTagPairBits) - 1;
/// Side, in clip voxels, of the blocks of one state of a binary clip volume (its skipping).
inline constexpr int kClipBlockVoxels = 8;
/// The most overlays one render shows (render::Overlay): the shaders' overlay arrays are this
/// long.
inline constexpr int kMaxOverlays = 4;
/// The entries of an overlay's colour map (render::ColourMap), evenly spaced over [0, 1].
inline constexpr int kColourMapSize = 256;
/// Side of the work groups of the depth-peel sort (clip_sort.comp), in pixels.
inline constexpr int kLayerSortGroupSize = 8;

/// The bits of the ray caster's block occupancy (RayCaster's updateOccupancy, raycast.frag):
/// the base transfer function can make the block visible; the tags' tables present in it can;
/// it holds a tag other than 0.
inline constexpr unsigned kOccupiedUntagged = 1u;
inline constexpr unsigned kOccupiedTagged = 2u;
inline constexpr unsigned kOccupiedHasTag = 4u;
/// An overlay shown by blending (render::OverlayMode::Blend) is visible in the block; one shown
/// on top is.
inline constexpr unsigned kOccupiedOverlay = 8u;
inline constexpr unsigned kOccupiedOverlayOnTop = 16u;

// ---- Bindings ------------------------------------------------------------------------------

/// The GL name space a binding's number is in; each has its own numbers from 0.
enum class BindingKind { TextureUnit, ImageUnit, StorageBuffer, VertexAttribute, FragmentOutput };

/// The programs that are bound at once and so share the numbers of each kind: within one kind
/// and one of these, no two bindings may share a number.
enum class BindingPrograms {
    RayCaster,    ///< raycast.frag and slices.frag
    SliceCompose, ///< slices_compose.frag
    ClipLayers,   ///< clip_layer.*, clip_fragments.frag, clip_sort.comp
};

/// Every binding, in the order of kBindings.
enum class Binding {
    Volume,
    Transfer,
    Occupancy,
    ClipLayers,
    ClipVolumes,
    ClipLayerNormals,
    ClipLinear,
    TagVolume,
    TagTransfer,
    Fade,
    ClipBlocks,
    OverlayValues,
    OverlayColours,
    Slices,
    FragmentCounts,
    LayerDepthImage,
    LayerNormalImage,
    DepthComplexity,
    MeshPositions,
    MeshTriangles,
    MeshPosition,
    LayerDepth,
    LayerNormal,
};

struct BindingRow {
    Binding binding;
    /// The shaders see it as VOLCLIP_<kind prefix>_<name> (bindingDefineName).
    const char* name;
    BindingKind kind;
    BindingPrograms programs;
    /// One per clip object (kMaxClipObjects consecutive numbers, a GLSL array), else one.
    bool perClipObject = false;
    /// One per overlay (kMaxOverlays consecutive numbers, a GLSL array).
    bool perOverlay = false;
};

/// The table. Numbers are not written in it: each binding takes the next free numbers of its
/// kind and programs in this order (bindingNumber), so a larger kMaxClipObjects moves the
/// bindings after a per-object one instead of overlapping them.
inline constexpr std::array<BindingRow, 23> kBindings{{
    // Ray caster (raycast.frag, slices.frag), texture units.
    {Binding::Volume, "VOLUME", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::Transfer, "TRANSFER", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::Occupancy, "OCCUPANCY", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::ClipLayers, "CLIP_LAYERS", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::ClipVolumes, "CLIP_VOLUMES", BindingKind::TextureUnit, BindingPrograms::RayCaster,
     true},
    {Binding::ClipLayerNormals, "CLIP_LAYER_NORMALS", BindingKind::TextureUnit,
     BindingPrograms::RayCaster},
    {Binding::ClipLinear, "CLIP_LINEAR", BindingKind::TextureUnit, BindingPrograms::RayCaster,
     true},
    {Binding::TagVolume, "TAG_VOLUME", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::TagTransfer, "TAG_TRANSFER", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::Fade, "FADE", BindingKind::TextureUnit, BindingPrograms::RayCaster},
    {Binding::ClipBlocks, "CLIP_BLOCKS", BindingKind::TextureUnit, BindingPrograms::RayCaster,
     true},
    {Binding::OverlayValues, "OVERLAY_VALUES", BindingKind::TextureUnit, BindingPrograms::RayCaster,
     false, true},
    {Binding::OverlayColours, "OVERLAY_COLOURS", BindingKind::TextureUnit,
     BindingPrograms::RayCaster},
    // The slicing compositor's last pass.
    {Binding::Slices, "SLICES", BindingKind::TextureUnit, BindingPrograms::SliceCompose},
    // Depth layers of the clip meshes.
    {Binding::FragmentCounts, "FRAGMENT_COUNTS", BindingKind::ImageUnit,
     BindingPrograms::ClipLayers},
    {Binding::LayerDepthImage, "LAYER_DEPTHS", BindingKind::ImageUnit, BindingPrograms::ClipLayers},
    {Binding::LayerNormalImage, "LAYER_NORMALS", BindingKind::ImageUnit,
     BindingPrograms::ClipLayers},
    {Binding::DepthComplexity, "DEPTH_COMPLEXITY", BindingKind::StorageBuffer,
     BindingPrograms::ClipLayers},
    {Binding::MeshPositions, "MESH_POSITIONS", BindingKind::StorageBuffer,
     BindingPrograms::ClipLayers},
    {Binding::MeshTriangles, "MESH_TRIANGLES", BindingKind::StorageBuffer,
     BindingPrograms::ClipLayers},
    {Binding::MeshPosition, "POSITION", BindingKind::VertexAttribute, BindingPrograms::ClipLayers},
    {Binding::LayerDepth, "LAYER_DEPTH", BindingKind::FragmentOutput, BindingPrograms::ClipLayers},
    {Binding::LayerNormal, "LAYER_NORMAL", BindingKind::FragmentOutput,
     BindingPrograms::ClipLayers},
}};

constexpr const BindingRow& bindingRow(Binding binding)
{
    return kBindings[std::size_t(binding)];
}

/// How many numbers `binding` takes with `maxClipObjects` clip objects.
constexpr int bindingCountFor(Binding binding, int maxClipObjects)
{
    const BindingRow& row = bindingRow(binding);
    return row.perClipObject ? maxClipObjects : row.perOverlay ? kMaxOverlays : 1;
}

/// The (first) number of `binding` with `maxClipObjects` clip objects: the numbers the bindings
/// of its kind and programs before it in kBindings take.
constexpr int bindingNumberFor(Binding binding, int maxClipObjects)
{
    const BindingRow& row = bindingRow(binding);
    int number = 0;
    for (const BindingRow& before : kBindings) {
        if (before.binding == binding) break;
        if (before.kind == row.kind && before.programs == row.programs)
            number += bindingCountFor(before.binding, maxClipObjects);
    }
    return number;
}

/// The number of `binding` (its first, for a per-object one).
constexpr unsigned bindingNumber(Binding binding)
{
    return unsigned(bindingNumberFor(binding, kMaxClipObjects));
}

/// The number of clip object `object`'s element of a per-object binding.
constexpr unsigned bindingNumber(Binding binding, std::size_t object)
{
    return bindingNumber(binding) + unsigned(object);
}

/// "VOLCLIP_UNIT_VOLUME", "VOLCLIP_IMAGE_LAYER_DEPTHS", ...: the name the shaders use.
std::string bindingDefineName(const BindingRow& row);

/// "depth-pair" -> "DEPTH_PAIR": a name of a name table as part of a GLSL identifier.
std::string shaderToken(const char* name);

/// The prelude of every shader: one "NAME value" #define per limit, bit, binding, clip technique
/// (VOLCLIP_TECHNIQUE_<NAME>, the ClipTechnique's value) and clip operation
/// (VOLCLIP_OPERATION_<NAME>).
const std::vector<std::string>& shaderPrelude();

} // namespace volclip::render
