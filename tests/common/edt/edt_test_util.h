#pragma once
// Helpers shared by the EDT tests: random multiresolution grids and the stated bound.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "support/edt_reference.h"
#include "support/random.h"

namespace scrollgrid::edt::testing {

inline constexpr std::uint8_t kFree = 100;
inline constexpr std::uint8_t kOcc = 200;

// The bound of docs/EDT.md: |d_edt - d_ref| <= sqrt(3) * (2^(L-1) - 1) * r0 on every active cell.
inline double stateBoundM(int num_levels, double finest_cell_m) {
  return std::sqrt(3.0) * static_cast<double>((1 << (num_levels - 1)) - 1) * finest_cell_m;
}

inline occupancy::OccupancyGrid makeGrid(const Index3& dims, int levels, double r0, const Index3& c0) {
  auto grid = occupancy::OccupancyGrid::create(occupancy::OccupancyGridOptions::multires(dims, levels, r0));
  SCROLLGRID_CHECK(grid.isOk(), grid.status().message().c_str());
  occupancy::OccupancyGrid g = std::move(grid).value();
  g.scrollToCentre(c0);
  return g;
}

// Sets every active cell to occupied with probability p_occ, unknown with p_unknown, else free.
template <class Rng>
void fillRandom(occupancy::OccupancyGrid* grid, double p_occ, double p_unknown, Rng& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  test::forEachActiveCell(grid->geometry(), [&](int l, const Index3& v) {
    const double x = u(rng);
    const std::uint8_t value = x < p_occ ? kOcc : (x < p_occ + p_unknown ? occupancy::kUnknown : kFree);
    SCROLLGRID_CHECK(grid->setValue(l, v, value).isOk(), "setValue");
  });
}

inline MultiresEdt makeEdt(const occupancy::OccupancyGrid& grid, EdtOptions options = {}) {
  auto edt = MultiresEdt::create(grid.geometry().config(), options);
  SCROLLGRID_CHECK(edt.isOk(), edt.status().message().c_str());
  return std::move(edt).value();
}

inline std::string describe(const Index3& v) {
  return "(" + std::to_string(v.x()) + ", " + std::to_string(v.y()) + ", " + std::to_string(v.z()) + ")";
}

}  // namespace scrollgrid::edt::testing
