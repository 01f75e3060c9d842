#pragma once

#include "volclip/scene/SceneSpec.h"

#include <string>
#include <vector>

namespace volclip::scene {

/// The six views radiology and 3D Slicer offer: the camera looks at the patient from that side.
/// The viewer's `view SIDE` and keys 1-6, and `volclip batch --views`.
enum class StandardView { Anterior, Posterior, Left, Right, Superior, Inferior };
const std::vector<std::string>& standardViewNames();     ///< "anterior", ... in enum order
StandardView parseStandardView(const std::string& name); ///< throws Error

/// The camera looking from that side: its azimuth and elevation set, the rest (zoom, target,
/// frame, view-up) kept. From above and below, anterior is up in the picture, as in 3D Slicer.
void applyStandardView(CameraSpec& camera, StandardView view);

} // namespace volclip::scene
