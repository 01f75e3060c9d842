#pragma once

#include "volclip/io/Mesh.h"
#include "volclip/segmentation/Mask.h"

#include <functional>

namespace volclip::segmentation {

struct SurfaceOptions {
    /// Windowed-sinc smoothing iterations (0: none).
    int smoothIterations = 20;
    /// Windowed-sinc pass band (smaller smooths more).
    double passBand = 0.1;
    /// Called between the steps (cropping, contouring, smoothing, the mesh's arrays) with the
    /// fraction done (0..1, increasing), from the calling thread; what it throws stops the
    /// surface and comes out of surfaceFromMask.
    std::function<void(double fraction)> progress;
};

/// The boundary surface of a mask in world mm: discrete flying edges on the mask padded by two
/// voxel (so the surface is always closed), windowed-sinc smoothing, outward orientation.
/// Throws volclip::Error when the mask is empty.
io::Mesh surfaceFromMask(const Mask& mask, const SurfaceOptions& options = {});

} // namespace volclip::segmentation
