#pragma once

#include "volclip/io/Image.h"
#include "volclip/io/Volume.h"
#include "volclip/render/Camera.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/TransferFunction.h"

#include "volclip/io/LabelMap.h"

#include <optional>
#include <string>
#include <vector>

namespace volclip::app {

/// What one VTK peer run measured.
struct PeerRun {
    /// Wall time of each timed frame in seconds, each one finished on the GPU (after one
    /// untimed warm-up frame).
    std::vector<double> frameSeconds;
    /// GL_RENDERER of the context VTK rendered with.
    std::string glRenderer;
    /// RGBA8 read back from the last timed frame, rows top to bottom, alpha 255.
    io::Image lastFrame;
};

/// What VTK clips or masks beyond the plain scene (the rows of `bench --vs-vtk`).
struct PeerClipping {
    /// A clipping plane through `planeOriginMm` (world): VTK keeps the side `planeNormal`
    /// points to.
    std::optional<glm::dvec3> planeOriginMm;
    glm::dvec3 planeNormal{1.0, 0.0, 0.0};
    /// A label-map mask on the volume's grid (vtkGPUVolumeRayCastMapper::SetMaskTypeToLabelMap,
    /// at most 255 labels: VTK's masks are 8-bit): voxels of label i > 0 are classified by
    /// labelTfs[i - 1] (vtkVolumeProperty::SetLabelColor, SetLabelScalarOpacity), those of 0 by
    /// the base transfer function.
    const io::LabelMap* labels = nullptr;
    std::vector<render::TransferFunction> labelTfs;
};

/// Make sure an X display exists for VTK (Debian's VTK renders through GLX only). When DISPLAY
/// is unset, or names a local display nobody listens on, starts `Xvfb` from PATH on a free
/// display number, exports DISPLAY and keeps the server running until process exit. Idempotent.
/// Throws volclip::Error (saying to install xvfb) when no display can be had.
void ensureXDisplay();

/// Render `frames` timed frames of `volume` with vtkGPUVolumeRayCastMapper in an offscreen
/// render window of settings.size: the same transfer function, sample distance (stepVoxels *
/// smallest spacing), opacity unit distance (smallest spacing, as our opacity is per voxel
/// length), shading, lighting, background and camera as volclip's ray caster. Timed frame i uses
/// `camera` turned by i * azimuthStepDeg of azimuth, so the last frame is at
/// (frames - 1) * azimuthStepDeg. Calls ensureXDisplay() first. Creates and destroys its own GLX
/// context and needs no current one; it leaves none current, so a caller with its own (EGL)
/// context makes that current again afterwards. Throws volclip::Error when VTK cannot create a
/// usable context or reports an error while rendering.
PeerRun renderWithVtk(const io::Volume& volume, const render::TransferFunction& tf,
                      const render::OrbitCamera& camera, const render::RenderSettings& settings,
                      int frames, double azimuthStepDeg, const PeerClipping& clipping = {});

} // namespace volclip::app
