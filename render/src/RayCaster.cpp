#include "volclip/render/RayCaster.h"

#include "ClipRenderer.h"

#include "volclip/gl/Program.h"
#include "volclip/io/Error.h"
#include "volclip/render/RayGeometry.h"

#include <glm/gtc/type_ptr.hpp>

#include <cstring>

namespace volclip::render {

namespace {

constexpr int kTransferTableSize = 1024;

GLint location(const gl::Program& program, const char* name)
{
    return glGetUniformLocation(program.id(), name);
}

} // namespace

RayCaster::RayCaster(const io::Volume& volume)
    : grid_(volume.grid), scale_(volume.scale), offset_(volume.offset),
      blocks_(BlockGrid::build(volume))
{
    const glm::ivec3 dims = volume.grid.dims;
    volumeTexture_ = gl::createTexture(GL_TEXTURE_3D);
    glTextureStorage3D(volumeTexture_.id(), 1, GL_R16, dims.x, dims.y, dims.z);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(volumeTexture_.id(), 0, 0, 0, 0, dims.x, dims.y, dims.z, GL_RED,
                        GL_UNSIGNED_SHORT, volume.stored.data());
    glTextureParameteri(volumeTexture_.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(volumeTexture_.id(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
        glTextureParameteri(volumeTexture_.id(), wrap, GL_CLAMP_TO_EDGE);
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
    clipSet_ = clips;
    clip_->setClipSet(clips);
}

void RayCaster::setClipTransform(std::size_t object, const glm::dmat4& worldFromObject)
{
    VOLCLIP_CHECK(object < clipSet_.objects.size());
    clipSet_.objects[object].worldFromObject = worldFromObject;
    clip_->setTransform(object, worldFromObject);
}

bool RayCaster::clipping() const { return clipEnabled_ && clip_->active(); }

std::vector<int> RayCaster::clipLayerCounts() const { return clip_->layerCounts(); }

bool RayCaster::clipPeelCapReached() const { return clip_->peelCapReached(); }

void RayCaster::setTransferFunction(const TransferFunction& tf)
{
    tf_ = tf;
    tableStep_ = -1.0f;
    const TransferTable table = bakeTransferFunction(tf, kTransferTableSize);
    const std::vector<std::uint8_t> occupied = blocks_.occupancy(scale_, offset_, table);
    const glm::ivec3 blockDims = blocks_.blockDims;
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage3D(occupancyTexture_.id(), 0, 0, 0, 0, blockDims.x, blockDims.y, blockDims.z,
                        GL_RED_INTEGER, GL_UNSIGNED_BYTE, occupied.data());
}

const gl::Program& RayCaster::programFor(const RenderSettings& settings)
{
    const bool mip = tf_.mode == RenderMode::MaximumIntensity;
    const bool shading = settings.shading && !mip;
    std::vector<std::string> defines;
    if (mip) defines.emplace_back("MIP");
    if (shading) defines.emplace_back("SHADING");
    if (clipping()) {
        const std::vector<std::string> clipDefines = clip_->shaderDefines(shading);
        defines.insert(defines.end(), clipDefines.begin(), clipDefines.end());
    }
    auto& program = programs_[defines];
    if (!program) {
        program = gl::buildProgram({{GL_VERTEX_SHADER, "fullscreen.vert"},
                                    {GL_FRAGMENT_SHADER, "raycast.frag"}},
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

    const gl::Program& program = programFor(settings);
    const RayGeometry geometry = RayGeometry::make(grid_, camera, {viewport.z, viewport.w});
    const GLuint id = program.id();
    if (clipping()) {
        clip_->prepare(geometry.clipFromWorld, camera.eyeWorld(), {viewport.z, viewport.w});
        clip_->bind(id, grid_);
    }
    glProgramUniformMatrix4fv(id, location(program, "worldFromClip"), 1, GL_FALSE,
                              glm::value_ptr(geometry.worldFromClip));
    glProgramUniformMatrix4fv(id, location(program, "voxelFromWorld"), 1, GL_FALSE,
                              glm::value_ptr(geometry.voxelFromWorld));
    glProgramUniformMatrix3fv(id, location(program, "worldGradientFromVoxelGradient"), 1, GL_FALSE,
                              glm::value_ptr(geometry.worldGradientFromVoxelGradient));
    glProgramUniform3i(id, location(program, "dims"), grid_.dims.x, grid_.dims.y, grid_.dims.z);
    glProgramUniform4f(id, location(program, "viewport"), float(viewport.x), float(viewport.y),
                       float(viewport.z), float(viewport.w));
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

    glViewport(viewport.x, viewport.y, viewport.z, viewport.w);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_BLEND);
    glUseProgram(id);
    glBindTextureUnit(0, volumeTexture_.id());
    glBindTextureUnit(1, transferTexture_.id());
    glBindTextureUnit(2, occupancyTexture_.id());
    glBindVertexArray(emptyVertexArray_.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glUseProgram(0);
}

void RayCaster::bindOffscreenTarget(glm::ivec2 size)
{
    if (size != framebufferSize_) {
        framebuffer_ = gl::createFramebuffer();
        colourBuffer_ = gl::createRenderbuffer();
        glNamedRenderbufferStorage(colourBuffer_.id(), GL_RGBA8, size.x, size.y);
        glNamedFramebufferRenderbuffer(framebuffer_.id(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER,
                                       colourBuffer_.id());
        if (glCheckNamedFramebufferStatus(framebuffer_.id(), GL_FRAMEBUFFER) !=
            GL_FRAMEBUFFER_COMPLETE)
            throw Error("offscreen framebuffer " + std::to_string(size.x) + "x" +
                        std::to_string(size.y) + " is incomplete");
        framebufferSize_ = size;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
}

io::Image RayCaster::render(const OrbitCamera& camera, const RenderSettings& settings)
{
    bindOffscreenTarget(settings.size);
    draw(camera, settings, {0, 0, settings.size.x, settings.size.y});
    io::Image image(settings.size.x, settings.size.y);
    std::vector<std::uint8_t> bottomUp(image.rgba.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, settings.size.x, settings.size.y, GL_RGBA, GL_UNSIGNED_BYTE,
                 bottomUp.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    gl::throwOnGlError("rendering the volume");
    const std::size_t rowBytes = std::size_t(settings.size.x) * 4;
    for (int y = 0; y < settings.size.y; ++y)
        std::memcpy(&image.rgba[std::size_t(y) * rowBytes],
                    &bottomUp[std::size_t(settings.size.y - 1 - y) * rowBytes], rowBytes);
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
           std::size_t(framebufferSize_.x) * framebufferSize_.y * 4 + clip_->gpuBytes();
}

} // namespace volclip::render
