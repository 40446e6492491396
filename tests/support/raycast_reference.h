#pragma once
// Naive references for the ray casters (common/occupancy/raycast.h): slow, written for obviousness.

#include <ostream>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::test {

// A cell at some level.
struct LevelCell {
  int level = 0;
  grid::Index3 cell{0, 0, 0};

  bool operator==(const LevelCell& o) const { return level == o.level && cell == o.cell; }
  bool operator!=(const LevelCell& o) const { return !(*this == o); }
  bool operator<(const LevelCell& o) const;
};
std::ostream& operator<<(std::ostream& os, const LevelCell& c);
std::string toString(const std::vector<LevelCell>& cells);

// The integer line from a to b, both included, by exact rational arithmetic: the driving axis k has the
// largest |b - a| (first such axis), n = |b_k - a_k|, and at step i = 0..n every other axis j is
// a_j + sign(d_j) * floor((2 i |d_j| + n) / (2 n)), i.e. the exact line rounded to nearest with halves
// rounded toward the end.
std::vector<grid::Index3> referenceBresenhamLine(const grid::Index3& a, const grid::Index3& b);

// The owner cell of each finest cell by geometry.ownerLevel() (level -1 and the fine cell itself when
// outside the outer window), consecutive duplicates collapsed.
std::vector<LevelCell> collapsedOwnerCells(const grid::Geometry& geometry,
                                           const std::vector<grid::Index3>& fine_cells);

// Whether the segment a-b meets the closed box [lo, hi] (slab test in long double).
bool segmentMeetsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi);

// Owner cells of the finest cells the segment origin_m-end_m meets, in finest-cell units q = p / r0
// (computed as p * finestCellInv()). must: cells it meets with every finest cell shrunk by tol_cells; may:
// grown by tol_cells. Finest cells outside the outer window are ignored. Every finest cell the segment
// meets is found by sampling every 0.1 cell and testing the 26-neighbourhood of each sample exactly.
struct TouchedOwners {
  std::set<LevelCell> must;
  std::set<LevelCell> may;
};
TouchedOwners referenceTouchedOwners(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                     const grid::Point3& end_m, double tol_cells);

// Where the segment leaves the outer window, in finest-cell units, computed in long double; the end itself
// when it is inside.
Eigen::Vector3d referenceOuterExitCells(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                        const grid::Point3& end_m);

// The closed boxes of two cells (at their levels, in finest-cell units) intersect: equal or face, edge or
// corner neighbours at one level, and the matching notion across levels.
bool cellsTouch(const LevelCell& a, const LevelCell& b);

}  // namespace scrollgrid::test
