#pragma once
// The benchmarks' synthetic scene: a straight flight through a seeded forest of cone trees (3 m/s, 20 Hz,
// ideal 160x120 disparity up to 20 m), and a grid of the thesis's tables that has integrated its first
// second. Cone trees, not the simulator's default mesh trees: the grid, EDT and planner benchmarks and
// their targets were all measured on this scene (docs/results/), and a mesh forest, mostly open at flight
// height, gives the camera longer rays and other numbers.

#include <string>
#include <vector>

#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/sim/scenario.h"

namespace scrollgrid::test {

inline constexpr int kWarmupFrames = 20;  // 1 s of flight before timing, so the map holds what a flight sees
inline constexpr int kTimedFrames = 60;

// kWarmupFrames + kTimedFrames frames, rendered once per process.
const std::vector<sim::CameraFrame>& forestFlightFrames();
// The thesis grid `key` (uniform64, uniform256, multires64L3, multires64x32L3), with hit_guard if asked
// (OccupancyGridOptions), after the warm-up frames.
occupancy::OccupancyGrid warmedForestGrid(const std::string& key, bool hit_guard = false);

}  // namespace scrollgrid::test
