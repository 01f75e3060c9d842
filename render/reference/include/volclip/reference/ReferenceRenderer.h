#pragma once

#include "volclip/io/Image.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Camera.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/TransferFunction.h"

namespace volclip::reference {

/// The CPU reference renderer: the GPU ray caster's sampling (trilinear as GL_LINEAR with
/// clamp-to-edge), transfer table lookup, shading and front-to-back compositing, computed
/// plainly per sample with no acceleration, so tests can use it as the oracle. No GL.
io::Image renderReference(const io::Volume& volume, const render::TransferFunction& tf,
                          const render::OrbitCamera& camera,
                          const render::RenderSettings& settings);

} // namespace volclip::reference
