#pragma once

#include "stages/RayCasterStage.h"

#include "volclip/io/Grid.h"
#include "volclip/render/BlockGrid.h"
#include "volclip/render/Overlay.h"

#include <cstdint>
#include <vector>

namespace volclip::render {

/// Overlays (OVERLAYS, overlay.glsl): volumes on grids of their own, each sampled trilinearly
/// from its own texture through its own voxel-from-world transform, coloured by its maps and
/// joined to the anatomy's samples (blend) or marched by a program of their own whose picture
/// goes over the anatomy's (on top: the OVERLAY_PASS program, RayCaster's second pass). Clipped
/// with the anatomy unless left whole (OVERLAY_CLIP_EXEMPT). MIP ignores overlays.
class OverlayStage final : public RayCasterStage {
public:
    /// Upload the overlays' values (8 bytes per voxel of each one's own grid) and colour maps,
    /// and find the blocks of `blocks` each one makes visible; empty: none. The values of the
    /// volumes uploaded last (the same objects) stay. Throws volclip::Error for more than
    /// kMaxOverlays, or an overlay larger than the GPU can hold.
    void set(const OverlaySet& overlays, const io::Grid& volumeGrid, const BlockGrid& blocks);
    void setEnabled(bool enabled) { enabled_ = enabled; }
    bool active(bool mip) const { return enabled_ && !overlays_.empty() && !mip; }
    /// Some overlay is shown on top: the frame takes the OVERLAY_PASS program too.
    bool needsOverlayPass(bool mip) const;
    /// Some overlay is left whole by the clip objects.
    bool showsClippedAway(bool mip) const override;
    /// The pixels (x0, y0, x1, y1) of a `size` viewport where an overlay shown on top can show:
    /// the screen rectangle of the blocks it makes visible (empty when there are none). The
    /// overlay pass draws there alone.
    glm::ivec4 onTopFootprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const;

    void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const override;
    void bind(const gl::Program& program, const ProgramShape& shape,
              const StageFrame& frame) const override;
    /// kOccupiedOverlay where a blended overlay shows, kOccupiedOverlayOnTop where one on top
    /// does.
    void addOccupancy(const StageVolume& volume,
                      std::vector<std::uint8_t>& occupied) const override;
    std::size_t gpuBytes() const override;

private:
    /// The overlays a program built for `shape` draws, one bit each.
    unsigned drawnBy(const ProgramShape& shape) const;

    std::vector<Overlay> overlays_;
    std::vector<gl::Texture> values_;
    gl::Texture colours_;
    std::vector<glm::mat4> textureFromVoxel_;
    std::vector<std::uint8_t> blockBits_; // per block of the volume's block grid
    // The world box of the blocks with kOccupiedOverlayOnTop, as the volume's voxel box
    // (onTopLow_ > onTopHigh_: none).
    glm::dmat4 worldFromVoxel_{1.0};
    glm::dvec3 onTopLow_{1.0};
    glm::dvec3 onTopHigh_{0.0};
    std::size_t bytes_ = 0;
    bool enabled_ = true;
};

/// The overlay bits (kOccupiedOverlay, kOccupiedOverlayOnTop) of each block of `blocks` on
/// `volumeGrid`: set where some sample in the block (or half a voxel past its faces) can take an
/// overlay's colour, by the largest |value| of the overlay voxels that its trilinear samples
/// there read. For empty-space skipping; the reference renderer needs none.
std::vector<std::uint8_t> overlayBlockBits(const OverlaySet& overlays, const io::Grid& volumeGrid,
                                           const BlockGrid& blocks);

} // namespace volclip::render
