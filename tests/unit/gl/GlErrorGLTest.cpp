// Internal and GL failures (volclip::InternalError, the CLI's exit code 3) and the debug output
// that makes a GL error fail the GL tests (GlDebugCheck.cpp, linked into this executable too).

#include "volclip/gl/Context.h"
#include "volclip/gl/Debug.h"
#include "volclip/gl/Program.h"
#include "volclip/gl/Texture3D.h"
#include "volclip/core/Error.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <sys/wait.h>
#include <type_traits>
#include <vector>

using namespace volclip;

namespace {

static_assert(!std::is_base_of_v<Error, InternalError>,
              "a handler of bad input (volclip::Error) must not catch internal failures");

/// No GL texture target has this value: binding to it is GL_INVALID_ENUM.
constexpr GLenum kNotATarget = 0x1234;

class GlErrorGLTest : public ::testing::Test {
protected:
    void SetUp() override { context_ = gl::createHeadlessContext(); }
    void TearDown() override { context_.reset(); }

    /// The message of the volclip::InternalError that `build` throws; a test failure when it
    /// throws nothing, or a volclip::Error (bad input) instead.
    template <class Build>
    static std::string internalErrorOf(Build&& build)
    {
        try {
            build();
        } catch (const InternalError& e) {
            return e.what();
        } catch (const Error& e) {
            ADD_FAILURE() << "bad input (volclip::Error) instead of an internal error: "
                          << e.what();
            return {};
        }
        ADD_FAILURE() << "no exception";
        return {};
    }

    /// Shader files for buildProgram: these, and nothing else.
    static render::ShaderFileProvider files(std::map<std::string, std::string> texts)
    {
        return [texts](const std::string& name) -> std::optional<std::string> {
            const auto found = texts.find(name);
            if (found == texts.end()) return std::nullopt;
            return found->second;
        };
    }

    /// Whether `text` contains `part`.
    static bool has(const std::string& text, const std::string& part)
    {
        return text.find(part) != std::string::npos;
    }

    std::unique_ptr<gl::Context> context_;
};

} // namespace

TEST_F(GlErrorGLTest, TheGlTestsGetADebugContextWithDebugOutputOn)
{
    ASSERT_TRUE(gl::debugContextsWanted()); // requested by GlDebugCheck.cpp before main()
    GLint flags = 0;
    glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
    EXPECT_NE(flags & GL_CONTEXT_FLAG_DEBUG_BIT, 0);
    EXPECT_TRUE(glIsEnabled(GL_DEBUG_OUTPUT));
    EXPECT_TRUE(glIsEnabled(GL_DEBUG_OUTPUT_SYNCHRONOUS));
}

TEST_F(GlErrorGLTest, AShaderThatDoesNotCompileIsAnInternalErrorWithTheDriversLog)
{
    const std::string message = internalErrorOf([&] {
        gl::buildProgram({{GL_FRAGMENT_SHADER, "broken.frag"}}, {},
                         files({{"broken.frag", "#version 450 core\n"
                                                "out vec4 colour;\n"
                                                "void main() { colour = vec4(notDeclared); }\n"}}));
    });
    std::cout << "[ message  ] " << message << '\n';
    EXPECT_TRUE(has(message, "shader broken.frag does not compile")) << message;
    EXPECT_TRUE(has(message, "a bug in volclip or a limit of the GPU driver, not bad input"))
        << message;
    // The driver's log, its line references rewritten to the source file's (line 3).
    EXPECT_TRUE(has(message, "notDeclared")) << message;
    EXPECT_TRUE(has(message, "broken.frag:3")) << message;
    // The first line says what failed and whose fault it is; the log follows on its own lines.
    const std::string firstLine = message.substr(0, message.find('\n'));
    EXPECT_TRUE(has(firstLine, "does not compile") && has(firstLine, "not bad input")) << message;
    gl::takeDebugErrors(); // drivers may report the compile error through the debug output too
}

TEST_F(GlErrorGLTest, AProgramThatDoesNotLinkIsAnInternalErrorWithTheDriversLog)
{
    // The fragment shader reads an input no vertex shader output matches: a link error.
    const std::string message = internalErrorOf([&] {
        gl::buildProgram(
            {{GL_VERTEX_SHADER, "plain.vert"}, {GL_FRAGMENT_SHADER, "needs.frag"}}, {},
            files({{"plain.vert", "#version 450 core\n"
                                  "void main() { gl_Position = vec4(0.0); }\n"},
                   {"needs.frag", "#version 450 core\n"
                                  "in vec3 neverWritten;\n"
                                  "out vec4 colour;\n"
                                  "void main() { colour = vec4(neverWritten, 1.0); }\n"}}));
    });
    std::cout << "[ message  ] " << message << '\n';
    EXPECT_TRUE(has(message, "shader program plain.vert + needs.frag does not link")) << message;
    EXPECT_TRUE(has(message, "not bad input")) << message;
    EXPECT_TRUE(has(message, "neverWritten")) << message; // the link log
    gl::takeDebugErrors();
}

TEST_F(GlErrorGLTest, AMissingBuiltInShaderFileIsAnInternalError)
{
    const std::string message = internalErrorOf([&] {
        gl::buildProgram({{GL_FRAGMENT_SHADER, "no-such.frag"}}, {}, files({}));
    });
    EXPECT_TRUE(has(message, "no-such.frag")) << message;
    EXPECT_TRUE(has(message, "not bad input")) << message;
}

TEST_F(GlErrorGLTest, AnIncompleteFramebufferIsAnInternalErrorNamingItsStatus)
{
    const gl::Framebuffer noAttachments = gl::createFramebuffer();
    const std::string message =
        internalErrorOf([&] { gl::throwIfIncomplete(noAttachments.id(), "test framebuffer 4x4"); });
    EXPECT_TRUE(has(message, "test framebuffer 4x4 is incomplete")) << message;
    EXPECT_TRUE(has(message, "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT")) << message;
    EXPECT_TRUE(has(message, "not bad input")) << message;

    const gl::Texture colour = gl::createTexture(GL_TEXTURE_2D);
    glTextureStorage2D(colour.id(), 1, GL_RGBA8, 4, 4);
    const gl::Framebuffer complete = gl::createFramebuffer();
    glNamedFramebufferTexture(complete.id(), GL_COLOR_ATTACHMENT0, colour.id(), 0);
    EXPECT_NO_THROW(gl::throwIfIncomplete(complete.id(), "test framebuffer 4x4"));
}

TEST_F(GlErrorGLTest, TheDebugCallbackRecordsAGlError)
{
    ASSERT_TRUE(gl::takeDebugErrors().empty()); // the context starts clean
    glBindTexture(kNotATarget, 0);
    const std::vector<gl::DebugError> errors = gl::takeDebugErrors();
    ASSERT_EQ(errors.size(), 1u); // synchronous: recorded before glBindTexture returned
    EXPECT_EQ(errors[0].type, GLenum(GL_DEBUG_TYPE_ERROR));
    EXPECT_FALSE(errors[0].message.empty());
    std::cout << "[ recorded ] " << errors[0].describe() << '\n';
    EXPECT_TRUE(gl::takeDebugErrors().empty()); // taken: the record is empty again
    // glGetError still has it; throwOnGlError drains it.
    EXPECT_EQ(glGetError(), GLenum(GL_INVALID_ENUM));
    EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
}

TEST_F(GlErrorGLTest, AGlErrorIsAnInternalErrorWithTheDebugOutputsMessage)
{
    glBindTexture(kNotATarget, 0);
    const std::string message = internalErrorOf([] { gl::throwOnGlError("binding a texture"); });
    EXPECT_TRUE(has(message, "binding a texture: OpenGL error GL_INVALID_ENUM")) << message;
    EXPECT_TRUE(has(message, "not bad input")) << message;
    EXPECT_TRUE(has(message, "\nGL debug error")) << message; // the driver's words, own line
    EXPECT_TRUE(gl::takeDebugErrors().empty());               // taken into the message
    EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
    EXPECT_NO_THROW(gl::throwOnGlError("nothing"));
}

TEST_F(GlErrorGLTest, ATextureTooLargeForTheGpuIsAnInternalErrorOutOfMemory)
{
    // 2048^3 RGBA32F: 128 GiB, more than any GPU holds; within the largest 3D texture side of
    // every 4.5 driver (at least 2048), so the GL refuses it for its memory. Mesa's drivers say
    // GL_OUT_OF_MEMORY without trying to allocate it.
    GLint maxSide = 0;
    glGetIntegerv(GL_MAX_3D_TEXTURE_SIZE, &maxSide);
    const int side = std::min(int(maxSide), 2048);
    const std::string message = internalErrorOf(
        [&] { gl::createTexture3D(glm::ivec3(side), GL_RGBA32F, GL_RGBA, GL_FLOAT, nullptr, {}); });
    std::cout << "[ message  ] " << message << '\n';
    EXPECT_TRUE(has(message, "allocating a " + std::to_string(side) + "x" + std::to_string(side) +
                                 "x" + std::to_string(side) + " 3D texture: OpenGL error"))
        << message;
    EXPECT_TRUE(has(message, "GL_OUT_OF_MEMORY, the GPU has too little memory for it")) << message;
    EXPECT_TRUE(has(message, "a limit of the GPU driver")) << message;
}

namespace {

/// The child run of the test below: a test that leaves a GL error behind, unseen by glGetError
/// (drained), which GlDebugCheck must fail.
constexpr const char* kLeaveAnError = "VOLCLIP_TEST_LEAVE_GL_ERROR";

} // namespace

TEST(GlDebugCheckGLTest, ATestThatLeavesAGlErrorFails)
{
    if (std::getenv(kLeaveAnError)) {
        const auto context = gl::createHeadlessContext();
        glBindTexture(kNotATarget, 0);
        while (glGetError() != GL_NO_ERROR) {
        }
        return; // passes by itself; GlDebugCheck fails it
    }
    // This executable again, running only this test with the error left behind.
    const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    const std::string command = "env -u GTEST_OUTPUT " + std::string(kLeaveAnError) + "=1 '" +
                                self + "' --gtest_filter=GlDebugCheckGLTest.* 2>&1";
    FILE* pipe = popen(command.c_str(), "r");
    ASSERT_NE(pipe, nullptr);
    std::string output;
    char buffer[4096];
    while (const std::size_t n = std::fread(buffer, 1, sizeof buffer, pipe))
        output.append(buffer, n);
    const int status = pclose(pipe);
    ASSERT_TRUE(WIFEXITED(status)) << output;
    EXPECT_NE(WEXITSTATUS(status), 0) << output;
    EXPECT_NE(output.find("the OpenGL debug output reported: GL debug error"), std::string::npos)
        << output;
    EXPECT_NE(output.find("[  FAILED  ] GlDebugCheckGLTest.ATestThatLeavesAGlErrorFails"),
              std::string::npos)
        << output;
}
