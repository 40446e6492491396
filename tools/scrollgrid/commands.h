#pragma once
// Subcommands of build/bin/scrollgrid, one file each.

#include <functional>

#include <CLI/CLI.hpp>

namespace scrollgrid::tools {

// Each registers its subcommand on app and sets *run to the function that executes it (returns the exit
// code).
void addMemoryCommand(CLI::App& app, std::function<int()>* run);
void addDemoCommand(CLI::App& app, std::function<int()>* run);
void addFlyCommand(CLI::App& app, std::function<int()>* run);
void addTrialsCommand(CLI::App& app, std::function<int()>* run);
void addTimingCommand(CLI::App& app, std::function<int()>* run);
void addLatencyCommand(CLI::App& app, std::function<int()>* run);
void addInjectCommand(CLI::App& app, std::function<int()>* run);
void addFaultsCommand(CLI::App& app, std::function<int()>* run);
void addHealthCommand(CLI::App& app, std::function<int()>* run);

}  // namespace scrollgrid::tools
