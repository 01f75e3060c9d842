#pragma once

#include <stdexcept>
#include <string>

namespace volclip {

/// The one exception type for bad input (files, flags, presets). Its message names the file or
/// flag and what is wrong; the CLI prints it on one line and exits with code 2.
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// The exception type for a failure that is not the input's fault: a shader that does not compile
/// or link, an OpenGL error such as GL_OUT_OF_MEMORY, an incomplete framebuffer. It is a bug in
/// volclip or a limit of the GPU driver, so it does not derive from Error (bad-input handlers do
/// not catch it); the CLI prints "volclip: internal error: " and the message, and exits with
/// code 3. The message is `what`, then "(a bug in volclip or a limit of the GPU driver, not bad
/// input)" on the same first line, then the optional `detail` (a shader log) on the lines after.
class InternalError : public std::runtime_error {
public:
    explicit InternalError(const std::string& what, const std::string& detail = {})
        : std::runtime_error(what +
                             " (a bug in volclip or a limit of the GPU driver, not bad input)" +
                             (detail.empty() ? std::string() : ":\n" + detail))
    {
    }
};

/// Report a violated contract (a programmer error, never bad input) and abort. On in release.
[[noreturn]] void checkFailed(const char* expression, const char* file, int line);

} // namespace volclip

#define VOLCLIP_CHECK(condition)                                                                   \
    do {                                                                                           \
        if (!(condition)) ::volclip::checkFailed(#condition, __FILE__, __LINE__);                  \
    } while (false)
