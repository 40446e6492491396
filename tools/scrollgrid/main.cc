// build/bin/scrollgrid: the user-facing command line of ScrollGrid.

#include <functional>

#include <CLI/CLI.hpp>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid: multiresolution scrolling occupancy grid and distance transform for MAV flight"};
  app.require_subcommand(1);
  std::function<int()> run;
  scrollgrid::tools::addMemoryCommand(app, &run);
  scrollgrid::tools::addDemoCommand(app, &run);
  scrollgrid::tools::addFlyCommand(app, &run);
  scrollgrid::tools::addTrialsCommand(app, &run);
  scrollgrid::tools::addTimingCommand(app, &run);
  scrollgrid::tools::addLatencyCommand(app, &run);
  scrollgrid::tools::addInjectCommand(app, &run);
  scrollgrid::tools::addFaultsCommand(app, &run);
  scrollgrid::tools::addHealthCommand(app, &run);
  scrollgrid::tools::addGeometryCommand(app, &run);
  CLI11_PARSE(app, argc, argv);
  return run ? run() : 1;
}
