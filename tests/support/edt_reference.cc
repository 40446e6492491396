#include "support/edt_reference.h"

#include <cmath>
#include <limits>

namespace scrollgrid::test {

EdtReference bruteForceEdt(const occupancy::OccupancyGrid& grid, double truncation_m,
                           bool unknown_is_obstacle) {
  const grid::Geometry& g = grid.geometry();
  EdtReference ref;
  ref.geometry = &g;
  ref.distance_m.assign(g.totalCells(), std::numeric_limits<double>::quiet_NaN());
  std::vector<grid::Point3> sites;
  forEachActiveCell(g, [&](int l, const grid::Index3& v) {
    const occupancy::CellState s = grid.state(l, v);
    if (s == occupancy::CellState::kOccupied ||
        (unknown_is_obstacle && s == occupancy::CellState::kUnknown)) {
      sites.push_back(g.cellCentreM(l, v));
    }
  });
  forEachActiveCell(g, [&](int l, const grid::Index3& v) {
    const grid::Point3 c = g.cellCentreM(l, v);
    double best = truncation_m * truncation_m;
    for (const grid::Point3& s : sites) best = std::min(best, (s - c).squaredNorm());
    ref.distance_m[g.levelIndex(l, v)] = std::min(truncation_m, std::sqrt(best));
  });
  return ref;
}

}  // namespace scrollgrid::test
