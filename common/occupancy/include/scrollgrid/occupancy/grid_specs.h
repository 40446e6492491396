#pragma once
// The four grids of the thesis's tables, finest cell 0.15 m.

#include <optional>
#include <string>
#include <vector>

#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::occupancy {

struct GridSpec {
  std::string key;    // uniform64, uniform256, multires64L3, multires64x32L3
  std::string label;  // as in the thesis
  OccupancyGridOptions options;
};

inline std::vector<GridSpec> thesisGrids(double finest_cell_m = 0.15) {
  return {
      {"uniform64", "Uniform 64^3", OccupancyGridOptions::uniformBaseline(64, finest_cell_m)},
      {"uniform256", "Uniform 256^3", OccupancyGridOptions::uniformBaseline(256, finest_cell_m)},
      {"multires64L3", "Ours 64^3 L=3", OccupancyGridOptions::multires({64, 64, 64}, 3, finest_cell_m)},
      {"multires64x32L3", "Ours 64^2x32 L=3", OccupancyGridOptions::multires({64, 64, 32}, 3, finest_cell_m)},
  };
}

}  // namespace scrollgrid::occupancy

namespace scrollgrid::occupancy {

// The thesis grid named key, or nullopt.
inline std::optional<GridSpec> findThesisGrid(const std::string& key, double finest_cell_m = 0.15) {
  for (GridSpec& s : thesisGrids(finest_cell_m)) {
    if (s.key == key) return s;
  }
  return std::nullopt;
}

}  // namespace scrollgrid::occupancy
