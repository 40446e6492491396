#pragma once
// Brute-force reference of the distance transform (INTERPRETATION.md, "Distance transform"): for every
// active cell, the Euclidean distance from its whole-cell centre to the nearest centre of an occupied
// active cell of any level, truncated at T (T when none is within T).

#include <vector>

#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::test {

struct EdtReference {
  const grid::Geometry* geometry = nullptr;  // of the grid it was computed from (must outlive this)
  std::vector<double> distance_m;            // levelIndex layout; NaN at cells that are not active

  double at(int level, const grid::Index3& cell) const {
    return distance_m[geometry->levelIndex(level, cell)];
  }
};

// Obstacles are occupied cells, and unknown ones too when unknown_is_obstacle.
EdtReference bruteForceEdt(const occupancy::OccupancyGrid& grid, double truncation_m,
                           bool unknown_is_obstacle = false);

// Every active cell (level, world coordinate) of the geometry, level by level.
template <class Fn>
void forEachActiveCell(const grid::Geometry& g, Fn&& fn) {
  const grid::Index3& d = g.dims();
  for (int l = 0; l < g.numLevels(); ++l)
    for (int x = 0; x < d.x(); ++x)
      for (int y = 0; y < d.y(); ++y)
        for (int z = 0; z < d.z(); ++z) {
          const grid::Index3 v = g.cellAtGrid(l, grid::Index3(x, y, z));
          if (g.isActive(l, v)) fn(l, v);
        }
}

}  // namespace scrollgrid::test
