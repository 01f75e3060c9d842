#pragma once

#include <glm/glm.hpp>

#include <memory>
#include <string>

struct GLFWwindow;

namespace volclip::gl {

/// An OpenGL 4.5 core context. Every GL object must be destroyed before its context.
class Context {
public:
    virtual ~Context() = default;
    virtual void makeCurrent() = 0;
    /// Leave this thread with no current context (another API, such as VTK's GLX, may then
    /// make its own current).
    virtual void releaseCurrent() = 0;
    /// GL_RENDERER and GL_VERSION of this context (makes it current).
    std::string description();
    std::string renderer();
};

/// A context without any window or display: EGL on a GPU device (EGL_EXT_platform_device) when
/// one is present, else Mesa's surfaceless platform (llvmpipe). Made current on return. Throws
/// volclip::Error with what to install when none can be made. A debug context recording its
/// errors when gl::debugContextsWanted() (volclip/gl/Debug.h).
std::unique_ptr<Context> createHeadlessContext();

/// A GLFW window with its own context (needs a display; under X use Xvfb when headless). Made
/// current on return. Throws volclip::Error when no window can be opened. A debug context
/// recording its errors when gl::debugContextsWanted() (volclip/gl/Debug.h).
class WindowContext final : public Context {
public:
    WindowContext(glm::ivec2 size, const std::string& title, bool visible = true);
    ~WindowContext() override;
    WindowContext(const WindowContext&) = delete;
    WindowContext& operator=(const WindowContext&) = delete;

    void makeCurrent() override;
    void releaseCurrent() override;
    GLFWwindow* window() const { return window_; }
    glm::ivec2 framebufferSize() const;
    bool shouldClose() const;
    void swapBuffers();

private:
    GLFWwindow* window_ = nullptr;
};

} // namespace volclip::gl
