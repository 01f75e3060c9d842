#pragma once

// GlObject.h, BlockGrid.h and RayGeometry.h are not needed here; they stay for the code that
// has long taken GL and those types through this header.
#include "volclip/gl/GlObject.h"
#include "volclip/io/Image.h"
#include "volclip/io/Volume.h"
#include "volclip/render/BlockGrid.h"
#include "volclip/render/Camera.h"
#include "volclip/render/ClipObject.h"
#include "volclip/render/Fade.h"
#include "volclip/render/Overlay.h"
#include "volclip/render/RayGeometry.h"
#include "volclip/render/RenderSettings.h"
#include "volclip/render/Tags.h"
#include "volclip/render/TransferFunction.h"

#include <glm/glm.hpp>

#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace volclip::render {

/// A frame drawn as bands of rows, bottom to top, each submitted before the next (RayCaster::draw),
/// so that another context's small frame (the viewer's interface) can run between the bands:
/// Mesa's llvmpipe rasterizes the scenes of all contexts in one queue, and one large frame would
/// hold it up for its whole length. On a GPU a band costs a few more draw calls. `firstRows`: the
/// first band's rows (0: one band of all the rows); after each band, `afterBand(rowsDone, rows)`
/// may wait for it (glFinish) and returns the next band's rows, or 0 to leave the rest of the
/// frame undrawn (a newer frame supersedes it). Band edges fall on multiples of 4 rows.
struct DrawInBands {
    int firstRows = 0;
    std::function<int(int rowsDone, int rows)> afterBand;
};

/// The GPU ray caster (OpenGL 4.5 core): entry and exit from the volume box, a fixed step in
/// voxel units, front-to-back compositing with early ray termination, empty-space skipping
/// over a min-max block grid, optional gradient shading, or maximum intensity projection.
/// Every member function requires the context current at construction to be current.
/// Input the GPU cannot take by its stated limits (a volume larger than its largest 3D texture,
/// more tags than texture layers) throws volclip::Error; a shader that does not build, a GL
/// error such as GL_OUT_OF_MEMORY after an upload or allocation, or an incomplete framebuffer
/// throws volclip::InternalError (a bug or a driver limit; the CLI's exit code 3).
class RayCaster {
public:
    /// Uploads the volume (16-bit normalized 3D texture) and its block grid. A volume larger than
    /// the GPU memory the driver reports free (gl::reportedFreeGpuBytes), or one whose texture
    /// allocation fails with GL_OUT_OF_MEMORY, is uploaded downsampled by 2, 4 or 8 per axis with
    /// a warning (warnings()); past that, volclip::Error.
    explicit RayCaster(const io::Volume& volume);
    ~RayCaster();
    RayCaster(const RayCaster&) = delete;
    RayCaster& operator=(const RayCaster&) = delete;

    /// Re-bakes the transfer table and the block occupancy (cheap; no volume upload).
    void setTransferFunction(const TransferFunction& tf);

    /// Clip objects for the following frames (uploads meshes and clip volumes; a change of
    /// transform alone is cheap: call again, or use setClipTransform). Empty: no clipping.
    void setClipSet(const ClipSet& clips);
    /// Volume tagging (paper §7): each sample takes its tag's transfer function (uploads the
    /// tag volume, 2 bytes per voxel). Empty: no tags. MIP ignores tags.
    void setTagSet(const TagSet& tags);
    /// Render with or without the tags, keeping them uploaded (default: with).
    void setTagsEnabled(bool enabled);

    /// Smooth fading (paper §7): every sample's opacity scaled by the fade field's weight
    /// (uploads it, 1 byte per voxel of its own grid). Empty: no fading. MIP ignores it.
    void setFade(const FadeField& fade);
    void setFadeEnabled(bool enabled);

    /// Overlays (volumes on grids of their own, in colour): each sampled trilinearly from its own
    /// texture (8 bytes per voxel of its grid) through its own transform, blended into the
    /// anatomy's samples or composited over its picture (OverlayMode), clipped with it unless
    /// left whole. Empty: none. MIP ignores them. Throws volclip::Error for more than
    /// kMaxOverlays or an overlay the GPU cannot hold.
    void setOverlays(const OverlaySet& overlays);
    /// Render with or without the overlays, keeping them uploaded (default: with).
    void setOverlaysEnabled(bool enabled);

    /// Render with or without the clip set, keeping it uploaded (default: with). For side by
    /// side timings, and for a viewer's "clipping off" switch.
    void setClipEnabled(bool enabled);
    /// Pixels whose rays miss every clip object (outside the screen rectangles of their boxes)
    /// are drawn, in a cut, by the program without clipping, and in a probe not at all (they
    /// show the background), unless tags exempt from clipping or MIP need them. Default on; the
    /// pictures are the same, and off is for checking that.
    void setClipFootprintEnabled(bool enabled);
    /// The pixels (x0, y0, x1, y1) of the last frame's viewport that took the clip program.
    glm::ivec4 lastClipFootprint() const;
    /// Probe or cut, and the clip surface overlay, without re-uploading anything.
    void setClipAppearance(ClipMode mode, float overlayOpacity, bool overlayWireframe);
    /// Move the clip planes without re-uploading anything (they are uniforms); as many as the
    /// clip set has.
    void setClipPlanes(const std::vector<ClipPlane>& planes);
    /// Move one clip object without re-uploading anything (§6 affine clip transform).
    void setClipTransform(std::size_t object, const glm::dmat4& worldFromObject);
    /// Depth-peel layers per object in the last frame, and whether the cap was reached.
    std::vector<int> clipLayerCounts() const;
    bool clipPeelCapReached() const;
    /// What the user should hear about the upload: a volume the GPU could not hold, shown
    /// downsampled (a volume it cannot hold even downsampled by 8 throws volclip::Error).
    const std::vector<std::string>& warnings() const;

    /// Render into the bound draw framebuffer, inside `viewport` (x, y, width, height).
    void draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport);
    /// The same in bands of rows (the ray-cast compositor; the slicing compositor draws whole);
    /// false when `bands.afterBand` left the frame unfinished. One band draws what draw() does.
    bool draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport,
              const DrawInBands& bands);

    /// Render offscreen at settings.size and read the picture back.
    io::Image render(const OrbitCamera& camera, const RenderSettings& settings);
    /// The same drawn in bands of rows (draw with DrawInBands), so that a caller can wait for
    /// each band and stop a long frame between them: the picture render() gives, byte for
    /// byte, or nothing when `bands.afterBand` left the frame unfinished.
    std::optional<io::Image> render(const OrbitCamera& camera, const RenderSettings& settings,
                                    const DrawInBands& bands);

    /// Render offscreen without reading back, and wait until the GPU has finished (for timing).
    void renderAndWait(const OrbitCamera& camera, const RenderSettings& settings);

    /// Bytes of GPU memory held by textures and framebuffers of this ray caster.
    std::size_t gpuBytes() const;

private:
    /// The volume's textures, the stages (clip objects, tags, fading, slicing) and the programs
    /// (RayCaster.cpp).
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace volclip::render
