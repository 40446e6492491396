#pragma once
// The four grids of the thesis's tables, finest cell 0.15 m, and map spec strings "key@finest_cell_m"
// (uniform64@0.3) that name one of them at another resolution.

#include <charconv>
#include <cmath>
#include <cstdio>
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

// "key" or "key@finest_cell_m" (for example multires64x32L3@0.15, uniform64@0.3): the thesis grid key at
// that finest cell size (0.15 m when omitted); the spec's label carries the resolution.
inline Result<GridSpec> parseGridSpec(const std::string& spec) {
  const std::size_t at = spec.find('@');
  const std::string key = spec.substr(0, at);
  double cell_m = 0.15;
  if (at != std::string::npos) {
    const char* begin = spec.data() + at + 1;
    const char* end = spec.data() + spec.size();
    const auto [ptr, ec] = std::from_chars(begin, end, cell_m);
    if (ec != std::errc() || ptr != end || !std::isfinite(cell_m) || cell_m < 0.01 || cell_m > 10.0) {
      return Status::invalid("map spec '" + spec +
                             "': the cell size after '@' must be a number of metres in [0.01, 10]");
    }
  }
  std::optional<GridSpec> found = findThesisGrid(key, cell_m);
  if (!found) {
    return Status::invalid("map spec '" + spec +
                           "': unknown grid (uniform64, uniform256, multires64L3, multires64x32L3)");
  }
  char res[32];
  std::snprintf(res, sizeof res, " @ %.2f m", cell_m);
  found->label += res;
  return *found;
}

}  // namespace scrollgrid::occupancy
