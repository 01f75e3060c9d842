#pragma once

#include "stages/RayCasterStage.h"

#include "volclip/io/Grid.h"
#include "volclip/render/BlockGrid.h"
#include "volclip/render/Tags.h"
#include "volclip/render/TransferFunction.h"

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace volclip::render {

/// Volume tagging (paper §7): a tag volume whose tags select each sample's transfer table
/// (TAGS and its variants in tags.glsl), some of them left alone by the clip objects. MIP ignores
/// tags.
class TagStage final : public RayCasterStage {
public:
    /// Upload the tag volume (2 bytes per voxel of the volume's grid) and room for the tables;
    /// empty: no tags. Throws volclip::Error for more tags than the GPU holds.
    void set(const TagSet& tags, const io::Grid& volumeGrid, const BlockGrid& blocks);
    void setEnabled(bool enabled) { enabled_ = enabled; }
    bool present() const { return !tags_.empty(); }
    bool active(bool mip) const { return enabled_ && !tags_.empty() && !mip; }
    /// Some tags show where clip objects cut the volume away (TAG_CLIP_EXEMPT).
    bool showsClippedAway(bool mip) const override;

    /// The tables are baked again before the next frame.
    void transferFunctionChanged() override { tablesStep_ = -1.0f; }
    /// Bake and upload the tables for the frame's step if they are not for it already.
    void prepare(const StageFrame& frame) override;
    /// The tag bits of the block occupancy: kOccupiedTagged, kOccupiedHasTag.
    void addOccupancy(const StageVolume& volume,
                      std::vector<std::uint8_t>& occupied) const override;

    void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const override;
    void bind(const gl::Program& program, const ProgramShape& shape,
              const StageFrame& frame) const override;
    std::size_t gpuBytes() const override;

private:
    /// Texels hold two slices' tags (tags.glsl).
    bool slicePairs() const;

    TagSet tags_;
    io::Grid grid_;
    bool enabled_ = true;
    std::vector<std::uint16_t> gpuTagOf_; // tag -> its row on the GPU: clip-exempt tags last
    std::uint16_t firstUnclippedRow_ = 0;
    std::vector<std::vector<std::uint16_t>> tagsPerBlock_;
    gl::Texture tagTexture_;
    gl::Texture tablesTexture_;
    glm::dvec2 mapping_{0.0};
    float tablesStep_ = -1.0f;
};

} // namespace volclip::render
