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

/// Report a violated contract (a programmer error, never bad input) and abort. On in release.
[[noreturn]] void checkFailed(const char* expression, const char* file, int line);

} // namespace volclip

#define VOLCLIP_CHECK(condition)                                                                   \
    do {                                                                                           \
        if (!(condition)) ::volclip::checkFailed(#condition, __FILE__, __LINE__);                  \
    } while (false)
