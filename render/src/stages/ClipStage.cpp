#include "stages/ClipStage.h"

#include "clip/ClipTechniques.h"

#include "volclip/gl/Debug.h"
#include "volclip/core/Error.h"
#include "volclip/render/RayGeometry.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <string>

namespace volclip::render {

void ClipStage::setClipSet(const ClipSet& clips)
{
    VOLCLIP_CHECK(int(clips.objects.size()) <= kMaxClipObjects);
    // A technique that lacks its geometry throws: then no clip objects are left, not half of
    // them, and the planes.
    clips_ = {};
    clips_.planes = clips.planes;
    parts_.clear();
    std::vector<std::unique_ptr<ClipPart>> parts;
    for (const ClipObject& object : clips.objects) parts.push_back(makeClipPart(object, clips));
    if (!linearSampler_) {
        linearSampler_ = gl::createSampler();
        const GLuint sampler = linearSampler_.id();
        glSamplerParameteri(sampler, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glSamplerParameteri(sampler, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
            glSamplerParameteri(sampler, wrap, GL_CLAMP_TO_BORDER);
        const float border[4] = {0.0f, 0.0f, 0.0f, 0.0f};
        glSamplerParameterfv(sampler, GL_TEXTURE_BORDER_COLOR, border);
    }
    gl::throwOnGlError("uploading clip objects");
    targets_.setClipSet(clips);
    clips_ = clips;
    parts_ = std::move(parts);
    layerCount_.assign(parts_.size(), 0);
}

void ClipStage::setPlanes(const std::vector<ClipPlane>& planes)
{
    VOLCLIP_CHECK(planes.size() == clips_.planes.size());
    clips_.planes = planes;
}

void ClipStage::setTransform(std::size_t object, const glm::dmat4& worldFromObject)
{
    VOLCLIP_CHECK(object < clips_.objects.size());
    clips_.objects[object].worldFromObject = worldFromObject;
}

void ClipStage::prepare(const StageFrame& stageFrame)
{
    if (!active()) return;
    const glm::dmat4 clipFromWorld = stageFrame.geometry.clipFromWorld;
    const glm::ivec2 size = stageFrame.geometry.size;
    targets_.beginFrame();
    layerCount_.assign(parts_.size(), 0);
    int totalLayers = 0;
    for (const auto& part : parts_) {
        part->beginFrame();
        totalLayers += part->layerCapacity();
    }
    if (totalLayers == 0) return;

    const ClipFrame frame{clipFromWorld, stageFrame.camera.eyeWorld(), size,
                          clips_.overlayOpacity > 0.0f && clips_.overlayWireframe};
    const GLint previousFramebuffer = targets_.bind(size, totalLayers);
    int nextLayer = 0;
    for (std::size_t i = 0; i < parts_.size(); ++i) {
        if (parts_[i]->layerCapacity() == 0) continue;
        parts_[i]->prepare(clips_.objects[i], targets_, frame, nextLayer);
        layerCount_[i] = parts_[i]->layerCount();
    }
    targets_.unbind(previousFramebuffer);
}

void ClipStage::addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const
{
    if (!shape.withClip) return;
    // The shaders' VOLCLIP_TECHNIQUE_* and VOLCLIP_OPERATION_* are the enums' values.
    std::string techniques;
    std::string operations;
    std::string voxel;
    for (std::size_t i = 0; i < clips_.objects.size(); ++i) {
        const std::string separator = i == 0 ? "" : ",";
        techniques += separator + std::to_string(int(clips_.objects[i].technique));
        operations += separator + std::to_string(int(clips_.objects[i].operation));
        voxel += separator + (parts_[i]->family() == ClipFamily::VoxelVolume ? "true" : "false");
    }
    defines.insert(defines.end(),
                   {
                       "CLIP",
                       "CLIP_COUNT " + std::to_string(clips_.objects.size()),
                       "CLIP_TECHNIQUES " + techniques,
                       "CLIP_OPERATIONS " + operations,
                       "CLIP_VOXEL_OBJECTS " + voxel,
                       std::string("CLIP_PROBE ") + (clips_.mode == ClipMode::Probe ? "1" : "0"),
                   });
    // Each technique present once, and its family's list of them for clip.glsl's hooks.
    for (const ClipFamily family : {ClipFamily::DepthLayers, ClipFamily::VoxelVolume}) {
        std::vector<std::string> present;
        for (std::size_t i = 0; i < parts_.size(); ++i)
            if (parts_[i]->family() == family)
                addDefine(present, shaderToken(clipTechniqueName(clips_.objects[i].technique)));
        std::string list = std::string(familyTechniqueList(family)) + "(X)";
        for (const std::string& token : present) {
            list += " X(" + token + ")";
            defines.push_back("CLIP_HAS_" + token);
        }
        defines.push_back(list);
    }
    for (const auto& part : parts_) part->addDefines(clips_, defines);
    // The clip surface overlay is drawn once, by the anatomy's program.
    if (shape.overlayPass)
        defines.erase(std::remove_if(defines.begin(), defines.end(),
                                     [](const std::string& d) {
                                         return d == "CLIP_OVERLAY" || d == "CLIP_WIREFRAME";
                                     }),
                      defines.end());
    if (shape.shading && clips_.surfaceShadingVoxels > 0.0f)
        defines.emplace_back("CLIP_SURFACE_SHADING");
}

glm::ivec4 ClipStage::footprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const
{
    glm::ivec4 footprint(size.x, size.y, 0, 0); // empty
    for (std::size_t i = 0; i < parts_.size(); ++i) {
        const glm::ivec4 rect = parts_[i]->footprint(clips_.objects[i], clipFromWorld, size);
        if (rect.z <= rect.x || rect.w <= rect.y) continue;
        footprint =
            glm::ivec4(glm::min(glm::ivec2(footprint), glm::ivec2(rect)),
                       glm::max(glm::ivec2(footprint.z, footprint.w), glm::ivec2(rect.z, rect.w)));
    }
    return footprint;
}

void ClipStage::bind(const gl::Program& program, const ProgramShape& shape,
                     const StageFrame& frame) const
{
    const io::Grid& volumeGrid = frame.volume.grid;
    const GLuint id = program.id();
    const std::vector<glm::vec4> planes =
        enabled_ ? voxelPlanes(clips_.planes, volumeGrid) : std::vector<glm::vec4>{};
    glProgramUniform1i(id, gl::uniformLocation(program, "clipPlaneCount"), GLint(planes.size()));
    if (!planes.empty())
        glProgramUniform4fv(id, gl::uniformLocation(program, "clipPlanesVoxel"),
                            GLsizei(planes.size()), glm::value_ptr(planes[0]));
    if (!shape.withClip) return;
    for (std::size_t i = 0; i < parts_.size(); ++i)
        parts_[i]->bind(clips_.objects[i], i, program, volumeGrid, linearSampler_.id());
    targets_.bindLayers();
    glProgramUniform1f(id, gl::uniformLocation(program, "clipSurfaceShading"),
                       clips_.surfaceShadingVoxels);
    glProgramUniform4f(id, gl::uniformLocation(program, "clipOverlay"), clips_.overlayColour.r,
                       clips_.overlayColour.g, clips_.overlayColour.b, clips_.overlayOpacity);
}

std::size_t ClipStage::gpuBytes() const
{
    std::size_t bytes = targets_.gpuBytes();
    for (std::size_t i = 0; i < parts_.size(); ++i) bytes += parts_[i]->gpuBytes(clips_.objects[i]);
    return bytes;
}

} // namespace volclip::render
