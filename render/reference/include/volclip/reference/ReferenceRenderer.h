#pragma once

#include "volclip/io/Image.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Camera.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/Fade.h"
#include "volclip/render/Overlay.h"
#include "volclip/render/Tags.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/TransferFunction.h"

namespace volclip::reference {

/// How the reference decides clip visibility.
enum class ReferenceClipping {
    /// Mesh objects (depth techniques) exactly, by ray-mesh intersection and parity; voxel
    /// objects by the same clip volume lookups as the GPU (nearest or trilinear).
    AsTechniques,
    /// Every object that has a mesh exactly, voxel objects included: the ground truth against
    /// which the paper's artefacts are measured.
    ExactMeshes,
};

/// The inputs of a stage that is off.
inline const render::ClipSet kNoClips{};
inline const render::TagSet kNoTags{};
inline const render::FadeField kNoFade{};
inline const render::OverlaySet kNoOverlays{};

/// What a picture is made of, as the GPU ray caster takes it: the volume, its transfer function,
/// the view and the settings, and the inputs of its stages, each off when empty. Referenced,
/// not copied: they outlive the call.
struct RenderInputs {
    const io::Volume& volume;
    const render::TransferFunction& tf;
    const render::OrbitCamera& camera;
    const render::RenderSettings& settings;
    /// Clip objects (CSG region, probe or cut) and planes.
    const render::ClipSet& clips = kNoClips;
    /// Tags (paper §7): each sample's tag (render::tagAt) picks its transfer table;
    /// clipped-away samples of tags exempt from clipping still show. MIP ignores tags.
    const render::TagSet& tags = kNoTags;
    /// Smooth fading: each sample's opacity scaled by the fade field's trilinear weight
    /// (render::fadeWeightAt). MIP ignores fading.
    const render::FadeField& fade = kNoFade;
    ReferenceClipping clipping = ReferenceClipping::AsTechniques;
    /// Overlays: each sample's overlay colours (render::overlaySampleAt, overlayColour) over its
    /// anatomy colour (blend), or the overlays' own march over the picture (on top); clipped
    /// with the anatomy unless left whole. MIP ignores them.
    const render::OverlaySet& overlays = kNoOverlays;
};

/// The CPU reference renderer: the GPU ray caster's sampling (trilinear as GL_LINEAR with
/// clamp-to-edge), transfer table lookup, its stages (clipping, tags, fading), shading and
/// front-to-back compositing, computed plainly per sample with no acceleration, so tests can use
/// it as the oracle. No GL.
io::Image renderReference(const RenderInputs& inputs);

/// What a pixel's ray shows first (the point a person looks at there).
struct RayPick {
    glm::ivec2 pixel{0}; ///< of the picture, rows top to bottom
    bool hit = false;    ///< false: the ray shows only background
    glm::dvec3 voxel{0.0};
    glm::dvec3 worldMm{0.0};
    /// From where the ray enters the volume's box to the point, mm.
    double depthMm = 0.0;
};

/// The first sample along pixel `pixel`'s ray that adds to the picture, as renderReference
/// classifies, clips, tags and fades it (for MIP: the sample of the maximum). One ray only.
RayPick pickReference(const RenderInputs& inputs, glm::ivec2 pixel);

} // namespace volclip::reference
