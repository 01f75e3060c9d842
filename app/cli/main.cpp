#include "BenchCommand.h"
#include "Commands.h"
#include "ViewCommands.h"

#include "volclip/core/Error.h"
#include "volclip/core/Message.h"
#include "volclip/io/ReadLimits.h"

#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace {

/// Print a bad-input error (exit code 2): one line, the file first; warnings held until now are
/// dropped, so that none precedes it.
int badInput(std::string_view message)
{
    volclip::discardWarnings();
    std::fprintf(stderr, "volclip: %s\n", volclip::oneLine(message).c_str());
    return 2;
}

/// A failure that is not the input's fault: its first line as one line, a driver's log after.
int internalError(std::string_view message, int code)
{
    volclip::discardWarnings();
    const std::size_t end = message.find('\n');
    std::fprintf(stderr, "volclip: internal error: %s%s\n",
                 volclip::oneLine(message.substr(0, end)).c_str(),
                 end == std::string_view::npos ? "" : std::string(message.substr(end)).c_str());
    return code;
}

/// --max-memory and --allow-outside-data, which every command takes: they set the limits of the
/// readers (io::ReadLimits) from the arguments before anything is parsed, since a flag such as
/// --preset reads files while the command line is parsed.
void applyReadLimitFlags(int argc, char** argv)
{
    volclip::io::checkMaxMemoryVariable();
    volclip::io::ReadLimits limits = volclip::io::readLimits();
    for (int i = 1; i < argc; ++i) {
        const std::string_view argument = argv[i];
        if (argument == "--") break;
        if (argument == "--allow-outside-data") limits.allowOutsideData = true;
        std::string_view value;
        if (argument == "--max-memory" && i + 1 < argc)
            value = argv[++i];
        else if (argument.rfind("--max-memory=", 0) == 0)
            value = argument.substr(std::strlen("--max-memory="));
        else
            continue;
        const auto bytes = volclip::io::parseMemorySize(value);
        if (!bytes)
            throw volclip::Error("--max-memory: '" + std::string(value) +
                                 "' is not a memory size (examples: 2G, 512M, 1.5GiB, 1073741824)");
        limits.maxDecodedBytes = *bytes;
    }
    volclip::io::setReadLimits(limits);
}

/// The same flags in each command's --help (their values were applied by applyReadLimitFlags).
void addReadLimitFlags(CLI::App& command)
{
    command.add_option("--max-memory", "largest decoded image a reader allocates (default 1G, "
                                       "or VOLCLIP_MAX_MEMORY): 2G, 512M, 1.5GiB, bytes");
    command.add_flag("--allow-outside-data")
        ->description("let a header (NRRD data file, MetaImage ElementDataFile, Analyze .img, "
                      "GIfTI external file, DICOMDIR) name data outside its own folder");
}

} // namespace

int main(int argc, char** argv)
{
    using namespace volclip::app;
    CLI::App root{"volclip: MR volume rendering with clip geometry from segmentations"};
    root.name("volclip");
    root.set_version_flag("--version", std::string("volclip ") + VOLCLIP_VERSION);
    root.require_subcommand(1);
    std::vector<std::pair<CLI::App*, CommandRunner>> commands;
    // The commands of the command line's library, the viewer's and the benchmarks', in the
    // order --help lists them.
    const AddCommand registered[] = {
        addInfoCommand,     addRenderCommand, addMovieCommand, addBatchCommand, addMeshCommand,
        addVoxelizeCommand, addExportCommand, addDemoCommand,  addBenchCommand, addViewCommand};
    for (const AddCommand add : registered) {
        CommandRunner runner = add(root);
        CLI::App* command = root.get_subcommands({}).back();
        addReadLimitFlags(*command);
        commands.emplace_back(command, std::move(runner));
    }

    const auto isCommand = [&](const std::string& name) {
        for (const auto& entry : commands)
            if (entry.first->get_name() == name) return true;
        return false;
    };
    if (argc > 1 && argv[1][0] != '-' && !isCommand(argv[1])) {
        std::string known;
        for (const auto& entry : commands)
            known += (known.empty() ? "" : ", ") + entry.first->get_name();
        return badInput(std::string(argv[1]) + ": unknown command (known: " + known + ")");
    }
    // Warnings wait for the command's end: an error that ends it drops them.
    volclip::holdWarnings(true);
    try {
        applyReadLimitFlags(argc, argv);
        root.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return root.exit(e); // --help
        return badInput(e.what());
    } catch (const volclip::Error& e) { // from a --preset callback
        return badInput(e.what());
    } catch (const volclip::InternalError& e) {
        return internalError(e.what(), 3);
    } catch (const std::exception& e) {
        return internalError(e.what(), 1);
    }
    try {
        for (auto& [command, run] : commands) {
            if (!command->parsed()) continue;
            const int code = run();
            volclip::flushWarnings();
            return code;
        }
    } catch (const volclip::Error& e) {
        return badInput(e.what());
    } catch (const volclip::InternalError& e) { // a bug or a GPU driver limit, not bad input
        return internalError(e.what(), 3);
    } catch (const std::bad_alloc&) {
        // The readers turn an allocation that fails into an Error naming their file; this is
        // what is left (a scene too large for the memory this process may have).
        return badInput("out of memory (the scene needs more memory than this process may have; "
                        "a smaller --size, --clip-resolution or volume helps)");
    } catch (const std::exception& e) {
        return internalError(e.what(), 1);
    }
    return 0;
}
