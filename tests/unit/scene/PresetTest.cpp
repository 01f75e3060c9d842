#include "volclip/scene/Preset.h"

#include "TestData.h"

#include "volclip/core/Error.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

using namespace volclip;

namespace {

/// The message of the Error that applying `json` as a preset throws; fails the test when it
/// throws nothing or anything else (the CLI turns only Error into a message and exit code 2).
std::string presetError(const std::string& json)
{
    const auto path = test::scratchDir("PresetTest") / "bad.json";
    std::ofstream(path) << json;
    scene::SceneSpec options;
    try {
        scene::applyPreset(path, options);
    } catch (const Error& error) {
        return error.what();
    } catch (const std::exception& other) {
        ADD_FAILURE() << "not a volclip::Error: " << other.what() << "\n" << json;
        return {};
    }
    ADD_FAILURE() << "accepted: " << json;
    return {};
}

// A required key left out of a control point or a clip plane is an Error naming the key, not
// nlohmann's out_of_range past the command line's handler (std::terminate); a preset fuzzer case.
TEST(PresetTest, MissingRequiredKeysAreErrorsNamingTheKey)
{
    EXPECT_NE(presetError(R"({"volclip_preset": 1,
                              "transfer_function": {"points": [{"opacity": 0.5}]}})")
                  .find("transfer_function.points[0].value: missing"),
              std::string::npos);
    EXPECT_NE(presetError(R"({"volclip_preset": 1,
                              "transfer_function": {"points": [{"value": 3}]}})")
                  .find("transfer_function.points[0].opacity: missing"),
              std::string::npos);
    EXPECT_NE(presetError(R"({"volclip_preset": 1,
                              "clip": {"planes": [{"normal": [1, 0, 0]}]}})")
                  .find("clip.planes[0].point: missing"),
              std::string::npos);
    EXPECT_NE(presetError(R"({"volclip_preset": 1,
                              "clip": {"planes": [{"point": [1, 0, 0]}]}})")
                  .find("clip.planes[0].normal: missing"),
              std::string::npos);
}

} // namespace
