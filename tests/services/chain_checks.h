#pragma once
// Worlds and checks for the chained nodes (services/chain): the EDT's mirror and distances against the
// mapper, and the planner's copy of the field against the EDT's.

#include <gtest/gtest.h>

#include "chain/node_chain.h"
#include "scrollgrid/grid/box.h"

namespace scrollgrid::services {

inline SimNodeConfig smallWorld(double density, std::uint64_t seed) {
  SimNodeConfig c;
  c.forest.side_m = 20.0;
  c.forest.density_per_m2 = density;
  c.forest.seed = seed;
  c.mission.margin_m = 2.0;
  c.mission.min_clearance_m = 1.0;
  c.camera.mode = sim::DisparityMode::kNoisy;
  return c;
}

// A chain in a small world with the ewok planner, deterministic.
inline ChainConfig smallChain(double density, std::uint64_t seed) {
  ChainConfig c;
  c.sim = smallWorld(density, seed);
  c.planner.planner = "ewok";
  c.planner.deterministic = true;
  return c;
}

// The EDT's mirror equals the mapper's grid on every active cell and its distances equal a batch EDT of
// that grid.
inline void expectMirrorsMapper(const NodeChain& p) {
  const SyncCheck c = p.checkSync();
  EXPECT_EQ(c.state_differences, 0);
  EXPECT_LT(c.max_distance_error_m, 1e-5);
}

// Active cells whose state differs between two grids (a mirror and the mapper's); -1 when they are at
// different offsets.
inline long long stateDifferences(const occupancy::OccupancyGrid& a, const occupancy::OccupancyGrid& b) {
  const grid::Geometry& geo = b.geometry();
  for (int l = 0; l < geo.numLevels(); ++l) {
    if (a.geometry().offset(l) != geo.offset(l)) return -1;
  }
  long long n = 0;
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (geo.isActive(l, v) && a.state(l, v) != b.state(l, v)) ++n;
    });
  }
  return n;
}

// The planner's copy of the field equals the EDT's on every active cell.
inline void expectPlannerHasTheField(const NodeChain& p) { EXPECT_EQ(p.checkSync().planner_differences, 0); }

}  // namespace scrollgrid::services
