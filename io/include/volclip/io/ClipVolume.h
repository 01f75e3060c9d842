#pragma once

#include "volclip/io/Grid.h"

#include <cstdint>
#include <vector>

namespace volclip::io {

/// A clip volume (paper §6) as the segmentation makes it and the GPU samples it: 1 byte per voxel
/// on its own grid (independent of the volume's, paper §7). Binary (`distance` false): 255
/// inside, 0 outside, sampled nearest. Distance: 0.5 - d / (2 bandMm) mapped to 0..255 (d the
/// signed distance in mm, negative inside), so 0.5 is the surface and larger is inside, sampled
/// trilinearly and compared with 0.5.
struct ClipVolume {
    Grid grid;
    std::vector<std::uint8_t> values;
    bool distance = true;
    /// Distance volumes: the band of the mapping, so the GPU can skip ahead by the distance to
    /// the surface; 0: unknown, no skipping.
    float bandMm = 0.0f;
};

} // namespace volclip::io
