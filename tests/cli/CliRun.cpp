#include "CliRun.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace fs = std::filesystem;

namespace volclip::test {

std::string readText(const fs::path& path)
{
    std::ifstream in(path, std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
}

CliRun runVolclip(const fs::path& folder, const std::string& arguments, const std::string& prefix)
{
    const fs::path out = folder / ".volclip-test-stdout";
    const fs::path err = folder / ".volclip-test-stderr";
    const std::string command = "cd '" + folder.string() +
                                "' && env -u DISPLAY -u WAYLAND_DISPLAY " + prefix +
                                " '" VOLCLIP_BINARY "' " + arguments + " >'" +
                                out.filename().string() + "' 2>'" + err.filename().string() + "'";
    const int status = std::system(command.c_str());
    CliRun run;
    run.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    run.out = readText(out);
    run.err = readText(err);
    fs::remove(out);
    fs::remove(err);
    return run;
}

} // namespace volclip::test
