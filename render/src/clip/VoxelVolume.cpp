#include "clip/VoxelVolume.h"

#include "clip/ScreenRect.h"

#include "volclip/gl/Texture3D.h"
#include "volclip/core/Error.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

namespace volclip::render {

namespace {

const ClipVolume& requireVolume(const ClipObject& object)
{
    if (!object.volume || object.volume->values.empty())
        throw Error(std::string(clipTechniqueName(object.technique)) + " needs a clip volume");
    return *object.volume;
}

} // namespace

VoxelVolume::VoxelVolume(const ClipObject& object)
{
    clipVolumeInsideBox(requireVolume(object), insideLow_, insideHigh_);
}

void VoxelVolume::upload(glm::ivec3 dims, const void* values, GLint filter, glm::vec3 scale,
                         glm::vec3 offset)
{
    // Outside the texture: outside the clip object.
    texture_ = gl::createTexture3D(dims, GL_R8, GL_RED, GL_UNSIGNED_BYTE, values,
                                   {filter, GL_CLAMP_TO_BORDER, glm::vec4(0.0f)});
    scale_ = scale;
    offset_ = offset;
    gpuBytes_ += std::size_t(dims.x) * dims.y * dims.z;
}

void VoxelVolume::addDefines(const ClipSet&, std::vector<std::string>& defines) const
{
    addDefine(defines, "CLIP_ANY_VOXEL");
}

void VoxelVolume::bind(const ClipObject& object, std::size_t index, const gl::Program& program,
                       const io::Grid& volumeGrid, GLuint linearSampler) const
{
    const std::string at = uniformIndex(index);
    const io::Grid& clipGrid = object.volume->grid;
    // The same matrices as the reference's (render/core ClipTransforms.h).
    const ClipObjectTransforms transforms = clipObjectTransforms(object, volumeGrid);
    // The texture may hold only the inside box (distance objects): its coordinates.
    const glm::mat4 lookupFromClipTexture =
        glm::translate(glm::mat4(1.0f), offset_) * glm::scale(glm::mat4(1.0f), scale_);
    const glm::mat4 lookupFromVoxel = lookupFromClipTexture * transforms.clipTextureFromVoxel;
    glProgramUniformMatrix4fv(program.id(),
                              gl::uniformLocation(program, "clipTextureFromVoxel" + at), 1,
                              GL_FALSE, glm::value_ptr(lookupFromVoxel));
    glProgramUniformMatrix3fv(program.id(),
                              gl::uniformLocation(program, "clipWorldGradientFromTexture" + at), 1,
                              GL_FALSE, glm::value_ptr(transforms.worldGradientFromTexture));
    glBindTextureUnit(bindingNumber(Binding::ClipVolumes, index), texture_.id());
    // The same texture, trilinear, for the clip surface normal.
    glBindTextureUnit(bindingNumber(Binding::ClipLinear, index), texture_.id());
    glBindSampler(bindingNumber(Binding::ClipLinear, index), linearSampler);
    bindTechnique(object, index, program, transforms);
    // Central differences kClipGradientReach clip voxels to each side, in lookup coordinates,
    // and the factor that makes them per clip texture coordinate.
    const glm::vec3 clipDims(clipGrid.dims);
    const glm::vec3 gradientStep = kClipGradientReach / clipDims * scale_;
    glProgramUniform3fv(program.id(), gl::uniformLocation(program, "clipGradientStep" + at), 1,
                        glm::value_ptr(gradientStep));
    glProgramUniform3fv(program.id(), gl::uniformLocation(program, "clipGradientScale" + at), 1,
                        glm::value_ptr(clipDims));
    const glm::vec3 insideLow = insideLow_ * scale_ + offset_;
    const glm::vec3 insideHigh = insideHigh_ * scale_ + offset_;
    glProgramUniform3fv(program.id(), gl::uniformLocation(program, "clipInsideLow" + at), 1,
                        glm::value_ptr(insideLow));
    glProgramUniform3fv(program.id(), gl::uniformLocation(program, "clipInsideHigh" + at), 1,
                        glm::value_ptr(insideHigh));
}

glm::ivec4 VoxelVolume::footprint(const ClipObject& object, const glm::dmat4& clipFromWorld,
                                  glm::ivec2 size) const
{
    if (!glm::all(glm::lessThan(insideLow_, insideHigh_))) return glm::ivec4(0); // all outside
    // The inside box in clip voxels (texture coordinates are voxel corners).
    const glm::dvec3 dims(object.volume->grid.dims);
    const glm::dvec3 low = glm::dvec3(insideLow_) * dims - 0.5;
    const glm::dvec3 high = glm::dvec3(insideHigh_) * dims - 0.5;
    return screenRect(clipFromWorld * object.worldFromObject * object.volume->grid.worldFromVoxel,
                      low, high, size);
}

std::size_t VoxelVolume::gpuBytes(const ClipObject& object) const
{
    // A mesh that comes with the object (for the reference's exact clipping) is counted too, as
    // the ray caster always has, though a voxel technique does not upload it.
    const std::size_t mesh =
        object.mesh ? object.mesh->positions.size() * 12 + object.mesh->triangles.size() * 12 : 0;
    return gpuBytes_ + mesh;
}

} // namespace volclip::render
