#pragma once

#include "clip/ClipPart.h"

#include "volclip/render/ClipTransforms.h"

namespace volclip::render {

/// The voxel-volume family (paper §6): a clip volume on its own grid, looked up per sample
/// through one matrix that carries the clip transform (so moving the object is free), only
/// inside the box of its inside voxels; its gradient is the clip surface's normal. A technique
/// says what texture it uploads (in its constructor) and what else it binds; the rest is here.
class VoxelVolume : public ClipPart {
public:
    static constexpr ClipFamily kFamily = ClipFamily::VoxelVolume;
    ClipFamily family() const final { return kFamily; }
    void addDefines(const ClipSet& clips, std::vector<std::string>& defines) const override;
    void bind(const ClipObject& object, std::size_t index, const gl::Program& program,
              const io::Grid& volumeGrid, GLuint linearSampler) const final;
    glm::ivec4 footprint(const ClipObject& object, const glm::dmat4& clipFromWorld,
                         glm::ivec2 size) const final;
    std::size_t gpuBytes(const ClipObject& object) const final;

protected:
    /// Finds the inside box (throws volclip::Error without a clip volume).
    explicit VoxelVolume(const ClipObject& object);

    /// The technique's own uniforms and textures for object `index`.
    virtual void bindTechnique(const ClipObject& object, std::size_t index,
                               const gl::Program& program,
                               const ClipObjectTransforms& transforms) const = 0;

    /// The texture the lookups sample (outside it: outside the object), with GL_NEAREST or
    /// GL_LINEAR; it covers clip texture coordinates c at c * scale + offset.
    void upload(glm::ivec3 dims, const void* values, GLint filter,
                glm::vec3 scale = glm::vec3(1.0f), glm::vec3 offset = glm::vec3(0.0f));
    const gl::Texture& texture() const { return texture_; }
    /// Bytes of the technique's uploads beyond the texture.
    void addGpuBytes(std::size_t bytes) { gpuBytes_ += bytes; }

private:
    gl::Texture texture_;
    glm::vec3 scale_{1.0f}; // lookup coordinates from the clip volume's texture coordinates
    glm::vec3 offset_{0.0f};
    glm::vec3 insideLow_{1.0f}; // texture coordinates of the clip volume's inside box
    glm::vec3 insideHigh_{0.0f};
    std::size_t gpuBytes_ = 0;
};

} // namespace volclip::render
