#include "stages/TagStage.h"

#include "volclip/gl/Debug.h"
#include "volclip/gl/Memory.h"
#include "volclip/core/Error.h"
#include "volclip/io/ReadLimits.h"
#include "volclip/render/Bindings.h"

#include <algorithm>

namespace volclip::render {

namespace {

/// The tag textures of `a` serve `b`: the same tag volume, the same tags clipped, the same
/// boundaries (what the texels encode). Colours, opacities, visibility and transfer functions
/// live in the tables alone.
bool sameTexels(const TagSet& a, const TagSet& b)
{
    if (a.tags != b.tags || a.smoothBoundaries != b.smoothBoundaries ||
        a.styles.size() != b.styles.size() || a.untagged.clipped != b.untagged.clipped)
        return false;
    for (std::size_t i = 0; i < a.styles.size(); ++i)
        if (a.styles[i].clipped != b.styles[i].clipped) return false;
    return true;
}

} // namespace

void TagStage::set(const TagSet& tags, const io::Grid& volumeGrid, const BlockGrid& blocks)
{
    // A new look of the same tags (a movie fading them in, the viewer's opacity slider): new
    // tables, and no upload of the tag volume.
    if (!tags.empty() && tagTexture_ && grid_.dims == volumeGrid.dims && sameTexels(tags_, tags)) {
        tags_ = tags;
        tablesStep_ = -1.0f;
        return;
    }
    tags_ = tags;
    grid_ = volumeGrid;
    tablesStep_ = -1.0f;
    tagTexture_ = {};
    tablesTexture_ = {};
    tagsPerBlock_.clear();
    if (tags.empty()) return;
    const io::LabelMap& map = *tags.tags;
    VOLCLIP_CHECK(map.grid.dims == grid_.dims);
    const int count = int(tags.styles.size());
    GLint maxLayers = 0;
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxLayers);
    if (count > kMaxTags || count + 1 > maxLayers)
        throw Error(std::to_string(count) + " tags are more than this GPU can hold (" +
                    std::to_string(std::min(kMaxTags, int(maxLayers) - 1)) + ")");
    // Tags that clip objects leave alone get the last rows, so one comparison tells them apart.
    gpuTagOf_.assign(std::size_t(count) + 1, 0);
    firstUnclippedRow_ = 0;
    std::uint16_t row = 1;
    for (int pass = 0; pass < 2; ++pass)
        for (int tag = 1; tag <= count; ++tag)
            if (tags.styles[std::size_t(tag - 1)].clipped == (pass == 0)) {
                if (pass == 1 && firstUnclippedRow_ == 0) firstUnclippedRow_ = row;
                gpuTagOf_[std::size_t(tag)] = row++;
            }
    if (firstUnclippedRow_ == 0) firstUnclippedRow_ = row;
    // Texels: the tag's row; for smooth boundaries with up to kMaxSlicePairTags tags, in the
    // kTagPairBits above it also the row of the voxel one slice up (the last slice repeats
    // itself, as clamping to the edge would), so that one gather reads a whole cell (tags.glsl).
    const glm::ivec3 dims = grid_.dims;
    const bool pairs = slicePairs();
    std::vector<std::uint16_t> texels(map.labels.size());
    for (int z = 0; z < dims.z; ++z)
        for (int y = 0; y < dims.y; ++y)
            for (int x = 0; x < dims.x; ++x) {
                const std::uint16_t tag = map.labels[grid_.index(x, y, z)];
                VOLCLIP_CHECK(tag <= count);
                std::uint16_t texel = gpuTagOf_[tag];
                if (pairs) {
                    const std::uint16_t up =
                        map.labels[grid_.index(x, y, std::min(z + 1, dims.z - 1))];
                    texel = std::uint16_t(texel | gpuTagOf_[up] << kTagPairBits);
                }
                texels[grid_.index(x, y, z)] = texel;
            }
    // The tags are not downsampled as the volume may be (a label's voxels are exact): what the
    // GPU cannot hold is refused as input too large for it, not an internal error.
    const std::uint64_t bytes = std::uint64_t(texels.size()) * sizeof(std::uint16_t);
    const auto tooLarge = [&](const std::string& why) {
        throw Error("the GPU cannot hold the tag volume (" + io::memorySizeText(bytes) + " for " +
                    std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                    std::to_string(dims.z) + " voxels" + why +
                    "); render without tags, or with a smaller volume");
    };
    if (const auto free = gl::reportedFreeGpuBytes(); free && bytes > *free)
        tooLarge(", " + io::memorySizeText(*free) + " free as reported");
    // A 2D array (the slices as layers): the shader gathers 2 x 2 voxels at once (tags.glsl).
    tagTexture_ = gl::createTexture(GL_TEXTURE_2D_ARRAY);
    glTextureStorage3D(tagTexture_.id(), 1, GL_R16UI, dims.x, dims.y, dims.z);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(tagTexture_.id(), 0, 0, 0, 0, dims.x, dims.y, dims.z, GL_RED_INTEGER,
                        GL_UNSIGNED_SHORT, texels.data());
    glTextureParameteri(tagTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(tagTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTextureParameteri(tagTexture_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(tagTexture_.id(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    tablesTexture_ = gl::createTexture(GL_TEXTURE_1D_ARRAY);
    glTextureStorage2D(tablesTexture_.id(), 1, GL_RGBA32F, kTransferTableSize, count + 1);
    glTextureParameteri(tablesTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(tablesTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(tablesTexture_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    try {
        gl::throwOnGlError("uploading the tag volume");
    } catch (const gl::GpuOutOfMemory&) {
        tagTexture_ = {};
        tablesTexture_ = {};
        tooLarge(", GL_OUT_OF_MEMORY");
    }
    tagsPerBlock_ = blocks.tagsPerBlock(map);
}

bool TagStage::slicePairs() const
{
    return tags_.smoothBoundaries && tags_.styles.size() <= std::size_t(kMaxSlicePairTags);
}

bool TagStage::showsClippedAway(bool mip) const
{
    return active(mip) &&
           (!tags_.untagged.clipped || firstUnclippedRow_ <= std::uint16_t(tags_.styles.size()));
}

void TagStage::prepare(const StageFrame& frame)
{
    const float step = frame.step;
    if (!active(frame.mip) || step == tablesStep_) return;
    const TagTables tables = bakeTagTables(frame.volume.tf, tags_, kTransferTableSize);
    mapping_ = tables.rows[0].coordinateMapping(frame.volume.scale, frame.volume.offset);
    for (std::size_t tag = 0; tag < tables.rows.size(); ++tag) {
        const TransferTable corrected = correctedForStep(tables.rows[tag], step);
        glTextureSubImage2D(tablesTexture_.id(), 0, 0, GLint(gpuTagOf_[tag]), kTransferTableSize, 1,
                            GL_RGBA, GL_FLOAT, corrected.rgba.data());
    }
    tablesStep_ = step;
}

void TagStage::addOccupancy(const StageVolume& volume, std::vector<std::uint8_t>& occupied) const
{
    if (tags_.empty()) return;
    const TagTables tables = bakeTagTables(volume.tf, tags_, kTransferTableSize);
    const std::vector<std::uint8_t> tagged =
        volume.blocks.occupancy(volume.scale, volume.offset, tables.rows, tagsPerBlock_);
    for (std::size_t b = 0; b < occupied.size(); ++b) {
        const std::vector<std::uint16_t>& present = tagsPerBlock_[b];
        const bool anyTag = !present.empty() && present.back() != 0;
        occupied[b] = std::uint8_t(occupied[b] | (tagged[b] != 0 ? kOccupiedTagged : 0u) |
                                   (anyTag ? kOccupiedHasTag : 0u));
    }
}

void TagStage::addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const
{
    if (shape.overlayPass) return;
    if (!active(shape.mip)) return;
    defines.emplace_back("TAGS");
    if (tags_.smoothBoundaries) defines.emplace_back("TAG_SMOOTH");
    if (slicePairs()) defines.emplace_back("TAG_SLICE_PAIRS");
    if (shape.withClip && showsClippedAway(shape.mip)) defines.emplace_back("TAG_CLIP_EXEMPT");
}

void TagStage::bind(const gl::Program& program, const ProgramShape&, const StageFrame& frame) const
{
    if (!active(frame.mip)) return;
    const GLuint id = program.id();
    glProgramUniform1f(id, gl::uniformLocation(program, "tagTransferScale"), float(mapping_.x));
    glProgramUniform1f(id, gl::uniformLocation(program, "tagTransferOffset"), float(mapping_.y));
    glProgramUniform1ui(id, gl::uniformLocation(program, "tagFirstUnclipped"), firstUnclippedRow_);
    glProgramUniform1i(id, gl::uniformLocation(program, "tagUntaggedUnclipped"),
                       tags_.untagged.clipped ? 0 : 1);
    glBindTextureUnit(bindingNumber(Binding::TagVolume), tagTexture_.id());
    glBindTextureUnit(bindingNumber(Binding::TagTransfer), tablesTexture_.id());
}

std::size_t TagStage::gpuBytes() const
{
    if (tags_.empty()) return 0;
    const glm::ivec3 dims = grid_.dims;
    return std::size_t(dims.x) * dims.y * dims.z * 2 +
           (tags_.styles.size() + 1) * kTransferTableSize * 16;
}

} // namespace volclip::render
