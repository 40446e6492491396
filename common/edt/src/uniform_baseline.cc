// The uniform baseline's bounding-box update (ewok), faithful and corrected.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/grid/box.h"

namespace scrollgrid::edt {
namespace {

// 1D squared-distance transform (Felzenszwalb-Huttenlocher) of n samples at the given stride, spaced
// cell_m apart, saturating at cap. Scratch vectors hold at least n (zs: n + 1) entries.
void fh1d(float* data, int n, std::size_t stride, double cell_m, float cap, std::vector<double>& pos,
          std::vector<double>& f, std::vector<double>& zs, std::vector<int>& env) {
  int m = 0;
  for (int i = 0; i < n; ++i) {
    const float x = data[i * stride];
    if (x < cap) {
      f[m] = x;
      pos[m] = i * cell_m;
      ++m;
    }
  }
  if (m == 0) return;
  int k = 0;
  env[0] = 0;
  zs[0] = -std::numeric_limits<double>::infinity();
  zs[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < m; ++q) {
    const double fq = f[q] + pos[q] * pos[q];
    int p = env[k];
    double s = (fq - (f[p] + pos[p] * pos[p])) / (2.0 * (pos[q] - pos[p]));
    while (s <= zs[k]) {
      p = env[--k];
      s = (fq - (f[p] + pos[p] * pos[p])) / (2.0 * (pos[q] - pos[p]));
    }
    ++k;
    env[k] = q;
    zs[k] = s;
    zs[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int i = 0; i < n; ++i) {
    const double x = i * cell_m;
    while (zs[k + 1] < x) ++k;
    const double dx = x - pos[env[k]];
    data[i * stride] = static_cast<float>(std::min<double>(cap, dx * dx + f[env[k]]));
  }
}

}  // namespace

Status MultiresEdt::ewokUpdate(const occupancy::OccupancyGrid& grid,
                               std::span<const occupancy::CellChange> flipped, EwokVariant variant) {
  const grid::Geometry& g = geometry_;
  if (g.numLevels() != 1) return Status::invalid("edt: ewokUpdate is for the one-level baseline");
  if (!initialised_) return computeBatch(grid);
  if (grid.geometry().config().dims_cells != g.dims() ||
      grid.geometry().config().finest_cell_m != g.finestCellM() || grid.geometry().offset(0) != g.offset(0)) {
    return Status::invalid("edt: ewokUpdate needs the same, unscrolled grid; use update");
  }
  if (flipped.empty()) return Status::ok();
  buildObstacleTable(grid.params());
  const double r = g.finestCellM();
  const int grow = static_cast<int>(std::floor(options_.truncation_m / r + 1e-9));
  Index3 lo = flipped[0].cell, hi = flipped[0].cell;
  for (const occupancy::CellChange& c : flipped) {
    lo = lo.cwiseMin(c.cell);
    hi = hi.cwiseMax(c.cell);
  }
  const grid::Box window = grid::windowBox(g.offset(0), g.dims());
  const grid::Box out_box =
      grid::Box{Index3(lo.array() - grow), Index3(hi.array() + grow + 1)}.intersect(window);
  const int margin =
      variant == EwokVariant::kCorrect ? static_cast<int>(std::ceil(options_.truncation_m / r - 1e-9)) : 0;
  const grid::Box in_box =
      grid::Box{Index3(out_box.lo.array() - margin), Index3(out_box.hi.array() + margin)}.intersect(window);
  if (out_box.empty()) return Status::ok();
  const Index3 n = in_box.hi - in_box.lo;
  std::vector<float> box(static_cast<std::size_t>(n.x()) * n.y() * n.z());
  const std::uint8_t* occ = grid.levelCells(0).data();
  auto at = [&](int x, int y, int z) -> float& {
    return box[(static_cast<std::size_t>(x) * n.y() + y) * n.z() + z];
  };
  grid::forEachCell(in_box, [&](const Index3& v) {
    const Index3 q = v - in_box.lo;
    at(q.x(), q.y(), q.z()) = obstacle_[occ[g.wrapIndex(v)]] ? 0.0f : trunc_sq_m2_;
  });
  const int nmax = n.maxCoeff();
  std::vector<double> pos(nmax), f(nmax), zs(nmax + 1);
  std::vector<int> env(nmax);
  for (int x = 0; x < n.x(); ++x)  // z
    for (int y = 0; y < n.y(); ++y) fh1d(&at(x, y, 0), n.z(), 1, r, trunc_sq_m2_, pos, f, zs, env);
  for (int x = 0; x < n.x(); ++x)  // y
    for (int z = 0; z < n.z(); ++z)
      fh1d(&at(x, 0, z), n.y(), static_cast<std::size_t>(n.z()), r, trunc_sq_m2_, pos, f, zs, env);
  for (int y = 0; y < n.y(); ++y)  // x
    for (int z = 0; z < n.z(); ++z)
      fh1d(&at(0, y, z), n.x(), static_cast<std::size_t>(n.y()) * n.z(), r, trunc_sq_m2_, pos, f, zs, env);
  grid::forEachCell(out_box, [&](const Index3& v) {
    const Index3 q = v - in_box.lo;
    dist_sq_[g.wrapIndex(v)] = at(q.x(), q.y(), q.z());
  });
  // The per-axis grids no longer match the final one: the next update() recomputes everything.
  axis_grids_valid_ = false;
  return Status::ok();
}

}  // namespace scrollgrid::edt
