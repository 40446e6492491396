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

}  // namespace scrollgrid::sim
