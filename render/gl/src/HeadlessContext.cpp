#include "volclip/gl/Context.h"

#include "volclip/gl/Debug.h"
#include "volclip/core/Error.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <map>
#include <mutex>
#include <vector>

namespace volclip::gl {

std::string Context::description()
{
    makeCurrent();
    const auto text = [](GLenum name) {
        const auto* value = reinterpret_cast<const char*>(glGetString(name));
        return std::string(value ? value : "?");
    };
    return text(GL_RENDERER) + ", OpenGL " + text(GL_VERSION);
}

std::string Context::renderer()
{
    makeCurrent();
    const auto* value = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return value ? value : "?";
}

namespace {

/// The contexts alive on each display: eglTerminate is not counted (EGL 1.5, 3.2), and would
/// end the contexts of the same display on other threads (a movie's, beside the viewer's or a
/// test's), so the last context of a display terminates it.
std::recursive_mutex gDisplaysMutex;
std::map<EGLDisplay, int> gContextsOfDisplay;

/// Terminate `display` after a failed attempt, unless contexts of it are alive.
void terminateUnlessUsed(EGLDisplay display)
{
    std::lock_guard<std::recursive_mutex> lock(gDisplaysMutex);
    if (!gContextsOfDisplay.count(display)) eglTerminate(display);
}

class EglContext final : public Context {
public:
    EglContext(EGLDisplay display, EGLContext context) : display_(display), context_(context)
    {
        std::lock_guard<std::recursive_mutex> lock(gDisplaysMutex);
        ++gContextsOfDisplay[display_];
    }
    ~EglContext() override
    {
        // Another context current on this thread stays current.
        if (eglGetCurrentContext() == context_)
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, context_);
        std::lock_guard<std::recursive_mutex> lock(gDisplaysMutex);
        if (--gContextsOfDisplay[display_] == 0) {
            gContextsOfDisplay.erase(display_);
            eglTerminate(display_);
        }
    }
    EglContext(const EglContext&) = delete;
    EglContext& operator=(const EglContext&) = delete;

    void makeCurrent() override
    {
        if (eglGetCurrentContext() != context_)
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
    }

    void releaseCurrent() override
    {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    }

private:
    EGLDisplay display_;
    EGLContext context_;
};

/// A 4.5 core context on an initialized display, made current without a surface, or nothing.
std::unique_ptr<Context> contextOn(EGLDisplay display, std::string& why)
{
    if (display == EGL_NO_DISPLAY) return nullptr;
    // From eglInitialize until the context is counted: the last context of the display ending
    // on another thread meanwhile must not terminate it under this one.
    std::lock_guard<std::recursive_mutex> lock(gDisplaysMutex);
    EGLint major = 0;
    EGLint minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
        why = "eglInitialize failed";
        return nullptr;
    }
    const char* extensions = eglQueryString(display, EGL_EXTENSIONS);
    if (!extensions || !epoxy_has_egl_extension(display, "EGL_KHR_surfaceless_context")) {
        why = "EGL display without EGL_KHR_surfaceless_context";
        terminateUnlessUsed(display);
        return nullptr;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        why = "EGL display without desktop OpenGL";
        terminateUnlessUsed(display);
        return nullptr;
    }
    // EGL_SURFACE_TYPE defaults to EGL_WINDOW_BIT, which no headless display has; we draw into
    // framebuffer objects only, so any surface type will do.
    EGLConfig config = nullptr;
    EGLint count = 0;
    for (EGLint surfaceType : {EGLint(EGL_PBUFFER_BIT), EGLint(EGL_DONT_CARE)}) {
        const EGLint configAttributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE,
                                           surfaceType, EGL_NONE};
        if (eglChooseConfig(display, configAttributes, &config, 1, &count) && count > 0) break;
    }
    if (count < 1) {
        why = "no EGL config for desktop OpenGL";
        terminateUnlessUsed(display);
        return nullptr;
    }
    // A debug context when asked for (EGL 1.5's attribute, or EGL_KHR_create_context's flag on
    // older displays); where the driver refuses one, an ordinary context, whose debug output
    // (core in 4.5) still reports errors.
    const bool debug = debugContextsWanted();
    const bool egl15 = major > 1 || (major == 1 && minor >= 5);
    const EGLint debugAttribute = egl15 ? EGL_CONTEXT_OPENGL_DEBUG : EGL_CONTEXT_FLAGS_KHR;
    const EGLint debugValue = egl15 ? EGL_TRUE : EGL_CONTEXT_OPENGL_DEBUG_BIT_KHR;
    const EGLint contextAttributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                        4,
                                        EGL_CONTEXT_MINOR_VERSION,
                                        5,
                                        EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                        EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                        debug ? debugAttribute : EGL_NONE,
                                        debugValue,
                                        EGL_NONE};
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttributes);
    if (context == EGL_NO_CONTEXT && debug) {
        const EGLint plainAttributes[] = {EGL_CONTEXT_MAJOR_VERSION,
                                          4,
                                          EGL_CONTEXT_MINOR_VERSION,
                                          5,
                                          EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                          EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                          EGL_NONE};
        context = eglCreateContext(display, config, EGL_NO_CONTEXT, plainAttributes);
    }
    if (context == EGL_NO_CONTEXT) {
        why = "the EGL driver offers no OpenGL 4.5 core context";
        terminateUnlessUsed(display);
        return nullptr;
    }
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
        why = "eglMakeCurrent without a surface failed";
        eglDestroyContext(display, context);
        terminateUnlessUsed(display);
        return nullptr;
    }
    auto made = std::make_unique<EglContext>(display, context);
    if (debug) installDebugCallback();
    return made;
}

} // namespace

std::unique_ptr<Context> createHeadlessContext()
{
    std::string why = "no EGL display";
    // A GPU device first (NVIDIA's EGL exposes its GPUs here); Mesa lists its software device
    // too, which is as good as surfaceless.
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_platform_device") &&
        epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration")) {
        EGLint count = 0;
        eglQueryDevicesEXT(0, nullptr, &count);
        std::vector<EGLDeviceEXT> devices(std::size_t(std::max(count, 0)));
        if (count > 0 && eglQueryDevicesEXT(count, devices.data(), &count)) {
            for (EGLDeviceEXT device : devices) {
                const EGLDisplay display =
                    eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
                if (auto context = contextOn(display, why)) return context;
            }
        }
    }
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
        const EGLDisplay display =
            eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (auto context = contextOn(display, why)) return context;
    }
    throw Error("cannot create a headless OpenGL 4.5 context (" + why +
                "); install Mesa's EGL and drivers (apt-get install libegl1 libegl-mesa0 "
                "libgl1-mesa-dri) or a GPU driver with EGL");
}

} // namespace volclip::gl
