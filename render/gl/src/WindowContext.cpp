#include "volclip/gl/Context.h"

#include "volclip/gl/Debug.h"
#include "volclip/core/Error.h"

#include <GLFW/glfw3.h>

namespace volclip::gl {

WindowContext::WindowContext(glm::ivec2 size, const std::string& title, bool visible)
{
    if (!glfwInit()) {
        const char* description = nullptr;
        glfwGetError(&description);
        throw Error(std::string("cannot open a window: ") +
                    (description ? description : "GLFW failed to initialize") +
                    " (no display? use `volclip render`, or run under xvfb-run)");
    }
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, visible ? GLFW_TRUE : GLFW_FALSE);
    const bool debug = debugContextsWanted();
    glfwWindowHint(GLFW_OPENGL_DEBUG_CONTEXT, debug ? GLFW_TRUE : GLFW_FALSE);
    window_ = glfwCreateWindow(size.x, size.y, title.c_str(), nullptr, nullptr);
    if (!window_) {
        const char* description = nullptr;
        glfwGetError(&description);
        glfwTerminate();
        throw Error(std::string("cannot open an OpenGL 4.5 window: ") +
                    (description ? description : "unknown GLFW error"));
    }
    glfwMakeContextCurrent(window_);
    glfwSwapInterval(1);
    if (debug) installDebugCallback();
}

WindowContext::~WindowContext()
{
    glfwDestroyWindow(window_);
    glfwTerminate();
}

void WindowContext::makeCurrent()
{
    if (glfwGetCurrentContext() != window_) glfwMakeContextCurrent(window_);
}

void WindowContext::releaseCurrent()
{
    glfwMakeContextCurrent(nullptr);
}

glm::ivec2 WindowContext::framebufferSize() const
{
    glm::ivec2 size{0};
    glfwGetFramebufferSize(window_, &size.x, &size.y);
    return size;
}

bool WindowContext::shouldClose() const
{
    return glfwWindowShouldClose(window_) != 0;
}

void WindowContext::swapBuffers()
{
    glfwSwapBuffers(window_);
}

} // namespace volclip::gl
