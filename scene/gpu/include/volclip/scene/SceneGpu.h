#pragma once

#include "volclip/render/RayCaster.h"
#include "volclip/scene/Scene.h"

namespace volclip::scene {

/// Give the ray caster the scene's transfer function, clip objects, tags, fade field and overlays.
/// Needs the ray caster's GL context current.
inline void uploadScene(render::RayCaster& rayCaster, const Scene& scene)
{
    rayCaster.setTransferFunction(scene.tf);
    rayCaster.setClipSet(scene.clips);
    rayCaster.setTagSet(scene.tags);
    rayCaster.setFade(scene.fade);
    rayCaster.setOverlays(scene.overlays);
}

} // namespace volclip::scene
