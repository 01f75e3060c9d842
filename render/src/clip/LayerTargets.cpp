#include "clip/LayerTargets.h"

#include "clip/ClipPart.h"

#include "volclip/gl/Program.h"

#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <string>

namespace volclip::render {

ClipMesh::ClipMesh(const io::Mesh& mesh)
{
    positions = gl::createBuffer();
    glNamedBufferStorage(positions.id(), GLsizeiptr(mesh.positions.size() * sizeof(glm::vec3)),
                         mesh.positions.data(), 0);
    triangles = gl::createBuffer();
    glNamedBufferStorage(triangles.id(), GLsizeiptr(mesh.triangles.size() * sizeof(glm::uvec3)),
                         mesh.triangles.data(), 0);
    indexCount = GLsizei(mesh.triangles.size() * 3);
    vertexArray = gl::createVertexArray();
    const GLuint vao = vertexArray.id();
    glVertexArrayVertexBuffer(vao, 0, positions.id(), 0, sizeof(glm::vec3));
    glVertexArrayElementBuffer(vao, triangles.id());
    const GLuint position = bindingNumber(Binding::MeshPosition);
    glEnableVertexArrayAttrib(vao, position);
    glVertexArrayAttribFormat(vao, position, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(vao, position, 0);
}

void ClipMesh::bind() const
{
    // For the wireframe: the layer shaders look up their triangle's corners (wireframe.glsl).
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, bindingNumber(Binding::MeshPositions),
                     positions.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, bindingNumber(Binding::MeshTriangles),
                     triangles.id());
    glBindVertexArray(vertexArray.id());
}

void LayerTargets::setClipSet(const ClipSet& clips)
{
    if (!layerProgram_ && !clips.objects.empty()) {
        layerProgram_ = gl::buildProgram(
            {{GL_VERTEX_SHADER, "clip_layer.vert"}, {GL_FRAGMENT_SHADER, "clip_layer.frag"}}, {});
        fragmentsProgram_ = gl::buildProgram(
            {{GL_VERTEX_SHADER, "clip_layer.vert"}, {GL_FRAGMENT_SHADER, "clip_fragments.frag"}},
            {});
        depthComplexity_ = gl::createBuffer();
        glNamedBufferStorage(depthComplexity_.id(), sizeof(GLuint), nullptr,
                             GL_DYNAMIC_STORAGE_BIT);
    }
    // The sort's local array is sized by the cap.
    sortProgram_ = gl::buildProgram({{GL_COMPUTE_SHADER, "clip_sort.comp"}},
                                    {"MAX_LAYERS " + std::to_string(clips.maxPeelLayers)});
    maxPeelLayers_ = clips.maxPeelLayers;
}

void LayerTargets::ensure(glm::ivec2 size, int layers)
{
    if (size != size_) {
        framebuffer_ = gl::createFramebuffer();
        // Attachment n takes the layer shader's output n.
        const GLenum depthAttachment = GL_COLOR_ATTACHMENT0 + bindingNumber(Binding::LayerDepth);
        const GLenum normalAttachment = GL_COLOR_ATTACHMENT0 + bindingNumber(Binding::LayerNormal);
        nearest_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(nearest_.id(), 1, GL_R32F, size.x, size.y);
        glNamedFramebufferTexture(framebuffer_.id(), depthAttachment, nearest_.id(), 0);
        nearestNormal_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(nearestNormal_.id(), 1, GL_RGBA16F, size.x, size.y);
        glNamedFramebufferTexture(framebuffer_.id(), normalAttachment, nearestNormal_.id(), 0);
        const GLenum drawBuffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
        glNamedFramebufferDrawBuffers(framebuffer_.id(), 2, drawBuffers);
        fragmentCounts_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(fragmentCounts_.id(), 1, GL_R32UI, size.x, size.y);
        depthBuffer_ = gl::createRenderbuffer();
        glNamedRenderbufferStorage(depthBuffer_.id(), GL_DEPTH_COMPONENT32F, size.x, size.y);
        glNamedFramebufferRenderbuffer(framebuffer_.id(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER,
                                       depthBuffer_.id());
        const std::string name =
            "clip layer framebuffer " + std::to_string(size.x) + "x" + std::to_string(size.y);
        gl::throwOnGlError(("allocating the " + name).c_str());
        gl::throwIfIncomplete(framebuffer_.id(), name.c_str());
        layersAllocated_ = 0;
        size_ = size;
    }
    if (layers > layersAllocated_) {
        layers_ = gl::createTexture(GL_TEXTURE_2D_ARRAY);
        glTextureStorage3D(layers_.id(), 1, GL_R32F, size.x, size.y, layers);
        glTextureParameteri(layers_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(layers_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        layerNormals_ = gl::createTexture(GL_TEXTURE_2D_ARRAY);
        glTextureStorage3D(layerNormals_.id(), 1, GL_RGBA16F, size.x, size.y, layers);
        glTextureParameteri(layerNormals_.id(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(layerNormals_.id(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        // size.x * size.y * layers * 12 bytes: with many peel layers, the largest allocation.
        gl::throwOnGlError(("allocating " + std::to_string(layers) + " clip depth layers of " +
                            std::to_string(size.x) + "x" + std::to_string(size.y))
                               .c_str());
        layersAllocated_ = layers;
    }
}

GLint LayerTargets::bind(glm::ivec2 size, int layers)
{
    GLint previousFramebuffer = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previousFramebuffer);
    ensure(size, layers);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
    glViewport(0, 0, size.x, size.y);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    // Surfaces between the eye and the near plane still count for the parity: clamp them to
    // the near plane instead of clipping them away.
    glEnable(GL_DEPTH_CLAMP);
    glUseProgram(layerProgram_.id());
    return previousFramebuffer;
}

void LayerTargets::unbind(GLint previousFramebuffer)
{
    glBindVertexArray(0);
    glUseProgram(0);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DEPTH_CLAMP);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glFrontFace(GL_CCW);
    glBindFramebuffer(GL_FRAMEBUFFER, GLuint(previousFramebuffer));
    gl::throwOnGlError("rendering clip depth layers");
}

void LayerTargets::setObject(const glm::mat4& worldFromObject, bool wireframe, glm::ivec2 size)
{
    for (const gl::Program* program : {&layerProgram_, &fragmentsProgram_}) {
        const GLuint id = program->id();
        glProgramUniformMatrix4fv(id, gl::uniformLocation(*program, "worldFromObject"), 1, GL_FALSE,
                                  glm::value_ptr(worldFromObject));
        glProgramUniform1i(id, gl::uniformLocation(*program, "wireframe"), wireframe ? 1 : 0);
        glProgramUniform2f(id, gl::uniformLocation(*program, "layerViewport"), float(size.x),
                           float(size.y));
    }
}

void LayerTargets::renderNearest(const ClipMesh& mesh, const glm::mat4& clipFromObject, GLenum cull,
                                 bool frontIsClockwise)
{
    // worldFromObject is set by setObject() for both layer programs.
    const float noCrossing = 1.0f;
    const float farDepth = 1.0f;
    const float noNormal[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(framebuffer_.id(), GL_COLOR,
                              GLint(bindingNumber(Binding::LayerDepth)), &noCrossing);
    glClearNamedFramebufferfv(framebuffer_.id(), GL_COLOR,
                              GLint(bindingNumber(Binding::LayerNormal)), noNormal);
    glClearNamedFramebufferfv(framebuffer_.id(), GL_DEPTH, 0, &farDepth);
    glProgramUniformMatrix4fv(layerProgram_.id(),
                              gl::uniformLocation(layerProgram_, "clipFromObject"), 1, GL_FALSE,
                              glm::value_ptr(clipFromObject));
    if (cull == GL_NONE) {
        glDisable(GL_CULL_FACE);
    } else {
        glEnable(GL_CULL_FACE);
        glCullFace(cull);
    }
    glFrontFace(frontIsClockwise ? GL_CW : GL_CCW);
    mesh.bind();
    glDrawElements(GL_TRIANGLES, mesh.indexCount, GL_UNSIGNED_INT, nullptr);
}

void LayerTargets::keepNearest(const glm::ivec4& rect, int layer)
{
    glCopyImageSubData(nearest_.id(), GL_TEXTURE_2D, 0, rect.x, rect.y, 0, layers_.id(),
                       GL_TEXTURE_2D_ARRAY, 0, rect.x, rect.y, layer, rect.z - rect.x,
                       rect.w - rect.y, 1);
    glCopyImageSubData(nearestNormal_.id(), GL_TEXTURE_2D, 0, rect.x, rect.y, 0, layerNormals_.id(),
                       GL_TEXTURE_2D_ARRAY, 0, rect.x, rect.y, layer, rect.z - rect.x,
                       rect.w - rect.y, 1);
}

int LayerTargets::peelInOnePass(const ClipMesh& mesh, const glm::mat4& clipFromObject,
                                const glm::ivec4& rect, int layerFirst)
{
    const GLuint zero = 0;
    glClearTexSubImage(fragmentCounts_.id(), 0, rect.x, rect.y, 0, rect.z - rect.x, rect.w - rect.y,
                       1, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glNamedBufferSubData(depthComplexity_.id(), 0, sizeof(GLuint), &zero);
    const GLuint program = fragmentsProgram_.id();
    glUseProgram(program);
    glProgramUniformMatrix4fv(program, gl::uniformLocation(fragmentsProgram_, "clipFromObject"), 1,
                              GL_FALSE, glm::value_ptr(clipFromObject));
    glProgramUniform1i(program, gl::uniformLocation(fragmentsProgram_, "layerFirst"), layerFirst);
    glProgramUniform1i(program, gl::uniformLocation(fragmentsProgram_, "layerCap"), maxPeelLayers_);
    glBindImageTexture(bindingNumber(Binding::FragmentCounts), fragmentCounts_.id(), 0, GL_FALSE, 0,
                       GL_READ_WRITE, GL_R32UI);
    glBindImageTexture(bindingNumber(Binding::LayerDepthImage), layers_.id(), 0, GL_TRUE, 0,
                       GL_READ_WRITE, GL_R32F);
    glBindImageTexture(bindingNumber(Binding::LayerNormalImage), layerNormals_.id(), 0, GL_TRUE, 0,
                       GL_READ_WRITE, GL_RGBA16F);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, bindingNumber(Binding::DepthComplexity),
                     depthComplexity_.id());
    // Every fragment counts, front or back facing, hidden or not.
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    mesh.bind();
    glDrawElements(GL_TRIANGLES, mesh.indexCount, GL_UNSIGNED_INT, nullptr);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glEnable(GL_DEPTH_TEST);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    GLuint maxFragments = 0;
    glGetNamedBufferSubData(depthComplexity_.id(), 0, sizeof(GLuint), &maxFragments);
    if (int(maxFragments) > maxPeelLayers_) capReached_ = true;
    const int layers = std::min(int(maxFragments), maxPeelLayers_);
    if (layers > 0) {
        const GLuint sort = sortProgram_.id();
        glUseProgram(sort);
        glProgramUniform4i(sort, gl::uniformLocation(sortProgram_, "rect"), rect.x, rect.y, rect.z,
                           rect.w);
        glProgramUniform1i(sort, gl::uniformLocation(sortProgram_, "layerFirst"), layerFirst);
        glProgramUniform1i(sort, gl::uniformLocation(sortProgram_, "layerCount"), layers);
        const int group = kLayerSortGroupSize;
        glDispatchCompute(GLuint((rect.z - rect.x + group - 1) / group),
                          GLuint((rect.w - rect.y + group - 1) / group), 1);
    }
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
    glUseProgram(layerProgram_.id());
    return layers;
}

void LayerTargets::bindLayers() const
{
    if (layers_) glBindTextureUnit(bindingNumber(Binding::ClipLayers), layers_.id());
    if (layerNormals_)
        glBindTextureUnit(bindingNumber(Binding::ClipLayerNormals), layerNormals_.id());
}

std::size_t LayerTargets::gpuBytes() const
{
    // Nearest-layer target, depth buffer, fragment counts, and the layers.
    return std::size_t(size_.x) * size_.y * (4 * 3 + 8 + 12 * std::size_t(layersAllocated_));
}

} // namespace volclip::render
