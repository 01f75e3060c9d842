#pragma once

#include "clip/ClipPart.h"

#include <memory>
#include <span>

namespace volclip::render {

/// One row of the technique table: a clip technique, the family of its class, and how to make
/// its part.
struct ClipTechniqueRow {
    ClipTechnique technique;
    ClipFamily family;
    std::unique_ptr<ClipPart> (*make)(const ClipObject& object, const ClipSet& clips);
};

/// The technique table, one row per ClipTechnique in the enum's order. A technique's GLSL is
/// clip_<name>.glsl (render/core builtinShaderFiles includes each in clip.glsl).
std::span<const ClipTechniqueRow> clipTechniqueTable();

/// The part of `object` (uploads its geometry; throws volclip::Error when its technique lacks
/// what it needs).
std::unique_ptr<ClipPart> makeClipPart(const ClipObject& object, const ClipSet& clips);

} // namespace volclip::render
