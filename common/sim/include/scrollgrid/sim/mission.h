#pragma once
// Where a flight through a forest starts and ends: the thesis flies a straight global path through the
// forest, so start and goal lie outside the square on either side, on one line parallel to x, at the flight
// altitude, each with a clearance from every tree.

#include <cstdint>
#include <optional>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/forest.h"

namespace scrollgrid::sim {

struct MissionParams {
  // Default flight altitude 1.0 m: there forest_gen's mean obstacle radius is 0.46 m (REFERENCE.md), between
  // trunks only (0.5 m) and mostly crowns (1.5 m); the ground is then 1.0 m away, beyond the planner's
  // collision distance tau_d = 0.5 m, so it is seen and mapped but does not push the trajectory.
  double altitude_m = 1.0;
  double margin_m = 5.0;         // start at x = -margin, goal at x = side + margin
  double min_clearance_m = 2.0;  // start and goal at least this far from every tree surface
  // Lateral position of the line; unset: drawn from U(lateral_lo * side, lateral_hi * side) with seed.
  std::optional<double> y_m;
  double lateral_lo = 0.25;
  double lateral_hi = 0.75;
  std::uint64_t seed = 1;
  double search_step_m = 0.25;  // when start or goal lacks clearance, try y +- k * step, nearest first
  Status validate() const;
};

struct Mission {
  Point3 start_m{0.0, 0.0, 1.0};
  Point3 goal_m{0.0, 0.0, 1.0};
  double distanceM() const { return (goal_m - start_m).norm(); }
  double headingRad() const;  // yaw from start towards goal
};

// The mission of `params` for `forest`; an error when no line within the square gives both ends clearance.
Result<Mission> makeMission(const Forest& forest, const MissionParams& params);

// Whether any vehicle could fly a mission inside a height band: a breadth-first search on a lattice
// of cell_m over the box spanned by start and goal, grown by lateral_margin_m, through the nodes whose
// clearance from every tree is at least radius_m - cell_m * sqrt(3) / 2 and whose height lies in
// [z_lo_m, z_hi_m] (26-connected). A path that keeps radius_m from the trees passes within
// cell_m * sqrt(3) / 2 of such nodes, so `false` is conclusive: no path within the band and box keeps
// radius_m; `true` may still hide a gap narrower than the vehicle, down to 2 (radius_m - cell_m sqrt(3) / 2).
struct PassageParams {
  double radius_m = 0.35;  // the vehicle's collision radius (RunMonitorParams::robot_radius_m)
  double z_lo_m = 0.35;    // the ground is an obstacle too
  double z_hi_m = 1.6;     // the planner's corridor search: the altitude +- 0.6 m
  double lateral_margin_m = 10.0;
  double cell_m = 0.1;
  Status validate() const;
};
// On mesh trees, whose distance is unsigned, cell_m must be below radius_m / sqrt(3) (an error otherwise), so
// that no step between free nodes passes through a surface.
Result<bool> hasPassage(const Forest& forest, const Mission& mission, const PassageParams& params);

}  // namespace scrollgrid::sim
