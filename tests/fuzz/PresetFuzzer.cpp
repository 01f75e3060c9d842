// Preset JSON: scene::applyPreset over the default scene spec. A preset it accepts must also
// save (the viewer's "save preset" writes scene::presetText) and load again to the same
// scene: a saved preset that fails to load, or loads to another scene, is a bug as much as a
// crash is, so the harness aborts on it.

#include "FuzzInput.h"

#include "volclip/scene/Preset.h"

#include "volclip/core/Error.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

[[noreturn]] void roundTripFailed(const std::string& problem, const std::string& saved)
{
    std::fprintf(stderr, "fuzz: an accepted preset does not survive save and load: %s\n%s\n",
                 problem.c_str(), saved.c_str());
    std::abort();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
    using namespace volclip;
    const auto path = fuzz::writeScratchFile("input.json", {data, size});
    scene::SceneSpec options;
    try {
        scene::applyPreset(path, options);
    } catch (const Error& error) {
        // Bad input is normal: only crashes, sanitizer reports, hangs and runaway memory count.
        fuzz::refused(error);
        return 0;
    }

    // Saved beside the input: the saved preset's name and relative paths come from its file.
    const auto savedPath = fuzz::scratchFolder() / "saved.json";
    std::string saved;
    try {
        saved = scene::presetText(options, savedPath);
    } catch (const Error& error) {
        roundTripFailed(std::string("saving: ") + error.what(), "");
    }
    fuzz::writeScratchFile(savedPath.filename().string(),
                           {reinterpret_cast<const std::uint8_t*>(saved.data()), saved.size()});
    scene::SceneSpec reloaded;
    try {
        scene::applyPreset(savedPath, reloaded);
    } catch (const Error& error) {
        roundTripFailed(std::string("loading the saved preset: ") + error.what(), saved);
    }
    try {
        const std::string again = scene::presetText(reloaded, savedPath);
        if (again != saved) roundTripFailed("saved again, it reads\n" + again, saved);
    } catch (const Error& error) {
        roundTripFailed(std::string("saving the reloaded preset: ") + error.what(), saved);
    }
    return 0;
}
