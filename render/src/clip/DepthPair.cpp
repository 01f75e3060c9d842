#include "clip/DepthPair.h"

namespace volclip::render {

int DepthPair::makeLayers(LayerTargets& targets, const LayerJob& job, int firstLayer)
{
    targets.renderNearest(job.mesh, job.clipFromObject, GL_BACK, job.mirrored); // front faces
    targets.keepNearest(job.rect, firstLayer);
    targets.renderNearest(job.mesh, job.clipFromObject, GL_FRONT, job.mirrored); // back faces
    targets.keepNearest(job.rect, firstLayer + 1);
    return 2;
}

} // namespace volclip::render
