// The module's one headless OpenGL context, made on first use and shared by every scene; a
// mutex lets one thread at a time make it current and render.

#include "Bindings.h"

#include "volclip/gl/Context.h"

namespace volclip::python {

namespace {

std::mutex& glMutex()
{
    static std::mutex mutex;
    return mutex;
}

/// Made under the mutex, never destroyed: scenes alive at interpreter exit still hold GL
/// objects, and EGL's own teardown at exit must not race a context destructor.
gl::Context* theContext = nullptr;

} // namespace

GlLock::GlLock() : lock_(glMutex())
{
    if (!theContext) {
        theContext = gl::createHeadlessContext().release();
    } else {
        theContext->makeCurrent();
    }
    context_ = theContext;
}

GlLock::~GlLock()
{
    if (context_) context_->releaseCurrent();
}

} // namespace volclip::python
