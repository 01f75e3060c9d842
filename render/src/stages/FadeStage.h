#pragma once

#include "stages/RayCasterStage.h"

#include "volclip/io/Grid.h"
#include "volclip/render/Fade.h"

#include <glm/glm.hpp>

namespace volclip::render {

/// Smooth fading (paper §7): every sample's opacity scaled by the fade field's weight, looked up
/// trilinearly on the field's own grid (FADE, fade.glsl). MIP ignores it.
class FadeStage final : public RayCasterStage {
public:
    /// Upload the field (1 byte per voxel of its grid) for a volume on `volumeGrid`; empty: none.
    void set(const FadeField& fade, const io::Grid& volumeGrid);
    void setEnabled(bool enabled) { enabled_ = enabled; }
    bool active(bool mip) const { return enabled_ && texture_ && !mip; }

    void addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const override;
    void bind(const gl::Program& program, const ProgramShape& shape,
              const StageFrame& frame) const override;
    std::size_t gpuBytes() const override;

private:
    gl::Texture texture_;
    glm::ivec3 dims_{0};
    glm::mat4 textureFromVoxel_{1.0f};
    bool enabled_ = true;
};

} // namespace volclip::render
