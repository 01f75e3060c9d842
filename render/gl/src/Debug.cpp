#include "volclip/gl/Debug.h"

#include "volclip/core/Error.h"

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace volclip::gl {

namespace {

constexpr std::size_t kMaxRecorded = 1000;

std::atomic<bool> requested{false};

/// Asked for by the build or the environment (not by a test): each error is printed as well.
bool echoWanted()
{
#ifndef NDEBUG
    return true;
#else
    const char* value = std::getenv("VOLCLIP_GL_DEBUG");
    return value && std::strcmp(value, "1") == 0;
#endif
}

struct Record {
    std::mutex mutex;
    std::vector<DebugError> errors;
    std::size_t dropped = 0;
};

/// Never destroyed: a context torn down during static destruction may still report.
Record& record()
{
    static Record* const instance = new Record;
    return *instance;
}

const char* typeName(GLenum type)
{
    switch (type) {
    case GL_DEBUG_TYPE_ERROR: return "error";
    case GL_DEBUG_TYPE_DEPRECATED_BEHAVIOR: return "deprecated behaviour";
    case GL_DEBUG_TYPE_UNDEFINED_BEHAVIOR: return "undefined behaviour";
    case GL_DEBUG_TYPE_PORTABILITY: return "portability";
    case GL_DEBUG_TYPE_PERFORMANCE: return "performance";
    case GL_DEBUG_TYPE_MARKER: return "marker";
    default: return "other";
    }
}

const char* severityName(GLenum severity)
{
    switch (severity) {
    case GL_DEBUG_SEVERITY_HIGH: return "high";
    case GL_DEBUG_SEVERITY_MEDIUM: return "medium";
    case GL_DEBUG_SEVERITY_LOW: return "low";
    default: return "notification";
    }
}

const char* errorName(GLenum error)
{
    switch (error) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_STACK_OVERFLOW: return "GL_STACK_OVERFLOW";
    case GL_STACK_UNDERFLOW: return "GL_STACK_UNDERFLOW";
    default: return "unknown";
    }
}

const char* framebufferStatusName(GLenum status)
{
    switch (status) {
    case 0: return "an error while checking it";
    case GL_FRAMEBUFFER_UNDEFINED: return "GL_FRAMEBUFFER_UNDEFINED";
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT:
        return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER";
    case GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER";
    case GL_FRAMEBUFFER_UNSUPPORTED: return "GL_FRAMEBUFFER_UNSUPPORTED";
    case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE: return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
    case GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS: return "GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS";
    default: return "an unknown status";
    }
}

/// Records; never throws (it runs inside the driver's C frames).
void GLAPIENTRY onDebugMessage(GLenum source, GLenum type, GLuint id, GLenum severity,
                               GLsizei /*length*/, const GLchar* message, const void* userParam)
{
    if (type != GL_DEBUG_TYPE_ERROR && severity != GL_DEBUG_SEVERITY_HIGH) return;
    try {
        DebugError error{source, type, id, severity, message ? message : ""};
        if (userParam) std::fprintf(stderr, "volclip: GL debug: %s\n", error.describe().c_str());
        Record& r = record();
        const std::lock_guard<std::mutex> lock(r.mutex);
        if (r.errors.size() < kMaxRecorded)
            r.errors.push_back(std::move(error));
        else
            ++r.dropped;
    } catch (...) { // out of memory: the message is lost, glGetError still has the error
    }
}

} // namespace

std::string DebugError::describe() const
{
    return std::string("GL debug ") + typeName(type) + " (" + severityName(severity) + ", id " +
           std::to_string(id) + "): " + message;
}

bool debugContextsWanted()
{
    return requested.load() || echoWanted();
}

void requestDebugContexts()
{
    requested.store(true);
}

void installDebugCallback()
{
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    // Errors of every severity, and whatever else is of high severity; nothing more.
    glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, nullptr, GL_FALSE);
    glDebugMessageControl(GL_DONT_CARE, GL_DEBUG_TYPE_ERROR, GL_DONT_CARE, 0, nullptr, GL_TRUE);
    glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DEBUG_SEVERITY_HIGH, 0, nullptr, GL_TRUE);
    // Any non-null user parameter asks the callback to print as well.
    static const bool echo = true;
    glDebugMessageCallback(onDebugMessage, echoWanted() ? &echo : nullptr);
}

std::vector<DebugError> takeDebugErrors()
{
    Record& r = record();
    const std::lock_guard<std::mutex> lock(r.mutex);
    std::vector<DebugError> errors = std::move(r.errors);
    r.errors.clear();
    if (r.dropped > 0) {
        errors.push_back({0, GL_DEBUG_TYPE_ERROR, 0, GL_DEBUG_SEVERITY_HIGH,
                          std::to_string(r.dropped) + " more errors were not recorded"});
        r.dropped = 0;
    }
    return errors;
}

void throwOnGlError(const char* what)
{
    const GLenum error = glGetError();
    if (error == GL_NO_ERROR) return;
    // Drain the rest so the next check reports its own error.
    while (glGetError() != GL_NO_ERROR) {
    }
    std::string detail;
    for (const DebugError& recorded : takeDebugErrors()) {
        if (!detail.empty()) detail += '\n';
        detail += recorded.describe();
    }
    std::string text = std::string(what) + ": OpenGL error " + errorName(error);
    if (error == GL_OUT_OF_MEMORY) {
        text += ", the GPU has too little memory for it";
        throw GpuOutOfMemory(text, detail);
    }
    throw InternalError(text, detail);
}

void throwIfIncomplete(GLuint framebuffer, const char* what)
{
    const GLenum status = glCheckNamedFramebufferStatus(framebuffer, GL_FRAMEBUFFER);
    if (status == GL_FRAMEBUFFER_COMPLETE) return;
    throw InternalError(std::string(what) + " is incomplete (" + framebufferStatusName(status) +
                        ")");
}

} // namespace volclip::gl
