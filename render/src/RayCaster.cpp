#include "volclip/render/RayCaster.h"

#include "DrawRects.h"
#include "stages/ClipStage.h"
#include "stages/FadeStage.h"
#include "stages/OverlayStage.h"
#include "stages/SliceCompositor.h"
#include "stages/TagStage.h"

#include "volclip/gl/Debug.h"
#include "volclip/gl/Memory.h"
#include "volclip/gl/Program.h"
#include "volclip/gl/Readback.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/core/Error.h"
#include "volclip/io/ReadLimits.h"
#include "volclip/render/BlockGrid.h"
#include "volclip/render/RayGeometry.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <array>
#include <map>
#include <optional>
#include <string>

namespace volclip::render {

/// The ray caster's state: the volume's textures and block grid, the transfer table, the
/// stages beside the core march (tags, fading, clip objects, the slicing compositor) and their
/// list, the programs by their #defines, and the offscreen target.
struct RayCaster::Impl {
    explicit Impl(const io::Volume& volume);

    bool mip() const { return tf.mode == RenderMode::MaximumIntensity; }
    StageVolume stageVolume() const { return {grid, blocks, tf, scale, offset}; }
    void updateOccupancy();
    ProgramShape shapeFor(const RenderSettings& settings, bool withClip,
                          bool overlayPass = false) const;
    const gl::Program& programFor(const ProgramShape& shape);
    void setFrameUniforms(const gl::Program& program, const ProgramShape& shape,
                          const StageFrame& frame, glm::ivec4 shaderViewport) const;
    /// Some stage shows samples that clip objects cut away.
    bool showsClippedAway() const;
    bool draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport,
              const DrawInBands& bands = {});
    void bindOffscreenTarget(glm::ivec2 size);
    void uploadVolume(const io::Volume& volume);

    io::Grid grid;
    /// Texture coordinates of the volume texture per (voxel + 0.5) / dims: 1, or less where the
    /// texture is a downsampled copy whose blocks reach past the grid's last voxels.
    glm::vec3 volumeTexcoordScale{1.0f};
    std::vector<std::string> warnings;
    double scale = 1.0;
    double offset = 0.0;
    BlockGrid blocks;
    TransferFunction tf;
    TransferTable table;
    float tableStep = -1.0f;
    gl::Texture volumeTexture;
    gl::Texture transferTexture;
    gl::Texture occupancyTexture;
    gl::VertexArray emptyVertexArray;
    gl::Framebuffer framebuffer;
    gl::Renderbuffer colourBuffer;
    glm::ivec2 framebufferSize{0};
    std::map<std::vector<std::string>, gl::Program> programs; // by #defines

    bool clipFootprintEnabled = true;
    glm::ivec4 lastClipFootprint{0};
    TagStage tags;
    FadeStage fade;
    OverlayStage overlays;
    ClipStage clip;
    SliceCompositor slices;
    /// The stages in the order their #defines are added. A new stage is a member above and an
    /// entry here, its GLSL an include of stages.glsl.
    const std::array<RayCasterStage*, 5> stages{&tags, &fade, &overlays, &clip, &slices};
};

RayCaster::Impl::Impl(const io::Volume& volume)
    : grid(volume.grid), scale(volume.scale), offset(volume.offset),
      blocks(BlockGrid::build(volume)), slices(volume.grid)
{
    const glm::ivec3 dims = volume.grid.dims;
    GLint maxSide = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSide);
    if (glm::any(glm::greaterThan(dims, glm::ivec3(maxSide))))
        throw Error("the volume's " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                    std::to_string(dims.z) + " voxels do not fit this GPU's largest 3D texture (" +
                    std::to_string(maxSide) + " per axis); downsample it first");
    uploadVolume(volume);

    transferTexture = gl::createTexture(GL_TEXTURE_1D);
    glTextureStorage1D(transferTexture.id(), 1, GL_RGBA32F, kTransferTableSize);
    glTextureParameteri(transferTexture.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(transferTexture.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(transferTexture.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);

    const glm::ivec3 blockDims = blocks.blockDims;
    occupancyTexture = gl::createTexture(GL_TEXTURE_3D);
    glTextureStorage3D(occupancyTexture.id(), 1, GL_R8UI, blockDims.x, blockDims.y, blockDims.z);
    // Integer textures are incomplete with linear filters.
    glTextureParameteri(occupancyTexture.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(occupancyTexture.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);

    emptyVertexArray = gl::createVertexArray();
    gl::throwOnGlError("creating the ray caster");
}

namespace {

/// The volume's stored values averaged over blocks of factor^3 voxels (a block reaching past
/// the grid's end averages the voxels it has), for a GPU that cannot hold them all.
std::vector<std::uint16_t> blockAveraged(const io::Volume& volume, int factor,
                                         glm::ivec3 reducedDims)
{
    const glm::ivec3 dims = volume.grid.dims;
    std::vector<std::uint16_t> reduced(std::size_t(reducedDims.x) * reducedDims.y * reducedDims.z);
    for (int z = 0; z < reducedDims.z; ++z)
        for (int y = 0; y < reducedDims.y; ++y)
            for (int x = 0; x < reducedDims.x; ++x) {
                std::uint64_t sum = 0, count = 0;
                for (int k = z * factor; k < std::min(dims.z, (z + 1) * factor); ++k)
                    for (int j = y * factor; j < std::min(dims.y, (y + 1) * factor); ++j)
                        for (int i = x * factor; i < std::min(dims.x, (x + 1) * factor); ++i) {
                            sum += volume.stored[(std::size_t(k) * dims.y + j) * dims.x + i];
                            ++count;
                        }
                reduced[(std::size_t(z) * reducedDims.y + y) * reducedDims.x + x] =
                    std::uint16_t((sum + count / 2) / count);
            }
    return reduced;
}

std::string dimsText(glm::ivec3 dims)
{
    return std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z);
}

} // namespace

void RayCaster::Impl::uploadVolume(const io::Volume& volume)
{
    // A volume the GPU cannot hold (more than the memory the driver reports free, or
    // GL_OUT_OF_MEMORY on allocation) is shown from a copy downsampled by 2, 4 or 8 per axis;
    // the geometry, block grid, tags and clip objects stay on the full grid.
    constexpr int kMaxFactor = 8;
    const glm::ivec3 dims = volume.grid.dims;
    const std::optional<std::uint64_t> freeBytes = gl::reportedFreeGpuBytes();
    std::vector<std::uint16_t> reduced;
    for (int factor = 1;; factor *= 2) {
        const glm::ivec3 textureDims = (dims + factor - 1) / factor;
        const std::uint64_t bytes =
            std::uint64_t(textureDims.x) * textureDims.y * textureDims.z * sizeof(std::uint16_t);
        if (factor > 1) reduced = blockAveraged(volume, factor, textureDims);
        const std::uint16_t* data = factor > 1 ? reduced.data() : volume.stored.data();
        if (!freeBytes || bytes <= *freeBytes) {
            try {
                volumeTexture = gl::createTexture3D(textureDims, GL_R16, GL_RED, GL_UNSIGNED_SHORT,
                                                    data, {GL_LINEAR, GL_CLAMP_TO_EDGE});
                gl::throwOnGlError("uploading the volume texture");
                volumeTexcoordScale = glm::vec3(dims) / glm::vec3(textureDims * factor);
                if (factor > 1)
                    warnings.push_back(
                        "the GPU cannot hold the volume's " + dimsText(dims) +
                        " voxels as a 16-bit texture (" +
                        io::memorySizeText(2 * volume.stored.size()) +
                        (freeBytes
                             ? ", " + io::memorySizeText(*freeBytes) + " free as the driver reports"
                             : std::string()) +
                        "); showing it downsampled by " + std::to_string(factor) + " to " +
                        dimsText(textureDims) + " (blocks of voxels averaged)");
                return;
            } catch (const gl::GpuOutOfMemory&) {
                volumeTexture = {};
            }
        }
        if (factor == kMaxFactor)
            throw Error(
                "the GPU cannot hold the volume's " + dimsText(dims) + " voxels (" +
                io::memorySizeText(2 * volume.stored.size()) +
                " as a 16-bit texture) even downsampled by " + std::to_string(kMaxFactor) +
                (freeBytes ? " (" + io::memorySizeText(*freeBytes) + " free as the driver reports)"
                           : std::string()));
    }
}

void RayCaster::Impl::updateOccupancy()
{
    // kOccupiedUntagged: a block the base table can make visible (rendering without tags); the
    // stages add theirs (the tag stage: kOccupiedTagged, one the tables of the tags present in
    // it can, and kOccupiedHasTag, it holds a tag other than 0, so its samples look it up).
    const std::vector<std::uint8_t> visible =
        blocks.occupancy(scale, offset, bakeTransferFunction(tf, kTransferTableSize));
    std::vector<std::uint8_t> occupied(visible.size());
    for (std::size_t b = 0; b < occupied.size(); ++b)
        occupied[b] = std::uint8_t(visible[b] != 0 ? kOccupiedUntagged : 0u);
    const StageVolume volume = stageVolume();
    for (const RayCasterStage* stage : stages) stage->addOccupancy(volume, occupied);
    const glm::ivec3 blockDims = blocks.blockDims;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(occupancyTexture.id(), 0, 0, 0, 0, blockDims.x, blockDims.y, blockDims.z,
                        GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupied.data());
}

ProgramShape RayCaster::Impl::shapeFor(const RenderSettings& settings, bool withClip,
                                       bool overlayPass) const
{
    // The overlays' own program is not lit: an overlay's colour is its map's.
    return {mip(), settings.shading && !mip() && !overlayPass, withClip,
            settings.compositor == Compositor::Slices && !mip(), overlayPass};
}

const gl::Program& RayCaster::Impl::programFor(const ProgramShape& shape)
{
    std::vector<std::string> defines;
    if (shape.mip) defines.emplace_back("MIP");
    if (shape.shading) defines.emplace_back("SHADING");
    // A downsampled volume texture: a program of its own, so that the usual one does no more.
    if (volumeTexcoordScale != glm::vec3(1.0f)) defines.emplace_back("VOLUME_REDUCED");
    for (const RayCasterStage* stage : stages) stage->addDefines(shape, defines);
    auto& program = programs[defines];
    if (!program) {
        program =
            gl::buildProgram({{GL_VERTEX_SHADER, shape.slices ? "slices.vert" : "fullscreen.vert"},
                              {GL_FRAGMENT_SHADER, shape.slices ? "slices.frag" : "raycast.frag"}},
                             defines);
    }
    return program;
}

namespace {

glm::ivec4 intersection(glm::ivec4 a, glm::ivec4 b)
{
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::min(a.z, b.z), std::min(a.w, b.w)};
}

} // namespace

bool RayCaster::Impl::draw(const OrbitCamera& camera, const RenderSettings& settings,
                           glm::ivec4 viewport, const DrawInBands& bands)
{
    // MIP classifies the maximum once per ray, so it takes the per-voxel table as it is.
    const float step = mip() ? 1.0f : settings.stepVoxels;
    if (step != tableStep) {
        table = correctedForStep(bakeTransferFunction(tf, kTransferTableSize), step);
        glTextureSubImage1D(transferTexture.id(), 0, 0, kTransferTableSize, GL_RGBA, GL_FLOAT,
                            table.rgba.data());
        tableStep = step;
    }

    const RayGeometry geometry = RayGeometry::make(grid, camera, {viewport.z, viewport.w});
    const StageVolume volume = stageVolume();
    const StageFrame frame{camera, settings, geometry, volume, mip(), step};
    for (RayCasterStage* stage : stages) stage->prepare(frame);
    const ProgramShape shape = shapeFor(settings, clip.active());
    // Slices are summed in a framebuffer of their own, from its origin.
    const glm::ivec4 shaderViewport =
        shape.slices ? glm::ivec4(0, 0, viewport.z, viewport.w) : viewport;

    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glBindTextureUnit(bindingNumber(Binding::Volume), volumeTexture.id());
    glBindTextureUnit(bindingNumber(Binding::Transfer), transferTexture.id());
    glBindTextureUnit(bindingNumber(Binding::Occupancy), occupancyTexture.id());
    glBindVertexArray(emptyVertexArray.id());
    // Where every ray misses every clip object, a cut keeps all samples and a probe none: those
    // pixels take the program without clipping, or nothing (llvmpipe runs all of the clip
    // march's per-ray work for every ray; the pictures stay the same). A probe still needs its
    // outside for tags exempt from clipping, and MIP shows the transfer function's colour at 0.
    const glm::ivec4 whole(0, 0, viewport.z, viewport.w);
    lastClipFootprint = whole;
    const bool cut = clip.active() && clip.mode() == ClipMode::Cut;
    const bool emptyOutside = clip.active() && !cut && !mip() && !showsClippedAway();
    if (clipFootprintEnabled && (cut || emptyOutside))
        lastClipFootprint = clip.footprint(geometry.clipFromWorld, {viewport.z, viewport.w});
    // The programs of a pass, bound for the frame: inside the footprint, and outside it in a cut.
    const auto passPrograms = [&](bool overlayPass) {
        const ProgramShape passShape = shapeFor(settings, clip.active(), overlayPass);
        SliceCompositor::Pass pass{&programFor(passShape), nullptr};
        setFrameUniforms(*pass.program, passShape, frame, shaderViewport);
        if (cut && lastClipFootprint != whole) {
            const ProgramShape unclippedShape = shapeFor(settings, false, overlayPass);
            pass.unclipped = &programFor(unclippedShape);
            setFrameUniforms(*pass.unclipped, unclippedShape, frame, shaderViewport);
        }
        return pass;
    };
    // Overlays shown on top march a program of their own, whose picture goes over the anatomy's.
    const std::optional<SliceCompositor::Pass> overlayPass =
        overlays.needsOverlayPass(mip()) ? std::optional(passPrograms(true)) : std::nullopt;
    const SliceCompositor::Pass anatomy = passPrograms(false);
    bool completed = true;
    if (shape.slices) {
        std::vector<SliceCompositor::Pass> passes;
        if (overlayPass) passes.push_back(*overlayPass);
        passes.push_back(anatomy);
        slices.draw(passes, lastClipFootprint, frame, viewport, volumeTexture.id());
    } else {
        glViewport(viewport.x, viewport.y, viewport.z, viewport.w);
        const std::vector<glm::ivec4> outside = complementRects(whole, lastClipFootprint);
        const glm::ivec4 onTopRect =
            overlayPass ? overlays.onTopFootprint(geometry.clipFromWorld, {viewport.z, viewport.w})
                        : whole;
        const float background[4] = {settings.background.r, settings.background.g,
                                     settings.background.b, settings.opacityInAlpha ? 0.0f : 1.0f};
        // Bands of rows, bottom to top, their edges on multiples of 4 rows: a rasterizer shades
        // blocks of pixels (llvmpipe 4x4, GPUs 2x2), and a block cut by a band's edge would be
        // shaded by both bands. A band of all the rows is the whole viewport.
        const auto aligned = [](int rows) { return std::max(4, (rows + 3) / 4 * 4); };
        int rows = bands.firstRows > 0 ? aligned(bands.firstRows) : viewport.w;
        for (int y = 0; y < viewport.w;) {
            const int end = std::min(viewport.w, y + rows);
            const glm::ivec4 band(0, y, viewport.z, end);
            const bool allRows = y == 0 && end == viewport.w;
            const auto within = [&](const std::vector<glm::ivec4>& rects) {
                if (allRows) return rects;
                std::vector<glm::ivec4> parts;
                for (const glm::ivec4& rect : rects) parts.push_back(intersection(rect, band));
                return parts;
            };
            drawInRects(*anatomy.program, within({lastClipFootprint}), viewport, 3, 1);
            if (anatomy.unclipped)
                drawInRects(*anatomy.unclipped, within(outside), viewport, 3, 1);
            else
                clearRects(within(outside), viewport, background);
            if (overlayPass) {
                // Premultiplied, over what the anatomy's program drew; only where an overlay on
                // top can show (elsewhere its picture is transparent).
                const auto onTop = [&](const std::vector<glm::ivec4>& rects) {
                    std::vector<glm::ivec4> parts;
                    for (const glm::ivec4& rect : within(rects))
                        parts.push_back(intersection(rect, onTopRect));
                    return parts;
                };
                glEnable(GL_BLEND);
                glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
                drawInRects(*overlayPass->program, onTop({lastClipFootprint}), viewport, 3, 1);
                if (overlayPass->unclipped)
                    drawInRects(*overlayPass->unclipped, onTop(outside), viewport, 3, 1);
                glBlendFunc(GL_ONE, GL_ZERO); // GL's default, for whoever draws next
                glDisable(GL_BLEND);
            }
            y = end;
            if (y < viewport.w && bands.afterBand) {
                const int next = bands.afterBand(y, viewport.w);
                if (next <= 0) {
                    completed = false;
                    break;
                }
                rows = aligned(next);
            }
        }
    }
    glBindVertexArray(0);
    glUseProgram(0);
    return completed;
}

bool RayCaster::Impl::showsClippedAway() const
{
    return std::any_of(stages.begin(), stages.end(),
                       [&](const RayCasterStage* stage) { return stage->showsClippedAway(mip()); });
}

void RayCaster::Impl::setFrameUniforms(const gl::Program& program, const ProgramShape& shape,
                                       const StageFrame& frame, glm::ivec4 shaderViewport) const
{
    const RayGeometry& geometry = frame.geometry;
    const RenderSettings& settings = frame.settings;
    const GLuint id = program.id();
    glProgramUniformMatrix4fv(id, gl::uniformLocation(program, "worldFromClip"), 1, GL_FALSE,
                              glm::value_ptr(geometry.worldFromClip));
    glProgramUniformMatrix4fv(id, gl::uniformLocation(program, "voxelFromWorld"), 1, GL_FALSE,
                              glm::value_ptr(geometry.voxelFromWorld));
    glProgramUniformMatrix3fv(id, gl::uniformLocation(program, "worldGradientFromVoxelGradient"), 1,
                              GL_FALSE, glm::value_ptr(geometry.worldGradientFromVoxelGradient));
    glProgramUniform3i(id, gl::uniformLocation(program, "dims"), grid.dims.x, grid.dims.y,
                       grid.dims.z);
    glProgramUniform3f(id, gl::uniformLocation(program, "volumeTexcoordScale"),
                       volumeTexcoordScale.x, volumeTexcoordScale.y, volumeTexcoordScale.z);
    glProgramUniform4f(id, gl::uniformLocation(program, "viewport"), float(shaderViewport.x),
                       float(shaderViewport.y), float(shaderViewport.z), float(shaderViewport.w));
    const glm::dvec2 mapping = table.coordinateMapping(scale, offset);
    glProgramUniform1f(id, gl::uniformLocation(program, "transferScale"), float(mapping.x));
    glProgramUniform1f(id, gl::uniformLocation(program, "transferOffset"), float(mapping.y));
    const Lighting& light = settings.lighting;
    glProgramUniform4f(id, gl::uniformLocation(program, "lighting"), light.ambient, light.diffuse,
                       light.specular, light.shininess);
    glProgramUniform1f(id, gl::uniformLocation(program, "stepVoxels"), settings.stepVoxels);
    glProgramUniform3f(id, gl::uniformLocation(program, "background"), settings.background.r,
                       settings.background.g, settings.background.b);
    glProgramUniform1i(id, gl::uniformLocation(program, "opacityInAlpha"),
                       settings.opacityInAlpha ? 1 : 0);
    glProgramUniform1f(id, gl::uniformLocation(program, "earlyTerminationAlpha"),
                       settings.earlyTerminationAlpha);
    glProgramUniform1i(id, gl::uniformLocation(program, "blockSize"), blocks.blockSize);
    for (const RayCasterStage* stage : stages) stage->bind(program, shape, frame);
}

void RayCaster::Impl::bindOffscreenTarget(glm::ivec2 size)
{
    if (size != framebufferSize) {
        framebuffer = gl::createFramebuffer();
        colourBuffer = gl::createRenderbuffer();
        glNamedRenderbufferStorage(colourBuffer.id(), GL_RGBA8, size.x, size.y);
        glNamedFramebufferRenderbuffer(framebuffer.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                       colourBuffer.id());
        const std::string name =
            "offscreen framebuffer " + std::to_string(size.x) + "x" + std::to_string(size.y);
        gl::throwOnGlError(("allocating the " + name).c_str());
        gl::throwIfIncomplete(framebuffer.id(), name.c_str());
        framebufferSize = size;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer.id());
}

RayCaster::RayCaster(const io::Volume& volume) : impl_(std::make_unique<Impl>(volume)) {}

RayCaster::~RayCaster() = default;

void RayCaster::setTransferFunction(const TransferFunction& tf)
{
    impl_->tf = tf;
    impl_->tableStep = -1.0f;
    for (RayCasterStage* stage : impl_->stages) stage->transferFunctionChanged();
    impl_->updateOccupancy();
}

void RayCaster::setClipSet(const ClipSet& clips)
{
    if (int(clips.planes.size()) > kMaxClipPlanes)
        throw Error("at most " + std::to_string(kMaxClipPlanes) + " clip planes");
    impl_->clip.setClipSet(clips);
}

void RayCaster::setTagSet(const TagSet& tags)
{
    impl_->tags.set(tags, impl_->grid, impl_->blocks);
    impl_->updateOccupancy();
}

void RayCaster::setTagsEnabled(bool enabled)
{
    impl_->tags.setEnabled(enabled);
}

void RayCaster::setOverlays(const OverlaySet& overlays)
{
    impl_->overlays.set(overlays, impl_->grid, impl_->blocks);
    impl_->updateOccupancy();
}

void RayCaster::setOverlaysEnabled(bool enabled)
{
    impl_->overlays.setEnabled(enabled);
}

void RayCaster::setFade(const FadeField& fade)
{
    impl_->fade.set(fade, impl_->grid);
}

void RayCaster::setFadeEnabled(bool enabled)
{
    impl_->fade.setEnabled(enabled);
}

void RayCaster::setClipEnabled(bool enabled)
{
    impl_->clip.setEnabled(enabled);
}

void RayCaster::setClipFootprintEnabled(bool enabled)
{
    impl_->clipFootprintEnabled = enabled;
}

glm::ivec4 RayCaster::lastClipFootprint() const
{
    return impl_->lastClipFootprint;
}

void RayCaster::setClipAppearance(ClipMode mode, float overlayOpacity, bool overlayWireframe)
{
    impl_->clip.setAppearance(mode, overlayOpacity, overlayWireframe);
}

void RayCaster::setClipPlanes(const std::vector<ClipPlane>& planes)
{
    impl_->clip.setPlanes(planes);
}

void RayCaster::setClipTransform(std::size_t object, const glm::dmat4& worldFromObject)
{
    impl_->clip.setTransform(object, worldFromObject);
}

std::vector<int> RayCaster::clipLayerCounts() const
{
    return impl_->clip.layerCounts();
}

bool RayCaster::clipPeelCapReached() const
{
    return impl_->clip.peelCapReached();
}

const std::vector<std::string>& RayCaster::warnings() const
{
    return impl_->warnings;
}

void RayCaster::draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport)
{
    impl_->draw(camera, settings, viewport);
}

bool RayCaster::draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport,
                     const DrawInBands& bands)
{
    return impl_->draw(camera, settings, viewport, bands);
}

io::Image RayCaster::render(const OrbitCamera& camera, const RenderSettings& settings)
{
    impl_->bindOffscreenTarget(settings.size);
    impl_->draw(camera, settings, {0, 0, settings.size.x, settings.size.y});
    io::Image image = gl::readPixels(settings.size);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    gl::throwOnGlError("rendering the volume");
    return image;
}

std::optional<io::Image> RayCaster::render(const OrbitCamera& camera,
                                           const RenderSettings& settings, const DrawInBands& bands)
{
    impl_->bindOffscreenTarget(settings.size);
    const bool completed =
        impl_->draw(camera, settings, {0, 0, settings.size.x, settings.size.y}, bands);
    std::optional<io::Image> image;
    if (completed) image = gl::readPixels(settings.size);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    gl::throwOnGlError("rendering the volume");
    return image;
}

void RayCaster::renderAndWait(const OrbitCamera& camera, const RenderSettings& settings)
{
    impl_->bindOffscreenTarget(settings.size);
    impl_->draw(camera, settings, {0, 0, settings.size.x, settings.size.y});
    glFinish();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

std::size_t RayCaster::gpuBytes() const
{
    const Impl& r = *impl_;
    const glm::ivec3 blockDims = r.blocks.blockDims;
    GLint width = 0, height = 0, depth = 0;
    glGetTextureLevelParameteriv(r.volumeTexture.id(), 0, GL_TEXTURE_WIDTH, &width);
    glGetTextureLevelParameteriv(r.volumeTexture.id(), 0, GL_TEXTURE_HEIGHT, &height);
    glGetTextureLevelParameteriv(r.volumeTexture.id(), 0, GL_TEXTURE_DEPTH, &depth);
    std::size_t bytes = std::size_t(width) * std::size_t(height) * std::size_t(depth) * 2 +
                        std::size_t(blockDims.x) * blockDims.y * blockDims.z +
                        std::size_t(kTransferTableSize) * 16 +
                        std::size_t(r.framebufferSize.x) * r.framebufferSize.y * 4;
    for (const RayCasterStage* stage : r.stages) bytes += stage->gpuBytes();
    return bytes;
}

} // namespace volclip::render
