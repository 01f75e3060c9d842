#include "clip/DepthLayers.h"

#include "clip/ScreenRect.h"

#include "volclip/core/Error.h"

namespace volclip::render {

namespace {

const io::Mesh& requireMesh(const ClipObject& object)
{
    if (!object.mesh || object.mesh->triangles.empty())
        throw Error(std::string(clipTechniqueName(object.technique)) +
                    " needs a clip mesh with triangles");
    return *object.mesh;
}

} // namespace

DepthLayers::DepthLayers(const ClipObject& object) : mesh_(requireMesh(object))
{
    const io::Mesh& mesh = *object.mesh;
    boxLow_ = glm::dvec3(mesh.positions.front());
    boxHigh_ = boxLow_;
    for (const glm::vec3& p : mesh.positions) {
        boxLow_ = glm::min(boxLow_, glm::dvec3(p));
        boxHigh_ = glm::max(boxHigh_, glm::dvec3(p));
    }
}

void DepthLayers::beginFrame()
{
    prepared_ = true;
    layerFirst_ = 0;
    layerCount_ = 0;
    eyeInside_ = false;
    rect_ = glm::ivec4(0);
}

void DepthLayers::prepare(const ClipObject& object, LayerTargets& targets, const ClipFrame& frame,
                          int& nextLayer)
{
    const glm::dmat4 clipFromObject = frame.clipFromWorld * object.worldFromObject;
    targets.setObject(glm::mat4(object.worldFromObject), frame.wireframe, frame.size);
    // Clears, rasterization and copies stay inside the object's screen rectangle.
    rect_ = screenRect(clipFromObject, boxLow_, boxHigh_, frame.size);
    if (isEmptyRect(rect_)) return;
    glEnable(GL_SCISSOR_TEST);
    glScissor(rect_.x, rect_.y, rect_.z - rect_.x, rect_.w - rect_.y);
    // A mirroring transform turns counter-clockwise triangles clockwise.
    const bool mirrored = glm::determinant(glm::dmat3(object.worldFromObject)) < 0.0;
    layerFirst_ = nextLayer;
    layerCount_ = makeLayers(
        targets, {object, frame, mesh_, glm::mat4(clipFromObject), rect_, mirrored}, nextLayer);
    nextLayer += layerCount_;
}

void DepthLayers::addDefines(const ClipSet& clips, std::vector<std::string>& defines) const
{
    addDefine(defines, "CLIP_ANY_DEPTH");
    // The overlay is drawn at depth-layer crossings only.
    if (clips.overlayOpacity > 0.0f) {
        addDefine(defines, "CLIP_OVERLAY");
        if (clips.overlayWireframe) addDefine(defines, "CLIP_WIREFRAME");
    }
}

void DepthLayers::bind(const ClipObject&, std::size_t index, const gl::Program& program,
                       const io::Grid&, GLuint) const
{
    const std::string at = uniformIndex(index);
    glProgramUniform1i(program.id(), gl::uniformLocation(program, "clipLayerFirst" + at),
                       layerFirst_);
    glProgramUniform1i(program.id(), gl::uniformLocation(program, "clipLayerCount" + at),
                       layerCount_);
    glProgramUniform1i(program.id(), gl::uniformLocation(program, "clipEyeInside" + at),
                       eyeInside_ ? 1 : 0);
    glProgramUniform4i(program.id(), gl::uniformLocation(program, "clipLayerRect" + at), rect_.x,
                       rect_.y, rect_.z, rect_.w);
}

glm::ivec4 DepthLayers::footprint(const ClipObject&, const glm::dmat4&, glm::ivec2 size) const
{
    // Outside its layers' rectangle a depth object holds a sample when the eye is inside.
    if (!prepared_ || eyeInside_) return {0, 0, size.x, size.y};
    return rect_;
}

std::size_t DepthLayers::gpuBytes(const ClipObject& object) const
{
    return object.mesh->positions.size() * 12 + object.mesh->triangles.size() * 12;
}

} // namespace volclip::render
