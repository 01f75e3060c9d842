#pragma once

#include "clip/DepthLayers.h"

namespace volclip::render {

/// depth-pair (paper §4/§5): the nearest front face and the nearest back face, by culling, for
/// convex objects; a pixel with a back face but no front face has the eye inside the object
/// (clip_depth_pair.glsl).
class DepthPair final : public DepthLayers {
public:
    using DepthLayers::DepthLayers;
    int layerCapacity() const override { return 2; }

private:
    int makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer) override;
};

} // namespace volclip::render
