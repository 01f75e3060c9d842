#include "CliRun.h"

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

namespace fs = std::filesystem;

namespace volclip::test {

std::string readText(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

namespace {

CliRun runVolclipOnce(const fs::path& folder, const std::string& arguments,
                      const std::string& prefix, double timeoutSeconds);

} // namespace

CliRun runVolclip(const fs::path& folder, const std::string& arguments, const std::string& prefix,
                  double timeoutSeconds)
{
    // Debian's xvfb-run now and then fails to remove its own temporary folder after the command
    // ended, and then exits 5 in place of the command's exit code ("xvfb-run: error: problem
    // while cleaning up temporary directory"; seen in CI under load). That run says nothing of
    // volclip: it runs again (the scripts are deterministic), four times at most, after a pause
    // that lets the load that caused it pass.
    CliRun run;
    for (int attempt = 0; attempt < 5; ++attempt) {
        run = runVolclipOnce(folder, arguments, prefix, timeoutSeconds);
        const bool xvfbCleanup =
            run.exitCode == 5 &&
            run.err.find("xvfb-run: error: problem while cleaning up temporary directory") !=
                std::string::npos;
        if (!xvfbCleanup) break;
        std::fprintf(stderr, "xvfb-run failed to clean up after `%s`: running it again\n",
                     arguments.c_str());
        std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    return run;
}

namespace {

CliRun runVolclipOnce(const fs::path& folder, const std::string& arguments,
                      const std::string& prefix, double timeoutSeconds)
{
    const fs::path out = folder / ".volclip-test-stdout";
    const fs::path err = folder / ".volclip-test-stderr";
    // exec all the way down (sh, env, the prefix's own exec), so that the child waited for is
    // volclip itself and its rusage is volclip's.
    const std::string command = "cd '" + folder.string() + "' && exec >'" +
                                out.filename().string() + "' 2>'" + err.filename().string() +
                                "' && exec env -u DISPLAY -u WAYLAND_DISPLAY " + prefix +
                                " '" VOLCLIP_BINARY "' " + arguments;
    const auto start = std::chrono::steady_clock::now();
    CliRun run;
    const pid_t child = fork();
    if (child == 0) {
        setpgid(0, 0); // a group of its own, so that a timeout kills what it started too
        execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
        _exit(127);
    }
    if (child < 0) return run;
    int status = 0;
    rusage usage{};
    for (;;) {
        const pid_t done = wait4(child, &status, WNOHANG, &usage);
        if (done == child) break;
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (done < 0) return run;
        if (seconds > timeoutSeconds && !run.timedOut) {
            run.timedOut = true;
            kill(-child, SIGKILL);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    run.peakRssBytes = static_cast<long long>(usage.ru_maxrss) * 1024;
    run.out = readText(out);
    run.err = readText(err);
    fs::remove(out);
    fs::remove(err);
    return run;
}

} // namespace

} // namespace volclip::test
