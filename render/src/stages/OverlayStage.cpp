#include "stages/OverlayStage.h"

#include "clip/ScreenRect.h"

#include "volclip/core/Error.h"
#include "volclip/gl/Debug.h"
#include "volclip/gl/Memory.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/io/ReadLimits.h"
#include "volclip/render/Bindings.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace volclip::render {

namespace {

/// The largest |value| of the voxels with a value in the box [low, high] (voxel indices, both
/// included) of `volume`; -1 when none has one.
float largestMagnitude(const OverlayVolume& volume, glm::ivec3 low, glm::ivec3 high)
{
    low = glm::max(low, glm::ivec3(0));
    high = glm::min(high, volume.grid.dims - 1);
    float largest = -1.0f;
    for (int z = low.z; z <= high.z; ++z)
        for (int y = low.y; y <= high.y; ++y)
            for (int x = low.x; x <= high.x; ++x) {
                const float value = volume.values[volume.grid.index(x, y, z)];
                if (!std::isnan(value)) largest = std::max(largest, std::abs(value));
            }
    return largest;
}

} // namespace

std::vector<std::uint8_t> overlayBlockBits(const OverlaySet& overlays, const io::Grid& volumeGrid,
                                           const BlockGrid& blocks)
{
    const glm::ivec3 blockDims = blocks.blockDims;
    std::vector<std::uint8_t> bits(std::size_t(blockDims.x) * blockDims.y * blockDims.z, 0);
    for (const Overlay& overlay : overlays.overlays) {
        const OverlayVolume& volume = *overlay.volume;
        const glm::dmat4 overlayFromVoxel = overlayVoxelFromVolumeVoxel(volume.grid, volumeGrid);
        const std::uint8_t bit = std::uint8_t(
            overlay.mode == OverlayMode::OnTop ? kOccupiedOverlayOnTop : kOccupiedOverlay);
        const double size = blocks.blockSize;
        for (int bz = 0; bz < blockDims.z; ++bz)
            for (int by = 0; by < blockDims.y; ++by)
                for (int bx = 0; bx < blockDims.x; ++bx) {
                    // The samples a block stands for, the volume box's half voxel past the edge
                    // voxels included (the shaders clamp them onto the edge blocks).
                    const glm::dvec3 low = glm::dvec3(bx, by, bz) * size - 0.5;
                    const glm::dvec3 high = glm::dvec3(bx + 1, by + 1, bz + 1) * size + 0.5;
                    glm::dvec3 overlayLow(std::numeric_limits<double>::max());
                    glm::dvec3 overlayHigh(std::numeric_limits<double>::lowest());
                    for (int corner = 0; corner < 8; ++corner) {
                        const glm::dvec3 p((corner & 1) ? high.x : low.x,
                                           (corner & 2) ? high.y : low.y,
                                           (corner & 4) ? high.z : low.z);
                        const glm::dvec3 q(overlayFromVoxel * glm::dvec4(p, 1.0));
                        overlayLow = glm::min(overlayLow, q);
                        overlayHigh = glm::max(overlayHigh, q);
                    }
                    // A trilinear sample reads the voxels around it: floor and floor + 1.
                    const glm::dvec3 dims(volume.grid.dims);
                    if (glm::any(glm::lessThan(overlayHigh, glm::dvec3(-1.0))) ||
                        glm::any(glm::greaterThan(overlayLow, dims)))
                        continue;
                    const glm::ivec3 first(glm::floor(glm::max(overlayLow, glm::dvec3(-1.0))));
                    const glm::ivec3 last(glm::floor(glm::min(overlayHigh, dims)) + 1.0);
                    // A sample is a weighted mean of the voxels' values, so none exceeds the
                    // largest of them.
                    if (largestMagnitude(volume, first, last) >= overlay.low)
                        bits[std::size_t(bx + blockDims.x * (by + blockDims.y * bz))] |= bit;
                }
    }
    return bits;
}

void OverlayStage::set(const OverlaySet& overlays, const io::Grid& volumeGrid,
                       const BlockGrid& blocks)
{
    if (int(overlays.overlays.size()) > kMaxOverlays)
        throw Error("at most " + std::to_string(kMaxOverlays) + " overlays");
    // The same volumes with another look (a threshold dragged in the viewer): their textures
    // stay.
    const bool sameVolumes =
        overlays.overlays.size() == overlays_.size() &&
        std::equal(overlays_.begin(), overlays_.end(), overlays.overlays.begin(),
                   [](const Overlay& a, const Overlay& b) { return a.volume == b.volume; });
    if (overlays.empty()) {
        overlays_.clear();
        values_.clear();
        colours_ = {};
        textureFromVoxel_.clear();
        blockBits_.clear();
        onTopLow_ = glm::dvec3(1.0);
        onTopHigh_ = glm::dvec3(0.0);
        bytes_ = 0;
        return;
    }
    // Everything is made before anything is replaced: an upload that throws leaves the
    // overlays as they were.
    std::vector<gl::Texture> values;
    std::vector<glm::mat4> textureFromVoxel =
        sameVolumes ? textureFromVoxel_ : std::vector<glm::mat4>{};
    std::size_t bytes = 0;
    if (sameVolumes)
        for (const Overlay& overlay : overlays.overlays)
            bytes += overlay.volume->values.size() * sizeof(glm::vec2);
    for (const Overlay& overlay : overlays.overlays) {
        if (sameVolumes) break;
        VOLCLIP_CHECK(overlay.volume != nullptr);
        const OverlayVolume& volume = *overlay.volume;
        VOLCLIP_CHECK(volume.values.size() == volume.grid.voxelCount());
        // (value, 1) where the voxel has one, (0, 0) where not: filtered, g is the weight of the
        // neighbours with a value and r / g their weighted mean (overlaySampleAt).
        std::vector<glm::vec2> texels(volume.values.size());
        for (std::size_t i = 0; i < texels.size(); ++i)
            texels[i] =
                std::isnan(volume.values[i]) ? glm::vec2(0.0f) : glm::vec2(volume.values[i], 1.0f);
        const std::size_t textureBytes = texels.size() * sizeof(glm::vec2);
        if (const auto free = gl::reportedFreeGpuBytes(); free && textureBytes > *free)
            throw Error("the GPU cannot hold an overlay of " + std::to_string(volume.grid.dims.x) +
                        "x" + std::to_string(volume.grid.dims.y) + "x" +
                        std::to_string(volume.grid.dims.z) + " voxels (" +
                        io::memorySizeText(textureBytes) + ", " + io::memorySizeText(*free) +
                        " free as reported)");
        values.push_back(gl::createTexture3D(volume.grid.dims, GL_RG32F, GL_RG, GL_FLOAT,
                                             texels.data(),
                                             {GL_LINEAR, GL_CLAMP_TO_BORDER, glm::vec4(0.0f)}));
        bytes += textureBytes;
        // Texture coordinates: (overlay voxel + 0.5) / dims.
        const glm::dmat4 textureFromOverlay =
            glm::scale(glm::dmat4(1.0), 1.0 / glm::dvec3(volume.grid.dims)) *
            glm::translate(glm::dmat4(1.0), glm::dvec3(0.5));
        textureFromVoxel.push_back(
            glm::mat4(textureFromOverlay * overlayVoxelFromVolumeVoxel(volume.grid, volumeGrid)));
    }
    // Each overlay's two maps as rows of one array: 2i for values at and above 0, 2i + 1 below.
    std::vector<glm::vec4> rows;
    for (const Overlay& overlay : overlays.overlays)
        for (const ColourMap* map : {&overlay.positive, &overlay.negative})
            for (const glm::vec3& colour : map->colours) rows.emplace_back(colour, 1.0f);
    const GLsizei layers = GLsizei(2 * overlays.overlays.size());
    gl::Texture colours = gl::createTexture(GL_TEXTURE_1D_ARRAY);
    glTextureStorage2D(colours.id(), 1, GL_RGBA32F, kColourMapSize, layers);
    glTextureSubImage2D(colours.id(), 0, 0, 0, kColourMapSize, layers, GL_RGBA, GL_FLOAT,
                        rows.data());
    glTextureParameteri(colours.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(colours.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(colours.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl::throwOnGlError("uploading the overlays");
    bytes += rows.size() * sizeof(glm::vec4);
    std::vector<std::uint8_t> blockBits = overlayBlockBits(overlays, volumeGrid, blocks);
    glm::dvec3 onTopLow = glm::dvec3(std::numeric_limits<double>::max());
    glm::dvec3 onTopHigh = glm::dvec3(std::numeric_limits<double>::lowest());
    const glm::ivec3 blockDims = blocks.blockDims;
    for (int bz = 0; bz < blockDims.z; ++bz)
        for (int by = 0; by < blockDims.y; ++by)
            for (int bx = 0; bx < blockDims.x; ++bx)
                if ((blockBits[std::size_t(bx + blockDims.x * (by + blockDims.y * bz))] &
                     kOccupiedOverlayOnTop) != 0u) {
                    // The samples the block stands for (overlayBlockBits).
                    const glm::dvec3 block(bx, by, bz);
                    onTopLow = glm::min(onTopLow, block * double(blocks.blockSize) - 0.5);
                    onTopHigh = glm::max(onTopHigh, (block + 1.0) * double(blocks.blockSize) + 0.5);
                }
    overlays_ = overlays.overlays;
    if (!sameVolumes) values_ = std::move(values);
    textureFromVoxel_ = std::move(textureFromVoxel);
    blockBits_ = std::move(blockBits);
    worldFromVoxel_ = volumeGrid.worldFromVoxel;
    onTopLow_ = onTopLow;
    onTopHigh_ = onTopHigh;
    colours_ = std::move(colours);
    bytes_ = bytes;
}

bool OverlayStage::needsOverlayPass(bool mip) const
{
    return active(mip) && std::any_of(overlays_.begin(), overlays_.end(), [](const Overlay& o) {
               return o.mode == OverlayMode::OnTop;
           });
}

bool OverlayStage::showsClippedAway(bool mip) const
{
    return active(mip) && std::any_of(overlays_.begin(), overlays_.end(),
                                      [](const Overlay& o) { return !o.clipped; });
}

glm::ivec4 OverlayStage::onTopFootprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const
{
    if (glm::any(glm::greaterThan(onTopLow_, onTopHigh_))) return glm::ivec4(size.x, size.y, 0, 0);
    return screenRect(clipFromWorld * worldFromVoxel_, onTopLow_, onTopHigh_, size);
}

unsigned OverlayStage::drawnBy(const ProgramShape& shape) const
{
    if (!active(shape.mip)) return 0u;
    const OverlayMode mode = shape.overlayPass ? OverlayMode::OnTop : OverlayMode::Blend;
    unsigned bits = 0u;
    for (std::size_t i = 0; i < overlays_.size(); ++i)
        if (overlays_[i].mode == mode) bits |= 1u << i;
    return bits;
}

void OverlayStage::addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const
{
    const unsigned drawn = drawnBy(shape);
    if (shape.overlayPass) defines.emplace_back("OVERLAY_PASS");
    if (drawn == 0u) return;
    defines.emplace_back("OVERLAYS");
    bool exempt = false;
    for (std::size_t i = 0; i < overlays_.size(); ++i)
        exempt = exempt || ((drawn >> i & 1u) != 0u && !overlays_[i].clipped);
    if (shape.withClip && exempt) defines.emplace_back("OVERLAY_CLIP_EXEMPT");
}

void OverlayStage::bind(const gl::Program& program, const ProgramShape& shape,
                        const StageFrame&) const
{
    const unsigned drawn = drawnBy(shape);
    if (drawn == 0u) return;
    const GLuint id = program.id();
    unsigned unclipped = 0u;
    std::vector<glm::vec2> thresholds;
    std::vector<float> opacities;
    for (std::size_t i = 0; i < overlays_.size(); ++i) {
        const Overlay& overlay = overlays_[i];
        if (!overlay.clipped) unclipped |= 1u << i;
        thresholds.emplace_back(
            overlay.low, overlay.high > overlay.low ? 1.0f / (overlay.high - overlay.low) : 0.0f);
        opacities.push_back(std::clamp(overlay.opacity, 0.0f, 1.0f));
        glBindTextureUnit(bindingNumber(Binding::OverlayValues) + unsigned(i), values_[i].id());
    }
    const GLsizei count = GLsizei(overlays_.size());
    glProgramUniform1i(id, gl::uniformLocation(program, "overlayCount"), count);
    glProgramUniform1ui(id, gl::uniformLocation(program, "overlayDrawn"), drawn);
    glProgramUniform1ui(id, gl::uniformLocation(program, "overlayUnclipped"), unclipped);
    glProgramUniformMatrix4fv(id, gl::uniformLocation(program, "overlayTextureFromVoxel"), count,
                              GL_FALSE, glm::value_ptr(textureFromVoxel_[0]));
    glProgramUniform2fv(id, gl::uniformLocation(program, "overlayThreshold"), count,
                        glm::value_ptr(thresholds[0]));
    glProgramUniform1fv(id, gl::uniformLocation(program, "overlayOpacity"), count,
                        opacities.data());
    glBindTextureUnit(bindingNumber(Binding::OverlayColours), colours_.id());
}

void OverlayStage::addOccupancy(const StageVolume&, std::vector<std::uint8_t>& occupied) const
{
    // Kept while disabled: programs without OVERLAYS do not read the overlay bits.
    if (blockBits_.empty()) return;
    VOLCLIP_CHECK(blockBits_.size() == occupied.size());
    for (std::size_t b = 0; b < occupied.size(); ++b) occupied[b] |= blockBits_[b];
}

std::size_t OverlayStage::gpuBytes() const
{
    return bytes_;
}

} // namespace volclip::render
