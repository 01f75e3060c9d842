#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace volclip::app {

/// Runs a parsed subcommand; returns the process exit code. Throws volclip::Error on bad input.
using CommandRunner = std::function<int()>;

/// Adds one subcommand (its flags) to `root` and returns what runs it once it is parsed. The
/// `volclip` executable registers a list of these, from this library (the commands below), the
/// viewer's commands (ViewCommands.h) and the benchmarks (BenchCommand.h).
using AddCommand = CommandRunner (*)(CLI::App& root);

CommandRunner addInfoCommand(CLI::App& root);
CommandRunner addRenderCommand(CLI::App& root);
CommandRunner addMeshCommand(CLI::App& root);
CommandRunner addVoxelizeCommand(CLI::App& root);
CommandRunner addExportCommand(CLI::App& root);
CommandRunner addMovieCommand(CLI::App& root);
CommandRunner addBatchCommand(CLI::App& root);

/// Whether a window can be opened (an X or Wayland display is set).
bool displayAvailable();

} // namespace volclip::app
