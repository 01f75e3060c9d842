#pragma once

#include "volclip/io/LabelMap.h"
#include "volclip/io/LabelTable.h"
#include "volclip/io/Volume.h"

namespace volclip::io {

/// A deterministic MR-like head phantom: skin, skull, CSF, grey and white matter, two ventricles
/// and two "hippocampus" blobs, with a matching label map and label table. 1 mm voxels, the
/// grid centred on the world origin, RAS axes. `size` is the number of voxels along each axis.
struct Phantom {
    Volume volume;
    LabelMap labels;
    LabelTable table;
};

Phantom makePhantom(int size = 96);

} // namespace volclip::io
