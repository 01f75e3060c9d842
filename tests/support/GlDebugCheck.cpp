// Linked into every GL test executable (volclip_add_test in tests/CMakeLists.txt, for names
// ending in GLTest): every context the tests make is a debug context whose errors are recorded
// (volclip/gl/Debug.h), and a test after which the record holds an error fails, with the
// driver's messages. A test that provokes an error on purpose takes it with
// gl::takeDebugErrors() itself.

#include "volclip/gl/Debug.h"

#include <gtest/gtest.h>

namespace {

/// Fails the test that just ended when the GL's debug output recorded errors during it (or
/// before it, in a suite's set-up), and empties the record for the next test.
class GlDebugCheck : public ::testing::EmptyTestEventListener {
    void OnTestEnd(const ::testing::TestInfo&) override
    {
        // OnTestEnd events run in reverse order of the listeners, so this one, appended after
        // the result printer, runs before it: the failure is printed and counted for the test.
        for (const volclip::gl::DebugError& error : volclip::gl::takeDebugErrors())
            ADD_FAILURE() << "the OpenGL debug output reported: " << error.describe();
    }
};

// Before main(): the request must precede every context, and gtest_main offers no hook.
[[maybe_unused]] const bool installed = [] {
    volclip::gl::requestDebugContexts();
    ::testing::UnitTest::GetInstance()->listeners().Append(new GlDebugCheck);
    return true;
}();

} // namespace
