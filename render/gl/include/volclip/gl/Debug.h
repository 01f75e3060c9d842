#pragma once

#include "volclip/core/Error.h"

#include <epoxy/gl.h>

#include <string>
#include <vector>

namespace volclip::gl {

/// One message of a context's debug output (KHR_debug) that counts as an error: of type
/// GL_DEBUG_TYPE_ERROR, or of severity GL_DEBUG_SEVERITY_HIGH. As the driver gave it.
struct DebugError {
    GLenum source = 0;   ///< GL_DEBUG_SOURCE_*
    GLenum type = 0;     ///< GL_DEBUG_TYPE_*
    GLuint id = 0;       ///< the driver's own number for the message
    GLenum severity = 0; ///< GL_DEBUG_SEVERITY_*
    std::string message;

    /// One line: type, severity, id and the driver's message.
    std::string describe() const;
};

/// Whether contexts made from now on are debug contexts (EGL_CONTEXT_OPENGL_DEBUG,
/// GLFW_OPENGL_DEBUG_CONTEXT) whose errors are recorded: in builds of volclip_gl without
/// NDEBUG, when the environment has VOLCLIP_GL_DEBUG=1, or after requestDebugContexts().
bool debugContextsWanted();

/// Make every context made from now on a debug context, whatever the build and environment.
/// The GL tests call it before they make any context (tests/support/GlDebugCheck.cpp).
void requestDebugContexts();

/// Turn on the current context's debug output, synchronous (the message comes on the thread
/// of the GL call that caused it, before the call returns), into the record that
/// takeDebugErrors() empties; messages that are not errors are turned off. The contexts call it
/// when debugContextsWanted(). In debug builds and with VOLCLIP_GL_DEBUG=1 each recorded error
/// is also printed on stderr as "volclip: GL debug: ...". Requires a current context.
void installDebugCallback();

/// The errors the debug output recorded since the last call (all contexts, all threads; oldest
/// first, at most 1000 of them and a last entry saying how many more were dropped), and
/// empty the record. The callback only records: throwing through the driver's C frames is
/// not safe.
std::vector<DebugError> takeDebugErrors();

/// GL_OUT_OF_MEMORY after an allocation or upload: the GPU (or the driver's share of host memory)
/// cannot hold what was asked. An InternalError, since volclip's own sizes are bounded; a caller
/// that can ask for less (the volume texture, downsampled) catches this one.
class GpuOutOfMemory : public InternalError {
public:
    using InternalError::InternalError;
};

/// Throw volclip::InternalError (GpuOutOfMemory for GL_OUT_OF_MEMORY) naming `what` and the
/// error when glGetError reports one (after
/// uploads and allocations, where GL_OUT_OF_MEMORY shows up, and in tests); the errors the
/// debug output recorded are taken into the message. Drains glGetError. Requires a current
/// context.
void throwOnGlError(const char* what);

/// Throw volclip::InternalError naming `what` and the status when the framebuffer object
/// `framebuffer` is not complete (glCheckNamedFramebufferStatus): its attachments are volclip's
/// own, so an incomplete one is a bug or a format the driver does not render to. Requires a
/// current context.
void throwIfIncomplete(GLuint framebuffer, const char* what);

} // namespace volclip::gl
