#include "stages/FadeStage.h"

#include "volclip/gl/Debug.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/core/Error.h"
#include "volclip/render/Bindings.h"

#include <glm/gtc/type_ptr.hpp>

namespace volclip::render {

void FadeStage::set(const FadeField& fade, const io::Grid& volumeGrid)
{
    texture_ = {};
    dims_ = glm::ivec3(0);
    if (fade.empty()) return;
    VOLCLIP_CHECK(fade.weights.size() == fade.grid.voxelCount());
    const glm::ivec3 dims = fade.grid.dims;
    texture_ = gl::createTexture3D(dims, GL_R8, GL_RED, GL_UNSIGNED_BYTE, fade.weights.data(),
                                   {GL_LINEAR, GL_CLAMP_TO_EDGE});
    gl::throwOnGlError("uploading the fade field");
    dims_ = dims;
    textureFromVoxel_ = glm::mat4(fadeTextureFromVoxel(fade, volumeGrid));
}

void FadeStage::addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const
{
    if (active(shape.mip) && !shape.overlayPass) defines.emplace_back("FADE");
}

void FadeStage::bind(const gl::Program& program, const ProgramShape& shape,
                     const StageFrame& frame) const
{
    if (!active(frame.mip) || shape.overlayPass) return;
    glProgramUniformMatrix4fv(program.id(), gl::uniformLocation(program, "fadeTextureFromVoxel"), 1,
                              GL_FALSE, glm::value_ptr(textureFromVoxel_));
    glBindTextureUnit(bindingNumber(Binding::Fade), texture_.id());
}

std::size_t FadeStage::gpuBytes() const
{
    return std::size_t(dims_.x) * dims_.y * dims_.z;
}

} // namespace volclip::render
