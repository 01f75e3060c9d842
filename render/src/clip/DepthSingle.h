#pragma once

#include "clip/DepthLayers.h"

namespace volclip::render {

/// depth-single (paper §3): one layer, the nearest surface of the clip mesh, all faces drawn;
/// a ray is inside the object behind it.
class DepthSingle final : public DepthLayers {
public:
    using DepthLayers::DepthLayers;
    int layerCapacity() const override { return 1; }

private:
    int makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer) override;
};

} // namespace volclip::render
