// Built only with the sanitizers (VOLCLIP_SANITIZE): a GL program that renders as every GL test
// does, in the same environment (Mesa's driver kept loaded), and leaks memory of its own. The
// test passes only when LeakSanitizer reports that leak with this file in its stack: leak
// checking is on for volclip's code in the sanitizer run, and keeping the driver loaded hides
// nothing of ours.

#include "volclip/gl/Context.h"
#include "volclip/io/Phantom.h"
#include "volclip/render/RayCaster.h"

#include <cstdio>

namespace {

/// Allocates and forgets: no pointer to the block survives the call.
__attribute__((noinline)) void leakSixtyFourBytes()
{
    char* block = new char[64];
    block[0] = 1;
    asm volatile("" : : "r"(block) : "memory"); // the allocation must happen
}

/// Overwrites the stack where the call above left its pointer.
__attribute__((noinline)) void clobberStack()
{
    volatile char scratch[512];
    for (char& c : const_cast<char(&)[512]>(scratch)) c = 0;
}

} // namespace

int main()
{
    using namespace volclip;
    const auto context = gl::createHeadlessContext();
    const io::Volume volume = io::makePhantom(32).volume;
    render::RayCaster rayCaster(volume);
    rayCaster.setTransferFunction(
        render::transferFunctionPreset("mr-default", {volume.minValue, volume.maxValue}));
    render::RenderSettings settings;
    settings.size = {32, 32};
    const io::Image image = rayCaster.render(render::OrbitCamera::framing(volume.grid), settings);
    for (int i = 0; i < 4; ++i) leakSixtyFourBytes();
    clobberStack();
    std::printf("rendered %dx%d, leaked 4 x 64 bytes\n", image.width, image.height);
    return 0;
}
