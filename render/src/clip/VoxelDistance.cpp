#include "clip/VoxelDistance.h"

#include <cmath>

namespace volclip::render {

namespace {

/// For the sphere tracing of clip.glsl: the ray parameter (volume voxels) along which a distance
/// volume's value can change by 1 at most. The value is 0.5 - d / (2 bandMm), so it changes by
/// 1 over 2 bandMm of object distance; the trilinear interpolant of a distance field changes by
/// at most one spacing per spacing along each axis, so by sqrt(3) times the distance moved at
/// most; one volume voxel of t moves at most the largest singular value of objectFromVoxel.
double safeTPerValue(const ClipObject& object, const glm::dmat4& objectFromVoxel)
{
    if (!(object.volume->bandMm > 0.0f)) return 0.0;
    const glm::dmat3 m = glm::dmat3(objectFromVoxel);
    // Largest singular value by power iteration on m^T m, then 1 % to spare.
    const glm::dmat3 mtm = glm::transpose(m) * m;
    glm::dvec3 v(1.0, 0.7, 0.3);
    double eigen = 0.0;
    for (int iteration = 0; iteration < 64; ++iteration) {
        const glm::dvec3 w = mtm * v;
        eigen = glm::length(w);
        if (!(eigen > 0.0)) return 0.0;
        v = w / eigen;
    }
    const double sigmaMax = std::sqrt(eigen) * 1.01;
    return 2.0 * double(object.volume->bandMm) / (std::sqrt(3.0) * sigmaMax);
}

} // namespace

VoxelDistance::VoxelDistance(const ClipObject& object)
    : VoxelVolume(object), bandMm_(object.volume->bandMm)
{
    // §6 distance volume, trilinear: only its inside box (and a margin).
    const ClipBoxField field = clipBoxField(*object.volume);
    if (!field.empty()) {
        upload(field.dims, field.values.data(), GL_LINEAR, field.scale, field.offset);
    } else { // nothing inside: a texel of outside
        const std::uint8_t outside = 0;
        upload(glm::ivec3(1), &outside, GL_LINEAR);
    }
}

void VoxelDistance::addDefines(const ClipSet& clips, std::vector<std::string>& defines) const
{
    VoxelVolume::addDefines(clips, defines);
    // Without a band the distance is not known: no skipping.
    if (bandMm_ > 0.0f) addDefine(defines, "CLIP_VOXEL_SKIPS");
}

void VoxelDistance::bindTechnique(const ClipObject& object, std::size_t index,
                                  const gl::Program& program,
                                  const ClipObjectTransforms& transforms) const
{
    glProgramUniform1f(program.id(),
                       gl::uniformLocation(program, "clipSafeTPerValue" + uniformIndex(index)),
                       float(safeTPerValue(object, transforms.objectFromVoxel)));
}

} // namespace volclip::render
