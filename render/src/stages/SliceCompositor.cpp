#include "stages/SliceCompositor.h"

#include "DrawRects.h"

#include "volclip/gl/Debug.h"
#include "volclip/gl/Program.h"
#include "volclip/render/Bindings.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace volclip::render {

void SliceCompositor::addDefines(const ProgramShape& shape, std::vector<std::string>& defines) const
{
    if (shape.slices) defines.emplace_back("SLICES");
}

SliceCompositor::Planes SliceCompositor::planes(const StageFrame& frame) const
{
    // Planes orthogonal to the view direction through the volume's bounding sphere, the
    // sample distance apart (stepVoxels of the finest voxel spacing), nearest first.
    Planes p;
    p.eye = frame.camera.eyeWorld();
    p.forward = glm::normalize(frame.camera.target - p.eye);
    const double radius = boundingRadiusMm(grid_);
    const glm::dvec3 spacing = grid_.spacingMm();
    p.spacingMm = frame.settings.stepVoxels * std::min({spacing.x, spacing.y, spacing.z});
    const double centreDepth = glm::dot(grid_.centreWorld() - p.eye, p.forward);
    const double nearest = std::max(centreDepth - radius, 0.0);
    p.firstMm = nearest + 0.5 * p.spacingMm;
    p.count = std::max(int(std::ceil((centreDepth + radius - nearest) / p.spacingMm)), 1);
    // Fragments only where the box can be: the screen bounds of its corners (all of the
    // screen when the eye is inside the box or a corner behind it).
    const glm::dmat4 clipFromWorld = glm::dmat4(frame.geometry.clipFromWorld);
    bool inFront = true;
    glm::dvec2 cornersLow(1e30), cornersHigh(-1e30);
    for (int corner = 0; corner < 8; ++corner) {
        const glm::dvec3 voxel(corner & 1 ? grid_.dims.x - 0.5 : -0.5,
                               corner & 2 ? grid_.dims.y - 0.5 : -0.5,
                               corner & 4 ? grid_.dims.z - 0.5 : -0.5);
        const glm::dvec4 clip = clipFromWorld * grid_.worldFromVoxel * glm::dvec4(voxel, 1.0);
        inFront = inFront && clip.w > 1e-6;
        cornersLow = glm::min(cornersLow, glm::dvec2(clip) / clip.w);
        cornersHigh = glm::max(cornersHigh, glm::dvec2(clip) / clip.w);
    }
    if (inFront) {
        p.low = glm::clamp(cornersLow, -1.0, 1.0);
        p.high = glm::clamp(cornersHigh, -1.0, 1.0);
    }
    return p;
}

void SliceCompositor::bind(const gl::Program& program, const ProgramShape& shape,
                           const StageFrame& frame) const
{
    if (!shape.slices) return;
    const Planes p = planes(frame);
    const GLuint id = program.id();
    glProgramUniform3f(id, gl::uniformLocation(program, "eyeWorld"), float(p.eye.x), float(p.eye.y),
                       float(p.eye.z));
    glProgramUniform3f(id, gl::uniformLocation(program, "forwardWorld"), float(p.forward.x),
                       float(p.forward.y), float(p.forward.z));
    glProgramUniform1f(id, gl::uniformLocation(program, "firstSliceMm"), float(p.firstMm));
    glProgramUniform1f(id, gl::uniformLocation(program, "sliceSpacingMm"), float(p.spacingMm));
    glProgramUniform4f(id, gl::uniformLocation(program, "proxyRect"), float(p.low.x),
                       float(p.low.y), float(p.high.x), float(p.high.y));
}

void SliceCompositor::ensureTarget(glm::ivec2 size)
{
    if (size != size_) {
        sum_ = gl::createTexture(GL_TEXTURE_2D);
        glTextureStorage2D(sum_.id(), 1, GL_RGBA16F, size.x, size.y);
        framebuffer_ = gl::createFramebuffer();
        glNamedFramebufferTexture(framebuffer_.id(), GL_COLOR_ATTACHMENT0, sum_.id(), 0);
        const std::string name =
            "slice framebuffer " + std::to_string(size.x) + "x" + std::to_string(size.y);
        gl::throwOnGlError(("allocating the " + name).c_str());
        gl::throwIfIncomplete(framebuffer_.id(), name.c_str());
        size_ = size;
    }
    if (!compose_)
        compose_ = gl::buildProgram(
            {{GL_VERTEX_SHADER, "fullscreen.vert"}, {GL_FRAGMENT_SHADER, "slices_compose.frag"}},
            {});
}

void SliceCompositor::draw(const std::vector<Pass>& passes, glm::ivec4 footprint,
                           const StageFrame& frame, glm::ivec4 viewport, GLuint volumeTexture)
{
    GLint target = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);
    const glm::ivec2 size(viewport.z, viewport.w);
    ensureTarget(size);
    const int count = planes(frame).count;

    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer_.id());
    glViewport(0, 0, size.x, size.y);
    const float transparent[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearBufferfv(GL_COLOR, 0, transparent);
    // Front to back: each slice goes under what is in front of it (premultiplied colours).
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_ONE_MINUS_DST_ALPHA, GL_ONE, GL_ONE_MINUS_DST_ALPHA, GL_ONE);
    // Every pixel takes one program for all the slices of a pass, so the order of a pass's two
    // draws does not matter; a later pass goes under an earlier one.
    const glm::ivec4 origin(0, 0, size.x, size.y);
    for (const Pass& pass : passes) {
        drawInRects(*pass.program, {footprint}, origin, 6, count);
        if (pass.unclipped)
            drawInRects(*pass.unclipped, complementRects(origin, footprint), origin, 6, count);
    }
    glDisable(GL_BLEND);

    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, GLuint(target));
    glViewport(viewport.x, viewport.y, viewport.z, viewport.w);
    const GLuint compose = compose_.id();
    glProgramUniform3f(compose, gl::uniformLocation(compose_, "background"),
                       frame.settings.background.r, frame.settings.background.g,
                       frame.settings.background.b);
    glProgramUniform2i(compose, gl::uniformLocation(compose_, "viewportOrigin"), viewport.x,
                       viewport.y);
    glBindTextureUnit(bindingNumber(Binding::Slices), sum_.id());
    glUseProgram(compose);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    // The volume goes back on its unit (the compose program's may be the same) for whoever
    // draws next.
    glBindTextureUnit(bindingNumber(Binding::Volume), volumeTexture);
}

std::size_t SliceCompositor::gpuBytes() const
{
    return std::size_t(size_.x) * size_.y * 8;
}

} // namespace volclip::render
