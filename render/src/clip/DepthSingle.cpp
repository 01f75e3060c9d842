#include "clip/DepthSingle.h"

namespace volclip::render {

int DepthSingle::makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer)
{
    targets.renderNearest(job.mesh, job.clipFromObject, GL_NONE, job.mirrored);
    targets.keepNearest(job.rect, firstLayer);
    return 1;
}

} // namespace volclip::render
