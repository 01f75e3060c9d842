#pragma once

#include "volclip/render/RayCaster.h"
#include "volclip/scene/Scene.h"

namespace volclip::app {

/// Give the ray caster the scene's transfer function, clip objects, tags and fade field.
inline void uploadScene(render::RayCaster& rayCaster, const scene::Scene& scene)
{
    rayCaster.setTransferFunction(scene.tf);
    rayCaster.setClipSet(scene.clips);
    rayCaster.setTagSet(scene.tags);
    rayCaster.setFade(scene.fade);
}

} // namespace volclip::app
