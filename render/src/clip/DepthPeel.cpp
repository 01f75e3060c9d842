#include "clip/DepthPeel.h"

namespace volclip::render {

int DepthPeel::makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer)
{
    const glm::dvec3 eyeObject =
        glm::dvec3(glm::inverse(job.object.worldFromObject) * glm::dvec4(job.frame.eyeWorld, 1.0));
    setEyeInside(intersector_->contains(eyeObject));
    return targets.peelInOnePass(job.mesh, job.clipFromObject, job.rect, firstLayer);
}

} // namespace volclip::render
