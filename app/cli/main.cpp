#include "Commands.h"

#include "volclip/io/Error.h"

#include <iostream>
#include <new>
#include <string>
#include <utility>
#include <vector>

int main(int argc, char** argv)
{
    using namespace volclip::app;
    CLI::App root{"volclip: MR volume rendering with clip geometry from segmentations"};
    root.name("volclip");
    root.require_subcommand(1);
    std::vector<std::pair<CLI::App*, CommandRunner>> commands;
    const auto add = [&](CommandRunner (*adder)(CLI::App&)) {
        CommandRunner runner = adder(root);
        commands.emplace_back(root.get_subcommands({}).back(), std::move(runner));
    };
    add(addInfoCommand);
    add(addRenderCommand);
    add(addMeshCommand);
    add(addVoxelizeCommand);
    add(addExportCommand);
    add(addDemoCommand);
    add(addBenchCommand);
    add(addViewCommand);

    const auto isCommand = [&](const std::string& name) {
        for (const auto& entry : commands)
            if (entry.first->get_name() == name) return true;
        return false;
    };
    if (argc > 1 && argv[1][0] != '-' && !isCommand(argv[1])) {
        std::string known;
        for (const auto& entry : commands)
            known += (known.empty() ? "" : ", ") + entry.first->get_name();
        std::cerr << "volclip: " << argv[1] << ": unknown command (known: " << known << ")\n";
        return 2;
    }
    try {
        root.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (e.get_exit_code() == 0) return root.exit(e); // --help
        std::cerr << "volclip: " << e.what() << '\n';
        return 2;
    } catch (const volclip::Error& e) { // from a --preset callback
        std::cerr << "volclip: " << e.what() << '\n';
        return 2;
    } catch (const volclip::InternalError& e) {
        std::cerr << "volclip: internal error: " << e.what() << '\n';
        return 3;
    } catch (const std::exception& e) {
        std::cerr << "volclip: internal error: " << e.what() << '\n';
        return 1;
    }
    try {
        for (auto& [command, run] : commands)
            if (command->parsed()) return run();
    } catch (const volclip::Error& e) {
        std::cerr << "volclip: " << e.what() << '\n';
        return 2;
    } catch (const volclip::InternalError& e) { // a bug or a GPU driver limit, not bad input
        std::cerr << "volclip: internal error: " << e.what() << '\n';
        return 3;
    } catch (const std::bad_alloc&) {
        std::cerr << "volclip: out of memory (is the input much larger than this machine?)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "volclip: internal error: " << e.what() << '\n';
        return 1;
    }
    return 0;
}
