#include "clip/VoxelBinary.h"

#include "volclip/gl/Texture3D.h"

#include <algorithm>
#include <utility>

namespace volclip::render {

namespace {

/// Binary clip volumes, per block of kClipBlockVoxels^3 voxels: 0 where the block holds both
/// states, else its Chebyshev distance in blocks to the nearest such block (at most 255). A
/// block's state counts a voxel of border, so that any lookup in the block agrees with it however
/// its coordinates round, and so that two neighbouring blocks of one state each share it: all
/// blocks less than the distance away are of this block's state, and a march through the clip
/// volume jumps over that cube of blocks (clip_voxel_binary.glsl, uniformBlockT). Voxels past
/// the grid count as outside (the texture's border).
std::vector<std::uint8_t> binaryClipBlocks(const ClipVolume& volume, glm::ivec3& blockDims)
{
    const glm::ivec3 dims = volume.grid.dims;
    blockDims = (dims + kClipBlockVoxels - 1) / kClipBlockVoxels;
    const auto at = [&](int x, int y, int z) {
        return (std::size_t(z) * blockDims.y + y) * blockDims.x + x;
    };
    std::vector<int> distance(std::size_t(blockDims.x) * blockDims.y * blockDims.z);
    for (int bz = 0; bz < blockDims.z; ++bz)
        for (int by = 0; by < blockDims.y; ++by)
            for (int bx = 0; bx < blockDims.x; ++bx) {
                const glm::ivec3 first = glm::ivec3(bx, by, bz) * kClipBlockVoxels - 1;
                const glm::ivec3 last = first + kClipBlockVoxels + 1;
                bool inside = false;
                bool outside = glm::any(glm::lessThan(first, glm::ivec3(0))) ||
                               glm::any(glm::greaterThanEqual(last, dims));
                const glm::ivec3 low = glm::max(first, glm::ivec3(0));
                const glm::ivec3 high = glm::min(last, dims - 1);
                for (int z = low.z; z <= high.z && !(inside && outside); ++z)
                    for (int y = low.y; y <= high.y; ++y)
                        for (int x = low.x; x <= high.x; ++x)
                            (volume.values[volume.grid.index(x, y, z)] > 127 ? inside : outside) =
                                true;
                distance[at(bx, by, bz)] = inside && outside ? 0 : 255;
            }
    // The Chebyshev distance transform in two raster passes, each over the 13 neighbours already
    // visited (exact for unit steps to all 26 neighbours).
    for (const int pass : {1, -1}) {
        const auto range = [&](int n) { return pass > 0 ? std::pair{0, n} : std::pair{n - 1, -1}; };
        const auto [z0, z1] = range(blockDims.z);
        const auto [y0, y1] = range(blockDims.y);
        const auto [x0, x1] = range(blockDims.x);
        for (int z = z0; z != z1; z += pass)
            for (int y = y0; y != y1; y += pass)
                for (int x = x0; x != x1; x += pass) {
                    int& d = distance[at(x, y, z)];
                    for (int dz = -1; dz <= 0; ++dz)
                        for (int dy = -1; dy <= 1; ++dy)
                            for (int dx = -1; dx <= 1; ++dx) {
                                if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;
                                const glm::ivec3 n(x + pass * dx, y + pass * dy, z + pass * dz);
                                if (glm::any(glm::lessThan(n, glm::ivec3(0))) ||
                                    glm::any(glm::greaterThanEqual(n, blockDims)))
                                    continue;
                                d = std::min(d, distance[at(n.x, n.y, n.z)] + 1);
                            }
                }
    }
    return std::vector<std::uint8_t>(distance.begin(), distance.end());
}

} // namespace

VoxelBinary::VoxelBinary(const ClipObject& object) : VoxelVolume(object)
{
    // §6 binary volume, nearest, and its blocks of one state.
    const ClipVolume& volume = *object.volume;
    upload(volume.grid.dims, volume.values.data(), GL_NEAREST);
    glm::ivec3 blockDims;
    const std::vector<std::uint8_t> blocks = binaryClipBlocks(volume, blockDims);
    blocks_ = gl::createTexture3D(blockDims, GL_R8UI, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                                  blocks.data(), {GL_NEAREST, GL_CLAMP_TO_EDGE});
    addGpuBytes(blocks.size());
}

void VoxelBinary::addDefines(const ClipSet& clips, std::vector<std::string>& defines) const
{
    VoxelVolume::addDefines(clips, defines);
    addDefine(defines, "CLIP_VOXEL_SKIPS");
}

void VoxelBinary::bindTechnique(const ClipObject&, std::size_t index, const gl::Program&,
                                const ClipObjectTransforms&) const
{
    glBindTextureUnit(bindingNumber(Binding::ClipBlocks, index), blocks_.id());
}

} // namespace volclip::render
