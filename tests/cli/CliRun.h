#pragma once

#include <filesystem>
#include <string>

namespace volclip::test {

/// What one run of the volclip binary did.
struct CliRun {
    int exitCode = -1;
    std::string out;
    std::string err;
    /// The signal that ended the process (0: it exited), SIGKILL also when it ran past its time.
    int signal = 0;
    bool timedOut = false;
    double seconds = 0.0;
    /// Peak resident memory of the process (getrusage of the child: ru_maxrss), in bytes.
    long long peakRssBytes = 0;
};

/// Run the volclip binary (VOLCLIP_BINARY) with `arguments` (shell words) in `folder`, without a
/// display unless `prefix` (words before the binary, e.g. "xvfb-run -a") provides one. Its
/// stdout and stderr are captured through files in `folder` that are removed again, so the
/// folder afterwards holds exactly what volclip wrote. A run past `timeoutSeconds` is killed
/// (its process group) and reported as timedOut.
CliRun runVolclip(const std::filesystem::path& folder, const std::string& arguments,
                  const std::string& prefix = "", double timeoutSeconds = 300.0);

/// The whole content of a file ("" when it cannot be read).
std::string readText(const std::filesystem::path& path);

} // namespace volclip::test
