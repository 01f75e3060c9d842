#include "volclip/render/RayCaster.h"

#include "ClipRenderer.h"

#include "volclip/gl/Program.h"
#include "volclip/gl/Readback.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/io/Error.h"
#include "volclip/render/RayGeometry.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>

namespace volclip::render {

namespace {

constexpr int kTransferTableSize = 1024;

GLint location(const gl::Program& program, const char* name)
{
    return glGetUniformLocation(program.id(), name);
}

bool isEmpty(glm::ivec4 rect) { return rect.z <= rect.x || rect.w <= rect.y; }

/// `draw` once for each non-empty rectangle (x0, y0, x1, y1 inside `viewport`), scissored to
/// it; the scissor state is left as it was.
template <typename Draw>
void forEachScissored(const std::vector<glm::ivec4>& rects, glm::ivec4 viewport, Draw&& draw)
{
    if (std::all_of(rects.begin(), rects.end(), isEmpty)) return;
    GLint previous[4];
    glGetIntegerv(GL_SCISSOR_BOX, previous);
    const bool wasOn = glIsEnabled(GL_SCISSOR_TEST) == GL_TRUE;
    glEnable(GL_SCISSOR_TEST);
    for (const glm::ivec4& rect : rects) {
        if (isEmpty(rect)) continue;
        glScissor(viewport.x + rect.x, viewport.y + rect.y, rect.z - rect.x, rect.w - rect.y);
        draw();
    }
    glScissor(previous[0], previous[1], previous[2], previous[3]);
    if (!wasOn) glDisable(GL_SCISSOR_TEST);
}

/// The parts of `whole` outside `inner` (both x0, y0, x1, y1, inner inside whole): up to four
/// bands, empty ones among them when inner touches whole's edges.
std::vector<glm::ivec4> complementRects(glm::ivec4 whole, glm::ivec4 inner)
{
    if (isEmpty(inner)) return {whole};
    return {{whole.x, whole.y, whole.z, inner.y},  // below
            {whole.x, inner.w, whole.z, whole.w},  // above
            {whole.x, inner.y, inner.x, inner.w},  // left
            {inner.z, inner.y, whole.z, inner.w}}; // right
}

} // namespace

RayCaster::RayCaster(const io::Volume& volume)
    : grid_(volume.grid), scale_(volume.scale), offset_(volume.offset),
      blocks_(BlockGrid::build(volume))
{
    const glm::ivec3 dims = volume.grid.dims;
    GLint maxSide = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSide);
    if (glm::any(glm::greaterThan(dims, glm::ivec3(maxSide))))
        throw Error("the volume's " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                    std::to_string(dims.z) + " voxels do not fit this GPU's largest 3D texture (" +
                    std::to_string(maxSide) + " per axis); downsample it first");
    volumeTexture_ = gl::createTexture3D(dims, GL_R16, GL_RED, GL_UNSIGNED_SHORT,
                                         volume.stored.data(), {GL_LINEAR, GL_CLAMP_TO_EDGE});
    gl::throwOnGlError("uploading the volume texture");

    transferTexture_ = gl::createTexture(GL_TEXTURE_1D);
    glTextureStorage1D(transferTexture_.id(), 1, GL_RGBA32F, kTransferTableSize);
    glTextureParameteri(transferTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(transferTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(transferTexture_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);

    const glm::ivec3 blockDims = blocks_.blockDims;
    occupancyTexture_ = gl::createTexture(GL_TEXTURE_3D);
    glTextureStorage3D(occupancyTexture_.id(), 1, GL_R8UI, blockDims.x, blockDims.y, blockDims.z);
    // Integer textures are incomplete with linear filters.
    glTextureParameteri(occupancyTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(occupancyTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);

    emptyVertexArray_ = gl::createVertexArray();
    clip_ = std::make_unique<ClipRenderer>();
    gl::throwOnGlError("creating the ray caster");
}

RayCaster::~RayCaster() = default;

void RayCaster::setClipSet(const ClipSet& clips)
{
    if (int(clips.planes.size()) > kMaxClipPlanes)
        throw Error("at most " + std::to_string(kMaxClipPlanes) + " clip planes");
    clipSet_ = clips;
    clip_->setClipSet(clips);
}

void RayCaster::setClipAppearance(ClipMode mode, float overlayOpacity, bool overlayWireframe)
{
    clipSet_.mode = mode;
    clipSet_.overlayOpacity = overlayOpacity;
    clipSet_.overlayWireframe = overlayWireframe;
    clip_->setAppearance(mode, overlayOpacity, overlayWireframe);
}

void RayCaster::setClipTransform(std::size_t object, const glm::dmat4& worldFromObject)
{
    VOLCLIP_CHECK(object < clipSet_.objects.size());
    clipSet_.objects[object].worldFromObject = worldFromObject;
    clip_->setTransform(object, worldFromObject);
}

bool RayCaster::clipping() const { return clipEnabled_ && clip_->active(); }

bool RayCaster::exemptTags() const
{
    return tagging() && (!tagSet_.untagged.clipped ||
                         firstUnclippedRow_ <= std::uint16_t(tagSet_.styles.size()));
}

std::vector<int> RayCaster::clipLayerCounts() const { return clip_->layerCounts(); }

bool RayCaster::clipPeelCapReached() const { return clip_->peelCapReached(); }

void RayCaster::setTransferFunction(const TransferFunction& tf)
{
    tf_ = tf;
    tableStep_ = -1.0f;
    tagTablesStep_ = -1.0f;
    updateOccupancy();
}

bool RayCaster::slicePairs() const
{
    return tagSet_.smoothBoundaries && tagSet_.styles.size() <= std::size_t(kMaxSlicePairTags);
}

bool RayCaster::tagging() const
{
    return tagsEnabled_ && !tagSet_.empty() && tf_.mode != RenderMode::MaximumIntensity;
}

void RayCaster::setTagSet(const TagSet& tags)
{
    tagSet_ = tags;
    tagTablesStep_ = -1.0f;
    tagTexture_ = {};
    tagTablesTexture_ = {};
    tagsPerBlock_.clear();
    if (tags.empty()) {
        updateOccupancy();
        return;
    }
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
    // Texels: the tag's row; for smooth boundaries with up to 255 tags, in bits 8-15 also the
    // row of the voxel one slice up (the last slice repeats itself, as clamping to the edge
    // would), so that one gather reads a whole cell (tags.glsl).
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
                    const std::uint16_t up = map.labels[grid_.index(x, y, std::min(z + 1, dims.z - 1))];
                    texel = std::uint16_t(texel | gpuTagOf_[up] << kTagPairBits);
                }
                texels[grid_.index(x, y, z)] = texel;
            }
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
    tagTablesTexture_ = gl::createTexture(GL_TEXTURE_1D_ARRAY);
    glTextureStorage2D(tagTablesTexture_.id(), 1, GL_RGBA32F, kTransferTableSize, count + 1);
    glTextureParameteri(tagTablesTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(tagTablesTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(tagTablesTexture_.id(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    gl::throwOnGlError("uploading the tag volume");
    tagsPerBlock_ = blocks_.tagsPerBlock(map);
    updateOccupancy();
}

bool RayCaster::fading() const
{
    return fadeEnabled_ && fadeTexture_ && tf_.mode != RenderMode::MaximumIntensity;
}

void RayCaster::setFade(const FadeField& fade)
{
    fadeTexture_ = {};
    fadeDims_ = glm::ivec3(0);
    if (fade.empty()) return;
    VOLCLIP_CHECK(fade.weights.size() == fade.grid.voxelCount());
    const glm::ivec3 dims = fade.grid.dims;
    fadeTexture_ = gl::createTexture3D(dims, GL_R8, GL_RED, GL_UNSIGNED_BYTE, fade.weights.data(),
                                       {GL_LINEAR, GL_CLAMP_TO_EDGE});
    gl::throwOnGlError("uploading the fade field");
    fadeDims_ = dims;
    fadeTextureFromVoxel_ = glm::mat4(fadeTextureFromVoxel(fade, grid_));
}

void RayCaster::uploadTagTables(float step)
{
    const TagTables tables = bakeTagTables(tf_, tagSet_, kTransferTableSize);
    tagMapping_ = tables.rows[0].coordinateMapping(scale_, offset_);
    for (std::size_t tag = 0; tag < tables.rows.size(); ++tag) {
        const TransferTable corrected = correctedForStep(tables.rows[tag], step);
        glTextureSubImage2D(tagTablesTexture_.id(), 0, 0, GLint(gpuTagOf_[tag]), kTransferTableSize,
                            1, GL_RGBA, GL_FLOAT, corrected.rgba.data());
    }
    tagTablesStep_ = step;
}

void RayCaster::updateOccupancy()
{
    // kOccupiedUntagged: a block the base table can make visible (rendering without tags);
    // kOccupiedTagged: one the tables of the tags present in it can (with tags); kOccupiedHasTag:
    // it holds a tag other than 0, so its samples look their tag up (tags.glsl), else their tag
    // is 0.
    const std::vector<std::uint8_t> visible =
        blocks_.occupancy(scale_, offset_, bakeTransferFunction(tf_, kTransferTableSize));
    std::vector<std::uint8_t> occupied(visible.size());
    for (std::size_t b = 0; b < occupied.size(); ++b)
        occupied[b] = std::uint8_t(visible[b] != 0 ? kOccupiedUntagged : 0u);
    if (!tagSet_.empty()) {
        const TagTables tables = bakeTagTables(tf_, tagSet_, kTransferTableSize);
        const std::vector<std::uint8_t> tagged =
            blocks_.occupancy(scale_, offset_, tables.rows, tagsPerBlock_);
        for (std::size_t b = 0; b < occupied.size(); ++b) {
            const std::vector<std::uint16_t>& present = tagsPerBlock_[b];
            const bool anyTag = !present.empty() && present.back() != 0;
            occupied[b] = std::uint8_t(occupied[b] | (tagged[b] != 0 ? kOccupiedTagged : 0u) |
                                       (anyTag ? kOccupiedHasTag : 0u));
        }
    }
    const glm::ivec3 blockDims = blocks_.blockDims;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(occupancyTexture_.id(), 0, 0, 0, 0, blockDims.x, blockDims.y, blockDims.z,
                        GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupied.data());
}

const gl::Program& RayCaster::programFor(const RenderSettings& settings, bool withClip)
{
    const bool mip = tf_.mode == RenderMode::MaximumIntensity;
    const bool shading = settings.shading && !mip;
    std::vector<std::string> defines;
    if (mip) defines.emplace_back("MIP");
    if (shading) defines.emplace_back("SHADING");
    if (tagging()) {
        defines.emplace_back("TAGS");
        if (tagSet_.smoothBoundaries) defines.emplace_back("TAG_SMOOTH");
        if (slicePairs()) defines.emplace_back("TAG_SLICE_PAIRS");
        if (withClip && exemptTags()) defines.emplace_back("TAG_CLIP_EXEMPT");
    }
    if (fading()) defines.emplace_back("FADE");
    if (withClip) {
        const std::vector<std::string> clipDefines = clip_->shaderDefines(shading);
        defines.insert(defines.end(), clipDefines.begin(), clipDefines.end());
    }
    const bool slices = settings.compositor == Compositor::Slices && !mip;
    if (slices) defines.emplace_back("SLICES");
    auto& program = programs_[defines];
    if (!program) {
        program = gl::buildProgram({{GL_VERTEX_SHADER, slices ? "slices.vert" : "fullscreen.vert"},
                                    {GL_FRAGMENT_SHADER, slices ? "slices.frag" : "raycast.frag"}},
                                   defines);
    }
    return program;
}

void RayCaster::draw(const OrbitCamera& camera, const RenderSettings& settings, glm::ivec4 viewport)
{
    const bool mip = tf_.mode == RenderMode::MaximumIntensity;
    // MIP classifies the maximum once per ray, so it takes the per-voxel table as it is.
    const float step = mip ? 1.0f : settings.stepVoxels;
    if (step != tableStep_) {
        table_ = correctedForStep(bakeTransferFunction(tf_, kTransferTableSize), step);
        glTextureSubImage1D(transferTexture_.id(), 0, 0, kTransferTableSize, GL_RGBA, GL_FLOAT,
                            table_.rgba.data());
        tableStep_ = step;
    }

    if (tagging() && step != tagTablesStep_) uploadTagTables(step);

    const RayGeometry geometry = RayGeometry::make(grid_, camera, {viewport.z, viewport.w});
    const bool slices = settings.compositor == Compositor::Slices && !mip;
    const gl::Program& program = programFor(settings, clipping());
    if (clipping()) {
        clip_->prepare(geometry.clipFromWorld, camera.eyeWorld(), {viewport.z, viewport.w});
        clip_->bind(program.id(), grid_);
    }
    // Slices are summed in a framebuffer of their own, from its origin.
    const glm::ivec4 shaderViewport = slices ? glm::ivec4(0, 0, viewport.z, viewport.w) : viewport;
    setFrameUniforms(program, geometry, settings, shaderViewport);

    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glBindTextureUnit(bindingNumber(Binding::Volume), volumeTexture_.id());
    glBindTextureUnit(bindingNumber(Binding::Transfer), transferTexture_.id());
    glBindTextureUnit(bindingNumber(Binding::Occupancy), occupancyTexture_.id());
    glBindVertexArray(emptyVertexArray_.id());
    // Where every ray misses every clip object, a cut keeps all samples and a probe none: those
    // pixels take the program without clipping, or nothing (llvmpipe runs all of the clip
    // march's per-ray work for every ray; the pictures stay the same). A probe still needs its
    // outside for tags exempt from clipping, and MIP shows the transfer function's colour at 0.
    const glm::ivec4 whole(0, 0, viewport.z, viewport.w);
    lastClipFootprint_ = whole;
    const bool cut = clipping() && clip_->mode() == ClipMode::Cut;
    const bool emptyOutside = clipping() && !cut && !mip && !exemptTags();
    if (clipFootprintEnabled_ && (cut || emptyOutside))
        lastClipFootprint_ = clip_->footprint(geometry.clipFromWorld, {viewport.z, viewport.w});
    const gl::Program* unclipped = nullptr;
    if (cut && lastClipFootprint_ != whole) {
        unclipped = &programFor(settings, false);
        setFrameUniforms(*unclipped, geometry, settings, shaderViewport);
    }
    if (slices) {
        drawSlices(program, unclipped, lastClipFootprint_, camera,
                   glm::dmat4(geometry.clipFromWorld), settings, viewport);
    } else {
        glViewport(viewport.x, viewport.y, viewport.z, viewport.w);
        drawInRects(program, {lastClipFootprint_}, viewport, 3, 1);
        const std::vector<glm::ivec4> outside = complementRects(whole, lastClipFootprint_);
        if (unclipped) {
            drawInRects(*unclipped, outside, viewport, 3, 1);
        } else {
            const float background[4] = {settings.background.r, settings.background.g,
                                         settings.background.b, 1.0f};
            forEachScissored(outside, viewport, [&] { glClearBufferfv(GL_COLOR, 0, background); });
        }
    }
    glBindVertexArray(0);
    glUseProgram(0);
}

void RayCaster::drawInRects(const gl::Program& program, const std::vector<glm::ivec4>& rects,
                            glm::ivec4 viewport, GLsizei vertices, GLsizei instances)
{
    glUseProgram(program.id());
    const auto draw = [&] { glDrawArraysInstanced(GL_TRIANGLES, 0, vertices, instances); };
    // The whole viewport needs no scissor (and keeps a caller's own).
    if (rects.size() == 1 && rects[0] == glm::ivec4(0, 0, viewport.z, viewport.w)) {
        draw();
        return;
    }
    forEachScissored(rects, viewport, draw);
}

void RayCaster::setFrameUniforms(const gl::Program& program, const RayGeometry& geometry,
                                 const RenderSettings& settings, glm::ivec4 shaderViewport)
{
    const GLuint id = program.id();
    glProgramUniformMatrix4fv(id, location(program, "worldFromClip"), 1, GL_FALSE,
                              glm::value_ptr(geometry.worldFromClip));
    glProgramUniformMatrix4fv(id, location(program, "voxelFromWorld"), 1, GL_FALSE,
                              glm::value_ptr(geometry.voxelFromWorld));
    glProgramUniformMatrix3fv(id, location(program, "worldGradientFromVoxelGradient"), 1, GL_FALSE,
                              glm::value_ptr(geometry.worldGradientFromVoxelGradient));
    glProgramUniform3i(id, location(program, "dims"), grid_.dims.x, grid_.dims.y, grid_.dims.z);
    const std::vector<glm::vec4> planes =
        clipEnabled_ ? voxelPlanes(clipSet_.planes, grid_) : std::vector<glm::vec4>{};
    glProgramUniform1i(id, location(program, "clipPlaneCount"), GLint(planes.size()));
    if (!planes.empty())
        glProgramUniform4fv(id, location(program, "clipPlanesVoxel"), GLsizei(planes.size()),
                            glm::value_ptr(planes[0]));
    glProgramUniform4f(id, location(program, "viewport"), float(shaderViewport.x),
                       float(shaderViewport.y), float(shaderViewport.z), float(shaderViewport.w));
    const glm::dvec2 mapping = table_.coordinateMapping(scale_, offset_);
    glProgramUniform1f(id, location(program, "transferScale"), float(mapping.x));
    glProgramUniform1f(id, location(program, "transferOffset"), float(mapping.y));
    const Lighting& light = settings.lighting;
    glProgramUniform4f(id, location(program, "lighting"), light.ambient, light.diffuse,
                       light.specular, light.shininess);
    glProgramUniform1f(id, location(program, "stepVoxels"), settings.stepVoxels);
    glProgramUniform3f(id, location(program, "background"), settings.background.r,
                       settings.background.g, settings.background.b);
    glProgramUniform1f(id, location(program, "earlyTerminationAlpha"),
                       settings.earlyTerminationAlpha);
    glProgramUniform1i(id, location(program, "blockSize"), blocks_.blockSize);
    if (tagging()) {
        glProgramUniform1f(id, location(program, "tagTransferScale"), float(tagMapping_.x));
        glProgramUniform1f(id, location(program, "tagTransferOffset"), float(tagMapping_.y));
        glProgramUniform1ui(id, location(program, "tagFirstUnclipped"), firstUnclippedRow_);
        glProgramUniform1i(id, location(program, "tagUntaggedUnclipped"),
                           tagSet_.untagged.clipped ? 0 : 1);
        glBindTextureUnit(bindingNumber(Binding::TagVolume), tagTexture_.id());
        glBindTextureUnit(bindingNumber(Binding::TagTransfer), tagTablesTexture_.id());
    }
    if (fading()) {
        glProgramUniformMatrix4fv(id, location(program, "fadeTextureFromVoxel"), 1, GL_FALSE,
                                  glm::value_ptr(fadeTextureFromVoxel_));
        glBindTextureUnit(bindingNumber(Binding::Fade), fadeTexture_.id());
    }
}

void RayCaster::drawSlices(const gl::Program& program, const gl::Program* unclipped,
                           glm::ivec4 footprint, const OrbitCamera& camera,
                           const glm::dmat4& clipFromWorld, const RenderSettings& settings,
                           glm::ivec4 viewport)
{
    GLint target = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
    const glm::ivec2 size(viewport.z, viewport.w);
    if (size != slicesSize_) {
        slicesTexture_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(slicesTexture_.id(), 1, GL_RGBA16F, size.x, size.y);
        slicesFramebuffer_ = gl::createFramebuffer();
        glNamedFramebufferTexture(slicesFramebuffer_.id(), GL_COLOR_ATTACHMENT0, slicesTexture_.id(), 0);
        const std::string name =
            "slice framebuffer " + std::to_string(size.x) + "x" + std::to_string(size.y);
        gl::throwOnGlError(("allocating the " + name).c_str());
        gl::throwIfIncomplete(slicesFramebuffer_.id(), name.c_str());
        slicesSize_ = size;
    }
    if (!slicesCompose_)
        slicesCompose_ = gl::buildProgram({{GL_VERTEX_SHADER, "fullscreen.vert"},
                                           {GL_FRAGMENT_SHADER, "slices_compose.frag"}}, {});

    // Planes orthogonal to the view direction through the volume's bounding sphere, the
    // sample distance apart (stepVoxels of the finest voxel spacing), nearest first.
    const glm::dvec3 eye = camera.eyeWorld();
    const glm::dvec3 forward = glm::normalize(camera.target - eye);
    const double radius = boundingRadiusMm(grid_);
    const glm::dvec3 spacing = grid_.spacingMm();
    const double spacingMm = settings.stepVoxels * std::min({spacing.x, spacing.y, spacing.z});
    const double centreDepth = glm::dot(grid_.centreWorld() - eye, forward);
    const double nearest = std::max(centreDepth - radius, 0.0);
    const int count = std::max(int(std::ceil((centreDepth + radius - nearest) / spacingMm)), 1);
    // Fragments only where the box can be: the screen bounds of its corners (all of the
    // screen when the eye is inside the box or a corner behind it).
    glm::dvec2 low(-1.0), high(1.0);
    bool inFront = true;
    glm::dvec2 cornersLow(1e30), cornersHigh(-1e30);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 voxel(corner & 1 ? grid_.dims.x - 0.5 : -0.5, corner & 2 ? grid_.dims.y - 0.5 : -0.5,
                               corner & 4 ? grid_.dims.z - 0.5 : -0.5);
        const glm::dvec4 clip = clipFromWorld * grid_.worldFromVoxel * glm::dvec4(voxel, 1.0);
        inFront = inFront && clip.w > 1e-6;
        cornersLow = glm::min(cornersLow, glm::dvec2(clip) / clip.w);
        cornersHigh = glm::max(cornersHigh, glm::dvec2(clip) / clip.w);
    }
    if (inFront) {
        low = glm::clamp(cornersLow, -1.0, 1.0);
        high = glm::clamp(cornersHigh, -1.0, 1.0);
    }
    for (const gl::Program* slicing : {&program, unclipped}) {
        if (!slicing) continue;
        const GLuint id = slicing->id();
        glProgramUniform3f(id, location(*slicing, "eyeWorld"), float(eye.x), float(eye.y),
                           float(eye.z));
        glProgramUniform3f(id, location(*slicing, "forwardWorld"), float(forward.x),
                           float(forward.y), float(forward.z));
        glProgramUniform1f(id, location(*slicing, "firstSliceMm"), float(nearest + 0.5 * spacingMm));
        glProgramUniform1f(id, location(*slicing, "sliceSpacingMm"), float(spacingMm));
        glProgramUniform4f(id, location(*slicing, "proxyRect"), float(low.x), float(low.y),
                           float(high.x), float(high.y));
    }

    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, slicesFramebuffer_.id());
    glViewport(0, 0, size.x, size.y);
    const float transparent[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearBufferfv(GL_COLOR, 0, transparent);
    // Front to back: each slice goes under what is in front of it (premultiplied colours).
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    // Every pixel takes one program for all its slices, so the order of the two draws does not
    // matter.
    const glm::ivec4 origin(0, 0, size.x, size.y);
    drawInRects(program, {footprint}, origin, 6, count);
    if (unclipped) drawInRects(*unclipped, complementRects(origin, footprint), origin, 6, count);
    glDisable(GL_BLEND);

    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, GLuint(target));
    glViewport(viewport.x, viewport.y, viewport.z, viewport.w);
    const GLuint compose = slicesCompose_.id();
    glProgramUniform3f(compose, location(slicesCompose_, "background"), settings.background.r,
                       settings.background.g, settings.background.b);
    glProgramUniform2i(compose, location(slicesCompose_, "viewportOrigin"), viewport.x, viewport.y);
    glBindTextureUnit(bindingNumber(Binding::Slices), slicesTexture_.id());
    glUseProgram(compose);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // The volume goes back on its unit (the compose program's may be the same) for whoever
    // draws next.
    glBindTextureUnit(bindingNumber(Binding::Volume), volumeTexture_.id());
}

void RayCaster::bindOffscreenTarget(glm::ivec2 size)
{
    if (size != framebufferSize_) {
        framebuffer_ = gl::createFramebuffer();
        colourBuffer_ = gl::createRenderbuffer();
        glNamedRenderbufferStorage(colourBuffer_.id(), GL_RGBA8, size.x, size.y);
        glNamedFramebufferRenderbuffer(framebuffer_.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                       colourBuffer_.id());
        const std::string name =
            "offscreen framebuffer " + std::to_string(size.x) + "x" + std::to_string(size.y);
        gl::throwOnGlError(("allocating the " + name).c_str());
        gl::throwIfIncomplete(framebuffer_.id(), name.c_str());
        framebufferSize_ = size;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
}

io::Image RayCaster::render(const OrbitCamera& camera, const RenderSettings& settings)
{
    bindOffscreenTarget(settings.size);
    draw(camera, settings, {0, 0, settings.size.x, settings.size.y});
    io::Image image = gl::readPixels(settings.size);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    gl::throwOnGlError("rendering the volume");
    return image;
}

void RayCaster::renderAndWait(const OrbitCamera& camera, const RenderSettings& settings)
{
    bindOffscreenTarget(settings.size);
    draw(camera, settings, {0, 0, settings.size.x, settings.size.y});
    glFinish();
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

std::size_t RayCaster::gpuBytes() const
{
    const glm::ivec3 dims = grid_.dims;
    const glm::ivec3 blockDims = blocks_.blockDims;
    return std::size_t(dims.x) * dims.y * dims.z * 2 +
           std::size_t(blockDims.x) * blockDims.y * blockDims.z +
           std::size_t(kTransferTableSize) * 16 +
           std::size_t(framebufferSize_.x) * framebufferSize_.y * 4 + clip_->gpuBytes() +
           (tagSet_.empty() ? 0
                            : std::size_t(dims.x) * dims.y * dims.z * 2 +
                                  (tagSet_.styles.size() + 1) * kTransferTableSize * 16) +
           std::size_t(fadeDims_.x) * fadeDims_.y * fadeDims_.z +
           std::size_t(slicesSize_.x) * slicesSize_.y * 8;
}

} // namespace volclip::render
