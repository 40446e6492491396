// `scrollgrid memory`: Table 5.1 of the thesis (storage model) beside the bytes our structures allocate.

#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::tools {
namespace {

constexpr double kMb = 1e6;
// Thesis model per cell: uint8 occupancy, uint8 flag, three float distance grids.
constexpr double kModelBytesPerCell = 1 + 1 + 3 * 4;

struct Row {
  std::string key;
  std::string label;
  double model_mb = 0;
  double occupancy_mb = 0;
  double edt_mb = 0;  // incremental EDT: its distance grids and scratch
};

int runMemory(bool json) {
  std::vector<Row> rows;
  for (const occupancy::GridSpec& spec : occupancy::thesisGrids()) {
    Result<occupancy::OccupancyGrid> grid = occupancy::OccupancyGrid::create(spec.options);
    if (!grid) {
      std::fprintf(stderr, "memory: %s\n", grid.status().message().c_str());
      return 1;
    }
    Row r;
    r.key = spec.key;
    r.label = spec.label;
    r.model_mb = grid.value().geometry().totalCells() * kModelBytesPerCell / kMb;
    r.occupancy_mb = grid.value().allocatedBytes() / kMb;
    Result<edt::MultiresEdt> edt = edt::MultiresEdt::create(spec.options.grid, edt::EdtOptions{});
    if (!edt) {
      std::fprintf(stderr, "memory: %s\n", edt.status().message().c_str());
      return 1;
    }
    r.edt_mb = edt.value().allocatedBytes() / kMb;
    rows.push_back(r);
  }
  if (json) {
    std::printf("{");
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const Row& r = rows[i];
      std::printf(
          "%s\"%s\": {\"model_mb\": %.3f, \"allocated_mb\": %.3f, \"occupancy_allocated_mb\": %.3f, "
          "\"edt_allocated_mb\": %.3f}",
          i ? ", " : "", r.key.c_str(), r.model_mb, r.occupancy_mb + r.edt_mb, r.occupancy_mb, r.edt_mb);
    }
    std::printf("}\n");
    return 0;
  }
  const double base = rows.front().model_mb;
  std::printf("Table 5.1: memory (MB = 10^6 bytes)\n");
  std::printf("%-18s %10s %8s %14s %12s %8s\n", "grid", "model MB", "factor", "allocated MB", "occupancy",
              "EDT");
  for (const Row& r : rows) {
    std::printf("%-18s %10.3f %7.1fx %14.3f %12.3f %8.3f\n", r.label.c_str(), r.model_mb, r.model_mb / base,
                r.occupancy_mb + r.edt_mb, r.occupancy_mb, r.edt_mb);
  }
  std::printf("model: uint8 occupancy + uint8 flag + three float EDT grids per cell (thesis sec. 5.2)\n");
  std::printf(
      "allocated: our occupancy grid (cells, flags, update scratch) plus the incremental EDT (distance\n"
      "grids and scan scratch), as created for each grid\n");
  return 0;
}

}  // namespace

void addMemoryCommand(CLI::App& app, std::function<int()>* run) {
  auto* cmd = app.add_subcommand("memory", "Print Table 5.1: thesis memory model beside allocated bytes");
  static bool json = false;
  cmd->add_flag("--json", json, "One JSON object keyed by grid");
  cmd->callback([run] { *run = [] { return runMemory(json); }; });
}

}  // namespace scrollgrid::tools
