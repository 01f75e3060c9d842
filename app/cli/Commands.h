#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace volclip::app {

/// Runs a parsed subcommand; returns the process exit code. Throws volclip::Error on bad input.
using CommandRunner = std::function<int()>;

CommandRunner addInfoCommand(CLI::App& root);
CommandRunner addRenderCommand(CLI::App& root);
CommandRunner addDemoCommand(CLI::App& root);
CommandRunner addBenchCommand(CLI::App& root);
CommandRunner addViewCommand(CLI::App& root);
CommandRunner addMeshCommand(CLI::App& root);
CommandRunner addVoxelizeCommand(CLI::App& root);
CommandRunner addExportCommand(CLI::App& root);

/// Whether a window can be opened (an X or Wayland display is set).
bool displayAvailable();

} // namespace volclip::app
