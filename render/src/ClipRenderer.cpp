#include "ClipRenderer.h"

#include "volclip/gl/Program.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/io/Error.h"
#include "volclip/render/ClipTransforms.h"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace volclip::render {

namespace {

/// Pixels (x0, y0, x1, y1) the projection of a box can cover; the whole viewport when part of
/// the box is at or behind the eye.
glm::ivec4 screenRect(const glm::dmat4& clipFromObject, const glm::dvec3& low,
                      const glm::dvec3& high, glm::ivec2 size)
{
    glm::dvec2 lo(1e300);
    glm::dvec2 hi(-1e300);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 p{(corner & 1) ? high.x : low.x, (corner & 2) ? high.y : low.y,
                           (corner & 4) ? high.z : low.z};
        const glm::dvec4 clip = clipFromObject * glm::dvec4(p, 1.0);
        if (clip.w <= 1e-9) return {0, 0, size.x, size.y};
        const glm::dvec2 window = (glm::dvec2(clip) / clip.w * 0.5 + 0.5) * glm::dvec2(size);
        lo = glm::min(lo, window);
        hi = glm::max(hi, window);
    }
    // One pixel of margin for rasterization at the rectangle's edge.
    const glm::ivec2 first = glm::clamp(glm::ivec2(glm::floor(lo)) - 1, glm::ivec2(0), size);
    const glm::ivec2 last = glm::clamp(glm::ivec2(glm::ceil(hi)) + 1, glm::ivec2(0), size);
    return {first.x, first.y, last.x, last.y};
}

/// Binary clip volumes, per block of kClipBlockVoxels^3 voxels: 0 where the block holds both
/// states, else its Chebyshev distance in blocks to the nearest such block (at most 255). A
/// block's state counts a voxel of border, so that any lookup in the block agrees with it however
/// its coordinates round, and so that two neighbouring blocks of one state each share it: all
/// blocks less than the distance away are of this block's state, and a march through the clip
/// volume jumps over that cube of blocks (clip.glsl, uniformBlockT). Voxels past the grid count
/// as outside (the texture's border). kClipBlockVoxels: Bindings.h.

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
                            (volume.values[volume.grid.index(x, y, z)] > 127 ? inside : outside) = true;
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

/// For the sphere tracing of clip.glsl: the ray parameter (volume voxels) along which a distance
/// volume's value can change by 1 at most. The value is 0.5 - d / (2 bandMm), so it changes by
/// 1 over 2 bandMm of object distance; the trilinear interpolant of a distance field changes by
/// at most one spacing per spacing along each axis, so by sqrt(3) times the distance moved at
/// most; one volume voxel of t moves at most the largest singular value of objectFromVoxel.
double safeTPerValue(const ClipObject& object, const glm::dmat4& objectFromVoxel)
{
    if (object.technique != ClipTechnique::VoxelDistance || !object.volume ||
        !(object.volume->bandMm > 0.0f))
        return 0.0;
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

GLint location(GLuint program, const std::string& name)
{
    return glGetUniformLocation(program, name.c_str());
}

} // namespace

void ClipRenderer::setClipSet(const ClipSet& clips)
{
    VOLCLIP_CHECK(int(clips.objects.size()) <= kMaxClipObjects);
    clips_ = clips;
    gpu_.clear();
    gpu_.resize(clips.objects.size());
    for (std::size_t i = 0; i < clips.objects.size(); ++i) {
        const ClipObject& object = clips.objects[i];
        GpuObject& gpu = gpu_[i];
        if (isDepthTechnique(object.technique)) {
            if (!object.mesh || object.mesh->triangles.empty())
                throw Error(std::string(clipTechniqueName(object.technique)) +
                            " needs a clip mesh with triangles");
            const io::Mesh& mesh = *object.mesh;
            gpu.positions = gl::createBuffer();
            glNamedBufferStorage(gpu.positions.id(), GLsizeiptr(mesh.positions.size() * sizeof(glm::vec3)),
                                 mesh.positions.data(), 0);
            gpu.triangles = gl::createBuffer();
            glNamedBufferStorage(gpu.triangles.id(), GLsizeiptr(mesh.triangles.size() * sizeof(glm::uvec3)),
                                 mesh.triangles.data(), 0);
            gpu.indexCount = GLsizei(mesh.triangles.size() * 3);
            gpu.vertexArray = gl::createVertexArray();
            const GLuint vao = gpu.vertexArray.id();
            glVertexArrayVertexBuffer(vao, 0, gpu.positions.id(), 0, sizeof(glm::vec3));
            glVertexArrayElementBuffer(vao, gpu.triangles.id());
            const GLuint position = bindingNumber(Binding::MeshPosition);
            glEnableVertexArrayAttrib(vao, position);
            glVertexArrayAttribFormat(vao, position, 3, GL_FLOAT, GL_FALSE, 0);
            glVertexArrayAttribBinding(vao, position, 0);
            gpu.intersector = std::make_unique<RayMeshIntersector>(mesh);
            gpu.boxLow = glm::dvec3(mesh.positions.front());
            gpu.boxHigh = gpu.boxLow;
            for (const glm::vec3& p : mesh.positions) {
                gpu.boxLow = glm::min(gpu.boxLow, glm::dvec3(p));
                gpu.boxHigh = glm::max(gpu.boxHigh, glm::dvec3(p));
            }
        } else {
            if (!object.volume || object.volume->values.empty())
                throw Error(std::string(clipTechniqueName(object.technique)) +
                            " needs a clip volume");
            const ClipVolume& volume = *object.volume;
            clipVolumeInsideBox(volume, gpu.insideLow, gpu.insideHigh);
            // Outside the texture: outside the clip object.
            const auto upload = [](gl::Texture& texture, glm::ivec3 dims, const void* data, GLint filter) {
                texture = gl::createTexture3D(dims, GL_R8, GL_RED, GL_UNSIGNED_BYTE, data,
                                              {filter, GL_CLAMP_TO_BORDER, glm::vec4(0.0f)});
            };
            if (object.technique == ClipTechnique::VoxelDistance) {
                // §6 distance volume, trilinear: only its inside box (and a margin).
                const ClipBoxField field = clipBoxField(volume);
                if (!field.empty()) {
                    upload(gpu.volume, field.dims, field.values.data(), GL_LINEAR);
                    gpu.volumeScale = field.scale;
                    gpu.volumeOffset = field.offset;
                    gpu.volumeBytes = field.values.size();
                } else { // nothing inside: a texel of outside
                    const std::uint8_t outside = 0;
                    upload(gpu.volume, glm::ivec3(1), &outside, GL_LINEAR);
                    gpu.volumeBytes = 1;
                }
            } else {
                // §6 binary volume, nearest, and its blocks of one state.
                upload(gpu.volume, volume.grid.dims, volume.values.data(), GL_NEAREST);
                glm::ivec3 blockDims;
                const std::vector<std::uint8_t> blocks = binaryClipBlocks(volume, blockDims);
                gpu.blocks = gl::createTexture3D(blockDims, GL_R8UI, GL_RED_INTEGER, GL_UNSIGNED_BYTE,
                                                 blocks.data(), {GL_NEAREST, GL_CLAMP_TO_EDGE});
                gpu.volumeBytes = volume.values.size() + blocks.size();
            }
        }
    }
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
    if (!layerProgram_ && !clips.objects.empty()) {
        layerProgram_ = gl::buildProgram(
            {{GL_VERTEX_SHADER, "clip_layer.vert"}, {GL_FRAGMENT_SHADER, "clip_layer.frag"}}, {});
        fragmentsProgram_ = gl::buildProgram({{GL_VERTEX_SHADER, "clip_layer.vert"},
                                              {GL_FRAGMENT_SHADER, "clip_fragments.frag"}},
                                             {});
        depthComplexity_ = gl::createBuffer();
        glNamedBufferStorage(depthComplexity_.id(), sizeof(GLuint), nullptr,
                             GL_DYNAMIC_STORAGE_BIT);
    }
    // The sort's local array is sized by the cap.
    sortProgram_ = gl::buildProgram({{GL_COMPUTE_SHADER, "clip_sort.comp"}},
                                    {"MAX_LAYERS " + std::to_string(clips.maxPeelLayers)});
}

int ClipRenderer::layerCapacity(const ClipObject& object) const
{
    switch (object.technique) {
    case ClipTechnique::DepthSingle: return 1;
    case ClipTechnique::DepthPair: return 2;
    case ClipTechnique::DepthPeel: return clips_.maxPeelLayers;
    default: return 0;
    }
}

void ClipRenderer::ensureTargets(glm::ivec2 size, int layers)
{
    if (size != size_) {
        framebuffer_ = gl::createFramebuffer();
        nearest_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(nearest_.id(), 1, GL_R32F, size.x, size.y);
        // Attachment n takes the layer shader's output n.
        const GLenum depthAttachment = GL_COLOR_ATTACHMENT0 + bindingNumber(Binding::LayerDepth);
        const GLenum normalAttachment = GL_COLOR_ATTACHMENT0 + bindingNumber(Binding::LayerNormal);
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

void ClipRenderer::bindMeshBuffers(const GpuObject& gpu)
{
    // For the wireframe: the layer shaders look up their triangle's corners (wireframe.glsl).
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, bindingNumber(Binding::MeshPositions), gpu.positions.id());
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, bindingNumber(Binding::MeshTriangles), gpu.triangles.id());
}

void ClipRenderer::renderLayer(const GpuObject& gpu, const glm::mat4& clipFromObject, GLenum cull,
                               bool frontIsClockwise)
{
    // worldFromObject is set by prepare() for both layer programs.
    const float noCrossing = 1.0f;
    const float farDepth = 1.0f;
    const float noNormal[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(framebuffer_.id(), GL_COLOR, GLint(bindingNumber(Binding::LayerDepth)), &noCrossing);
    glClearNamedFramebufferfv(framebuffer_.id(), GL_COLOR, GLint(bindingNumber(Binding::LayerNormal)), noNormal);
    glClearNamedFramebufferfv(framebuffer_.id(), GL_DEPTH, 0, &farDepth);
    const GLuint program = layerProgram_.id();
    glProgramUniformMatrix4fv(program, location(program, "clipFromObject"), 1, GL_FALSE,
                              glm::value_ptr(clipFromObject));
    if (cull == GL_NONE) {
        glDisable(GL_CULL_FACE);
    } else {
        glEnable(GL_CULL_FACE);
        glCullFace(cull);
    }
    glFrontFace(frontIsClockwise ? GL_CW : GL_CCW);
    bindMeshBuffers(gpu);
    glBindVertexArray(gpu.vertexArray.id());
    glDrawElements(GL_TRIANGLES, gpu.indexCount, GL_UNSIGNED_INT, nullptr);
}

void ClipRenderer::peelInOnePass(const GpuObject& gpu, const glm::mat4& clipFromObject,
                                 const glm::ivec4& rect, int layerFirst, int& layers)
{
    const GLuint zero = 0;
    glClearTexSubImage(fragmentCounts_.id(), 0, rect.x, rect.y, 0, rect.z - rect.x,
                       rect.w - rect.y, 1, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
    glNamedBufferSubData(depthComplexity_.id(), 0, sizeof(GLuint), &zero);
    const GLuint program = fragmentsProgram_.id();
    glUseProgram(program);
    glProgramUniformMatrix4fv(program, location(program, "clipFromObject"), 1, GL_FALSE,
                              glm::value_ptr(clipFromObject));
    glProgramUniform1i(program, location(program, "layerFirst"), layerFirst);
    glProgramUniform1i(program, location(program, "layerCap"), clips_.maxPeelLayers);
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
    bindMeshBuffers(gpu);
    glBindVertexArray(gpu.vertexArray.id());
    glDrawElements(GL_TRIANGLES, gpu.indexCount, GL_UNSIGNED_INT, nullptr);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glEnable(GL_DEPTH_TEST);
    glMemoryBarrier(GL_SHADER_IMAGE_ACCESS_BARRIER_BIT | GL_BUFFER_UPDATE_BARRIER_BIT);
    GLuint maxFragments = 0;
    glGetNamedBufferSubData(depthComplexity_.id(), 0, sizeof(GLuint), &maxFragments);
    if (int(maxFragments) > clips_.maxPeelLayers) capReached_ = true;
    layers = std::min(int(maxFragments), clips_.maxPeelLayers);
    if (layers > 0) {
        const GLuint sort = sortProgram_.id();
        glUseProgram(sort);
        glProgramUniform4i(sort, location(sort, "rect"), rect.x, rect.y, rect.z, rect.w);
        glProgramUniform1i(sort, location(sort, "layerFirst"), layerFirst);
        glProgramUniform1i(sort, location(sort, "layerCount"), layers);
        const int group = kLayerSortGroupSize;
        glDispatchCompute(GLuint((rect.z - rect.x + group - 1) / group),
                          GLuint((rect.w - rect.y + group - 1) / group), 1);
    }
    glMemoryBarrier(GL_TEXTURE_FETCH_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
    glUseProgram(layerProgram_.id());
}

void ClipRenderer::prepare(const glm::dmat4& clipFromWorld, const glm::dvec3& eyeWorld,
                           glm::ivec2 size)
{
    const std::size_t count = clips_.objects.size();
    layerFirst_.assign(count, 0);
    layerCount_.assign(count, 0);
    eyeInside_.assign(count, 0);
    layerRect_.assign(count, glm::ivec4(0));
    capReached_ = false;
    int totalLayers = 0;
    for (const ClipObject& object : clips_.objects) totalLayers += layerCapacity(object);
    if (totalLayers == 0) return;

    GLint previousFramebuffer = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &previousFramebuffer);
    ensureTargets(size, totalLayers);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
    glViewport(0, 0, size.x, size.y);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    // Surfaces between the eye and the near plane still count for the parity: clamp them to
    // the near plane instead of clipping them away.
    glEnable(GL_DEPTH_CLAMP);
    glUseProgram(layerProgram_.id());

    int nextLayer = 0;
    for (std::size_t i = 0; i < count; ++i) {
        const ClipObject& object = clips_.objects[i];
        const int capacity = layerCapacity(object);
        if (capacity == 0) continue;
        const GpuObject& gpu = gpu_[i];
        const glm::mat4 clipFromObject = glm::mat4(clipFromWorld * object.worldFromObject);
        const glm::mat4 worldFromObject = glm::mat4(object.worldFromObject);
        for (const gl::Program* program : {&layerProgram_, &fragmentsProgram_}) {
            const GLuint id = program->id();
            glProgramUniformMatrix4fv(id, location(id, "worldFromObject"), 1, GL_FALSE,
                                      glm::value_ptr(worldFromObject));
            glProgramUniform1i(id, location(id, "wireframe"),
                               clips_.overlayOpacity > 0.0f && clips_.overlayWireframe ? 1 : 0);
            glProgramUniform2f(id, location(id, "layerViewport"), float(size.x), float(size.y));
        }
        // Clears, rasterization and copies stay inside the object's screen rectangle.
        const glm::ivec4 rect =
            screenRect(clipFromWorld * object.worldFromObject, gpu.boxLow, gpu.boxHigh, size);
        layerRect_[i] = rect;
        if (rect.z <= rect.x || rect.w <= rect.y) continue;
        glEnable(GL_SCISSOR_TEST);
        glScissor(rect.x, rect.y, rect.z - rect.x, rect.w - rect.y);
        // A mirroring transform turns counter-clockwise triangles clockwise.
        const bool mirrored = glm::determinant(glm::dmat3(object.worldFromObject)) < 0.0;
        layerFirst_[i] = nextLayer;
        const auto keep = [&] {
            glCopyImageSubData(nearest_.id(), GL_TEXTURE_2D, 0, rect.x, rect.y, 0,
                               layers_.id(), GL_TEXTURE_2D_ARRAY, 0, rect.x, rect.y, nextLayer,
                               rect.z - rect.x, rect.w - rect.y, 1);
            glCopyImageSubData(nearestNormal_.id(), GL_TEXTURE_2D, 0, rect.x, rect.y, 0,
                               layerNormals_.id(), GL_TEXTURE_2D_ARRAY, 0, rect.x, rect.y,
                               nextLayer, rect.z - rect.x, rect.w - rect.y, 1);
            ++nextLayer;
            ++layerCount_[i];
        };
        if (object.technique == ClipTechnique::DepthSingle) {
            renderLayer(gpu, clipFromObject, GL_NONE, mirrored);
            keep();
        } else if (object.technique == ClipTechnique::DepthPair) {
            renderLayer(gpu, clipFromObject, GL_BACK, mirrored); // front faces
            keep();
            renderLayer(gpu, clipFromObject, GL_FRONT, mirrored); // back faces
            keep();
        } else {
            const glm::dvec3 eyeObject =
                glm::dvec3(glm::inverse(object.worldFromObject) * glm::dvec4(eyeWorld, 1.0));
            eyeInside_[i] = gpu.intersector->contains(eyeObject) ? 1 : 0;
            int layers = 0;
            peelInOnePass(gpu, clipFromObject, rect, nextLayer, layers);
            nextLayer += layers;
            layerCount_[i] = layers;
        }
    }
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

std::vector<std::string> ClipRenderer::shaderDefines(bool shading) const
{
    std::string techniques;
    std::string operations;
    bool anyDepth = false;
    bool anyVoxel = false;
    for (const ClipObject& object : clips_.objects) {
        const std::string separator = techniques.empty() ? "" : ",";
        // The shaders' VOLCLIP_TECHNIQUE_* and VOLCLIP_OPERATION_* are the enums' values.
        techniques += separator + std::to_string(int(object.technique));
        operations += separator + std::to_string(int(object.operation));
        (isDepthTechnique(object.technique) ? anyDepth : anyVoxel) = true;
    }
    std::vector<std::string> defines = {
        "CLIP",
        "CLIP_COUNT " + std::to_string(clips_.objects.size()),
        "CLIP_TECHNIQUES " + techniques,
        "CLIP_OPERATIONS " + operations,
        std::string("CLIP_PROBE ") + (clips_.mode == ClipMode::Probe ? "1" : "0"),
    };
    if (anyDepth) defines.emplace_back("CLIP_ANY_DEPTH");
    if (anyVoxel) defines.emplace_back("CLIP_ANY_VOXEL");
    for (const ClipObject& object : clips_.objects)
        if (object.technique == ClipTechnique::VoxelBinary) {
            defines.emplace_back("CLIP_ANY_BINARY");
            break;
        }
    for (const ClipObject& object : clips_.objects)
        if (object.technique == ClipTechnique::VoxelDistance && object.volume &&
            object.volume->bandMm > 0.0f) {
            defines.emplace_back("CLIP_ANY_DISTANCE");
            break;
        }
    // The overlay is drawn at depth-layer crossings only.
    if (anyDepth && clips_.overlayOpacity > 0.0f) {
        defines.emplace_back("CLIP_OVERLAY");
        if (clips_.overlayWireframe) defines.emplace_back("CLIP_WIREFRAME");
    }
    if (shading && clips_.surfaceShadingVoxels > 0.0f) defines.emplace_back("CLIP_SURFACE_SHADING");
    return defines;
}

glm::ivec4 ClipRenderer::footprint(const glm::dmat4& clipFromWorld, glm::ivec2 size) const
{
    const glm::ivec4 whole(0, 0, size.x, size.y);
    glm::ivec4 footprint(size.x, size.y, 0, 0); // empty
    for (std::size_t i = 0; i < clips_.objects.size(); ++i) {
        const ClipObject& object = clips_.objects[i];
        glm::ivec4 rect(0);
        if (isDepthTechnique(object.technique)) {
            // Outside its layers' rectangle a depth object holds a sample when the eye is inside.
            if (i >= layerRect_.size() || eyeInside_[i] != 0) return whole;
            rect = layerRect_[i];
        } else if (object.volume) {
            const GpuObject& gpu = gpu_[i];
            if (!glm::all(glm::lessThan(gpu.insideLow, gpu.insideHigh))) continue; // all outside
            // The inside box in clip voxels (texture coordinates are voxel corners).
            const glm::dvec3 dims(object.volume->grid.dims);
            const glm::dvec3 low = glm::dvec3(gpu.insideLow) * dims - 0.5;
            const glm::dvec3 high = glm::dvec3(gpu.insideHigh) * dims - 0.5;
            rect = screenRect(clipFromWorld * object.worldFromObject * object.volume->grid.worldFromVoxel,
                              low, high, size);
        }
        if (rect.z <= rect.x || rect.w <= rect.y) continue;
        footprint = glm::ivec4(glm::min(glm::ivec2(footprint), glm::ivec2(rect)),
                               glm::max(glm::ivec2(footprint.z, footprint.w), glm::ivec2(rect.z, rect.w)));
    }
    return footprint;
}

void ClipRenderer::bind(GLuint program, const io::Grid& volumeGrid) const
{
    const int count = int(clips_.objects.size());
    for (int i = 0; i < count; ++i) {
        const ClipObject& object = clips_.objects[std::size_t(i)];
        const std::string index = "[" + std::to_string(i) + "]";
        const std::size_t u = std::size_t(i);
        glProgramUniform1i(program, location(program, "clipLayerFirst" + index),
                           u < layerFirst_.size() ? layerFirst_[u] : 0);
        glProgramUniform1i(program, location(program, "clipLayerCount" + index),
                           u < layerCount_.size() ? layerCount_[u] : 0);
        glProgramUniform1i(program, location(program, "clipEyeInside" + index),
                           u < eyeInside_.size() ? eyeInside_[u] : 0);
        const glm::ivec4 rect = u < layerRect_.size() ? layerRect_[u] : glm::ivec4(0);
        glProgramUniform4i(program, location(program, "clipLayerRect" + index), rect.x, rect.y,
                           rect.z, rect.w);
        if (object.volume && !isDepthTechnique(object.technique)) {
            const io::Grid& clipGrid = object.volume->grid;
            // The same matrices as the reference's (render/core ClipTransforms.h).
            const ClipObjectTransforms transforms = clipObjectTransforms(object, volumeGrid);
            const glm::mat4& clipTextureFromVoxel = transforms.clipTextureFromVoxel;
            // The texture may hold only the inside box (distance objects): its coordinates.
            const GpuObject& g = gpu_[u];
            const glm::mat4 lookupFromClipTexture =
                glm::translate(glm::mat4(1.0f), g.volumeOffset) * glm::scale(glm::mat4(1.0f), g.volumeScale);
            const glm::mat4 lookupFromVoxel = lookupFromClipTexture * clipTextureFromVoxel;
            glProgramUniformMatrix4fv(program, location(program, "clipTextureFromVoxel" + index),
                                      1, GL_FALSE, glm::value_ptr(lookupFromVoxel));
            glProgramUniformMatrix3fv(program,
                                      location(program, "clipWorldGradientFromTexture" + index), 1,
                                      GL_FALSE, glm::value_ptr(transforms.worldGradientFromTexture));
            glBindTextureUnit(bindingNumber(Binding::ClipVolumes, u), gpu_[u].volume.id());
            glBindTextureUnit(bindingNumber(Binding::ClipLinear, u), gpu_[u].volume.id());
            glBindSampler(bindingNumber(Binding::ClipLinear, u), linearSampler_.id());
            if (object.technique == ClipTechnique::VoxelBinary)
                glBindTextureUnit(bindingNumber(Binding::ClipBlocks, u), gpu_[u].blocks.id());
            // Central differences kClipGradientReach clip voxels to each side, in lookup
            // coordinates, and the factor that makes them per clip texture coordinate.
            const glm::vec3 clipDims(clipGrid.dims);
            const glm::vec3 gradientStep = kClipGradientReach / clipDims * g.volumeScale;
            glProgramUniform3fv(program, location(program, "clipGradientStep" + index), 1,
                                glm::value_ptr(gradientStep));
            glProgramUniform3fv(program, location(program, "clipGradientScale" + index), 1,
                                glm::value_ptr(clipDims));
            glProgramUniform1f(program, location(program, "clipSafeTPerValue" + index),
                               float(safeTPerValue(object, transforms.objectFromVoxel)));
            const glm::vec3 insideLow = g.insideLow * g.volumeScale + g.volumeOffset;
            const glm::vec3 insideHigh = g.insideHigh * g.volumeScale + g.volumeOffset;
            glProgramUniform3fv(program, location(program, "clipInsideLow" + index), 1,
                                glm::value_ptr(insideLow));
            glProgramUniform3fv(program, location(program, "clipInsideHigh" + index), 1,
                                glm::value_ptr(insideHigh));
        }
    }
    if (layers_) glBindTextureUnit(bindingNumber(Binding::ClipLayers), layers_.id());
    if (layerNormals_) glBindTextureUnit(bindingNumber(Binding::ClipLayerNormals), layerNormals_.id());
    glProgramUniform1f(program, location(program, "clipSurfaceShading"), clips_.surfaceShadingVoxels);
    glProgramUniform4f(program, location(program, "clipOverlay"), clips_.overlayColour.r,
                       clips_.overlayColour.g, clips_.overlayColour.b, clips_.overlayOpacity);
}

std::size_t ClipRenderer::gpuBytes() const
{
    // Nearest-layer target, depth buffer, fragment counts, and the layers.
    std::size_t bytes = std::size_t(size_.x) * size_.y * (4 * 3 + 8 + 12 * std::size_t(layersAllocated_));
    for (const ClipObject& object : clips_.objects) {
        if (object.mesh)
            bytes += object.mesh->positions.size() * 12 + object.mesh->triangles.size() * 12;
    }
    for (const GpuObject& gpu : gpu_) bytes += gpu.volumeBytes;
    return bytes;
}

} // namespace volclip::render
