#pragma once

#include "clip/DepthLayers.h"

#include "volclip/render/RayMeshIntersector.h"

#include <memory>

namespace volclip::render {

/// depth-peel (beyond the paper): every depth layer of the clip mesh up to the clip set's cap,
/// in one pass (an A-buffer of fragments, then sorted per pixel); visibility by parity from the
/// eye's own inside state, so concave objects clip exactly.
class DepthPeel final : public DepthLayers {
public:
    DepthPeel(const ClipObject& object, const ClipSet& clips)
        : DepthLayers(object), maxLayers_(clips.maxPeelLayers),
          intersector_(std::make_unique<RayMeshIntersector>(*object.mesh))
    {
    }
    int layerCapacity() const override { return maxLayers_; }

private:
    int makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer) override;
    int maxLayers_;
    std::unique_ptr<RayMeshIntersector> intersector_; // whether the eye is inside
};

} // namespace volclip::render
