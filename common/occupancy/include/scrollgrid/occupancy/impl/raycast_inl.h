#pragma once
// Template bodies of raycast.h (thesis appendix A). Included at the end of raycast.h only.
//
// Conventions shared by the three casters:
// - Positions are converted to finest-cell units once per ray, q = p_m * (1 / r0), exactly as
//   grid::fineCellOf does, so the origin's cell here is the cell every other module computes.
// - Windows are the nested boxes of grid::Geometry. The origin lies in level 0, every window is a convex
//   box containing the finer ones, so the owner level only grows along a straight ray, and for the
//   integer casters along a Bresenham line too (each coordinate is monotone, so the steps inside a box
//   form one interval). A caster therefore keeps its current level and only ever moves it up.
// - Between two nested windows there is a margin of at least one cell of the finer level on every side
//   (d >= 4), so a 26-neighbour of a cell of window l always lies in window l + 1.
//
// Bresenham tie rule (finest and multires): the driving axis k has the largest |delta| (x before y
// before z on equal |delta|, which never changes the cells). At step i = 0..n, n = |delta_k|, a minor
// axis j sits at a_j + sign(delta_j) * floor((2 i |delta_j| + n) / (2 n)): the exact line through the
// two integer endpoints rounded to the nearest integer, halves rounded away from the start (toward the
// end). The error terms below implement exactly this; tests/support/raycast_reference.cc is the oracle.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "scrollgrid/base/check.h"
#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::occupancy {
namespace detail {

// Integer endpoints of a ray in finest-cell coordinates.
struct FineRay {
  int origin[3] = {0, 0, 0};
  int end[3] = {0, 0, 0};  // the end cell, or the cell where the segment leaves the outer window
  bool end_inside = false;  // the unclipped end lies inside the outer window
};

// Windows of all levels in finest-cell coordinates: level l holds fine cells lo <= v < lo + size.
struct FineWindows {
  int num_levels = 0;
  int lo[grid::kMaxLevels][3];
  unsigned size[grid::kMaxLevels][3];

  explicit FineWindows(const grid::Geometry& geometry) : num_levels(geometry.numLevels()) {
    const grid::Index3& d = geometry.dims();
    for (int l = 0; l < num_levels; ++l) {
      const grid::Index3& o = geometry.offset(l);
      for (int a = 0; a < 3; ++a) {
        lo[l][a] = o[a] * (1 << l);
        size[l][a] = static_cast<unsigned>(d[a]) << l;
      }
    }
  }
  bool contains(int level, int x, int y, int z) const {
    return ((static_cast<unsigned>(x) - static_cast<unsigned>(lo[level][0]) >= size[level][0]) |
            (static_cast<unsigned>(y) - static_cast<unsigned>(lo[level][1]) >= size[level][1]) |
            (static_cast<unsigned>(z) - static_cast<unsigned>(lo[level][2]) >= size[level][2])) == 0;
  }
  bool contains(int level, const int v[3]) const { return contains(level, v[0], v[1], v[2]); }
  // The finest level whose window holds v (its owner), or num_levels outside the outer window.
  int ownerOf(const int v[3], int from_level = 0) const {
    int l = from_level;
    while (l < num_levels && !contains(l, v)) ++l;
    return l;
  }
};

// Windows of all levels in their own cell coordinates: level l holds cells lo <= v < lo + d.
struct LevelWindows {
  int num_levels = 0;
  int lo[grid::kMaxLevels][3];
  unsigned size[3];

  explicit LevelWindows(const grid::Geometry& geometry) : num_levels(geometry.numLevels()) {
    for (int a = 0; a < 3; ++a) size[a] = static_cast<unsigned>(geometry.dims()[a]);
    for (int l = 0; l < num_levels; ++l) {
      for (int a = 0; a < 3; ++a) lo[l][a] = geometry.offset(l)[a];
    }
  }
  bool contains(int level, const int v[3]) const {
    return ((static_cast<unsigned>(v[0]) - static_cast<unsigned>(lo[level][0]) >= size[0]) |
            (static_cast<unsigned>(v[1]) - static_cast<unsigned>(lo[level][1]) >= size[1]) |
            (static_cast<unsigned>(v[2]) - static_cast<unsigned>(lo[level][2]) >= size[2])) == 0;
  }
};

// floor(v) as an int; values beyond +-2^30 fine cells (far outside any window) are clamped first so the
// conversion stays defined for any finite input.
inline int floorToInt(double v) {
  constexpr double kLimit = static_cast<double>(1 << 30);
  v = v < -kLimit ? -kLimit : (v > kLimit ? kLimit : v);
  return static_cast<int>(std::floor(v));
}

// The integer endpoints of the Bresenham casters. An end outside the outer window is replaced by the cell
// where the segment leaves it: the exit point at the exact boundary, floored, then clamped into the window
// on every axis (the clamp moves a coordinate lying on the high face, or rounded just past a face, onto
// the inner side: the clipped end cell is always inside and touches the exit point).
inline FineRay fineRayOf(const FineWindows& windows, double finest_cell_inv, const grid::Point3& origin_m,
                         const grid::Point3& end_m) {
  FineRay ray;
  const double q0[3] = {origin_m.x() * finest_cell_inv, origin_m.y() * finest_cell_inv,
                        origin_m.z() * finest_cell_inv};
  const double q1[3] = {end_m.x() * finest_cell_inv, end_m.y() * finest_cell_inv, end_m.z() * finest_cell_inv};
  for (int a = 0; a < 3; ++a) {
    ray.origin[a] = floorToInt(q0[a]);
    ray.end[a] = floorToInt(q1[a]);
  }
  const int outer = windows.num_levels - 1;
  ray.end_inside = windows.contains(outer, ray.end);
  if (ray.end_inside) return ray;

  double t = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double lo = static_cast<double>(windows.lo[outer][a]);
    const double hi = lo + static_cast<double>(windows.size[outer][a]);
    const double delta = q1[a] - q0[a];
    if (q1[a] >= hi && delta > 0.0) t = std::fmin(t, (hi - q0[a]) / delta);
    if (q1[a] < lo && delta < 0.0) t = std::fmin(t, (lo - q0[a]) / delta);
  }
  t = std::fmax(t, 0.0);
  for (int a = 0; a < 3; ++a) {
    const int lo = windows.lo[outer][a];
    const int hi = lo + static_cast<int>(windows.size[outer][a]) - 1;
    const int v = floorToInt(q0[a] + t * (q1[a] - q0[a]));
    ray.end[a] = v < lo ? lo : (v > hi ? hi : v);
  }
  return ray;
}

// --- A.1 finest-resolution Bresenham ---------------------------------------------------------------

// Steps from ray.origin to ray.end along driving axis K, mapping each fine cell to its owner level by one
// window check per step and visiting (level, fine >> level) when it differs from the previous visit.
// Visits the end cell too when include_end. Returns the owner level of the end cell.
template <int K, class Visitor>
int finestBresenham(const FineWindows& windows, const FineRay& ray, int start_level, bool include_end,
                    Visitor& visit) {
  constexpr int J = (K + 1) % 3;
  constexpr int M = (K + 2) % 3;
  int p[3] = {ray.origin[0], ray.origin[1], ray.origin[2]};
  const int n = std::abs(ray.end[K] - ray.origin[K]);
  const int step_k = ray.end[K] >= ray.origin[K] ? 1 : -1;
  const int step_j = ray.end[J] >= ray.origin[J] ? 1 : -1;
  const int step_m = ray.end[M] >= ray.origin[M] ? 1 : -1;
  const int two_dj = 2 * std::abs(ray.end[J] - ray.origin[J]);
  const int two_dm = 2 * std::abs(ray.end[M] - ray.origin[M]);
  const int two_n = 2 * n;
  // e = 2 i |d| + n - 2 n (m + 1) for the current offset m of a minor axis; m grows when e reaches 0.
  int err_j = -n;
  int err_m = -n;

  int level = start_level;
  int last[3] = {std::numeric_limits<int>::min(), 0, 0};
  auto visitCell = [&]() {
    const int c0 = p[0] >> level;
    const int c1 = p[1] >> level;
    const int c2 = p[2] >> level;
    if (((c0 ^ last[0]) | (c1 ^ last[1]) | (c2 ^ last[2])) != 0) {
      last[0] = c0;
      last[1] = c1;
      last[2] = c2;
      visit(level, grid::Index3(c0, c1, c2));
    }
  };
  auto stepOnce = [&]() {
    p[K] += step_k;
    err_j += two_dj;
    const int adv_j = ~(err_j >> 31);  // all ones when err_j >= 0
    p[J] += step_j & adv_j;
    err_j -= two_n & adv_j;
    err_m += two_dm;
    const int adv_m = ~(err_m >> 31);
    p[M] += step_m & adv_m;
    err_m -= two_n & adv_m;
  };
  auto updateLevel = [&]() {
    if (!windows.contains(level, p)) {
      // Rare: the ray crosses into a coarser window. A fine step moves at most one cell per axis, which the
      // margin between windows absorbs, but loop in case; the end is inside the outer window so this stops.
      do {
        ++level;
      } while (level < windows.num_levels && !windows.contains(level, p));
      last[0] = std::numeric_limits<int>::min();
    }
  };

  if (n == 0) {
    if (include_end) visitCell();
    return level;
  }
  visitCell();
  for (int i = 1; i < n; ++i) {
    stepOnce();
    updateLevel();
    visitCell();
  }
  stepOnce();
  updateLevel();
  if (include_end) visitCell();
  return level;
}

template <class Visitor>
bool castFinestBresenham(const grid::Geometry& geometry, const grid::Point3& origin_m, const grid::Point3& end_m,
                         Visitor& visit, int* end_level, grid::Index3* end_cell) {
  const FineWindows windows(geometry);
  const FineRay ray = fineRayOf(windows, geometry.finestCellInv(), origin_m, end_m);
  const int start_level = windows.ownerOf(ray.origin);
  SCROLLGRID_DCHECK(start_level == 0, "castRay: the origin must lie inside the finest level");
  if (start_level >= windows.num_levels) return false;  // origin outside the grid: nothing to cast

  const int dx = std::abs(ray.end[0] - ray.origin[0]);
  const int dy = std::abs(ray.end[1] - ray.origin[1]);
  const int dz = std::abs(ray.end[2] - ray.origin[2]);
  const bool include_end = !ray.end_inside;
  int level = 0;
  if (dx >= dy && dx >= dz) {
    level = finestBresenham<0>(windows, ray, start_level, include_end, visit);
  } else if (dy >= dz) {
    level = finestBresenham<1>(windows, ray, start_level, include_end, visit);
  } else {
    level = finestBresenham<2>(windows, ray, start_level, include_end, visit);
  }
  if (!ray.end_inside) return false;
  *end_level = level;
  *end_cell = grid::Index3(ray.end[0] >> level, ray.end[1] >> level, ray.end[2] >> level);
  return true;
}

// --- A.2 multiresolution Bresenham -----------------------------------------------------------------

// Integer Bresenham from a to b with the tie rule above, one step at a time, runtime driving axis.
class BresenhamWalk {
 public:
  BresenhamWalk(const int a[3], const int b[3]) {
    int best = 0;
    for (int ax = 0; ax < 3; ++ax) {
      p_[ax] = a[ax];
      step_[ax] = b[ax] >= a[ax] ? 1 : -1;
      delta2_[ax] = 2 * std::abs(b[ax] - a[ax]);
      if (delta2_[ax] > delta2_[best]) best = ax;
    }
    k_ = best;
    n_ = delta2_[k_] / 2;
    err_[0] = err_[1] = err_[2] = -n_;
  }
  const int* cell() const { return p_; }
  int steps() const { return n_; }
  void step() {
    for (int ax = 0; ax < 3; ++ax) {
      if (ax == k_) {
        p_[ax] += step_[ax];
        continue;
      }
      err_[ax] += delta2_[ax];
      if (err_[ax] >= 0) {
        p_[ax] += step_[ax];
        err_[ax] -= 2 * n_;
      }
    }
  }

 private:
  int p_[3];
  int step_[3];
  int delta2_[3];
  int err_[3];
  int k_ = 0;
  int n_ = 0;
};

template <class Visitor>
bool castMultiresBresenham(const grid::Geometry& geometry, const grid::Point3& origin_m, const grid::Point3& end_m,
                           Visitor& visit, int* end_level, grid::Index3* end_cell) {
  const FineWindows fine_windows(geometry);
  const LevelWindows windows(geometry);
  const FineRay ray = fineRayOf(fine_windows, geometry.finestCellInv(), origin_m, end_m);
  int level = fine_windows.ownerOf(ray.origin);
  SCROLLGRID_DCHECK(level == 0, "castRay: the origin must lie inside the finest level");
  if (level >= windows.num_levels) return false;
  const int owner = ray.end_inside ? fine_windows.ownerOf(ray.end) : windows.num_levels;

  int cur[3];
  for (int a = 0; a < 3; ++a) cur[a] = ray.origin[a] >> level;
  for (;;) {
    int target[3];
    for (int a = 0; a < 3; ++a) target[a] = ray.end[a] >> level;
    BresenhamWalk walk(cur, target);
    const int n = walk.steps();
    bool left = false;
    for (int i = 0; i <= n; ++i) {
      const int* c = walk.cell();
      if (!windows.contains(level, c)) {
        // Leaving level l: continue at level l + 1 from the parent of the first cell outside window l
        // (it has a child outside window l, so it is active, and it lies in window l + 1 by the margin).
        for (int a = 0; a < 3; ++a) cur[a] = c[a] >> 1;
        ++level;
        while (level < windows.num_levels && !windows.contains(level, cur)) {
          for (int a = 0; a < 3; ++a) cur[a] >>= 1;
          ++level;
        }
        left = true;
        break;
      }
      if (i == n && level == owner) break;  // the end cell: the caller marks it a hit
      visit(level, grid::Index3(c[0], c[1], c[2]));
      if (i < n) walk.step();
    }
    if (!left || level >= windows.num_levels) break;
  }
  if (!ray.end_inside) return false;
  *end_level = owner;
  *end_cell = grid::Index3(ray.end[0] >> owner, ray.end[1] >> owner, ray.end[2] >> owner);
  return true;
}

// --- A.3 multiresolution voxel traversal -----------------------------------------------------------

// Amanatides-Woo on the segment q(t) = q0 + t (q1 - q0), t in [0, 1], in finest-cell units, at level l
// with cells of 2^l fine cells. Ray parameters of the next boundary are recomputed from the cell index
// (no accumulation). Stops at the end cell, at t = 1, or when the ray leaves the outer window.
template <class Visitor>
bool castMultiresVoxelTraversal(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                const grid::Point3& end_m, Visitor& visit, int* end_level,
                                grid::Index3* end_cell) {
  const FineWindows fine_windows(geometry);
  const LevelWindows windows(geometry);
  const double inv = geometry.finestCellInv();
  const double q0[3] = {origin_m.x() * inv, origin_m.y() * inv, origin_m.z() * inv};
  const double q1[3] = {end_m.x() * inv, end_m.y() * inv, end_m.z() * inv};
  int fine[3];
  int fine_end[3];
  for (int a = 0; a < 3; ++a) {
    fine[a] = floorToInt(q0[a]);
    fine_end[a] = floorToInt(q1[a]);
  }
  int level = fine_windows.ownerOf(fine);
  SCROLLGRID_DCHECK(level == 0, "castRay: the origin must lie inside the finest level");
  if (level >= windows.num_levels) return false;
  const int owner = fine_windows.ownerOf(fine_end);
  const bool end_inside = owner < windows.num_levels;
  int target[3] = {0, 0, 0};
  if (end_inside) {
    for (int a = 0; a < 3; ++a) target[a] = fine_end[a] >> owner;
  }

  int step[3];
  double inv_delta[3];
  for (int a = 0; a < 3; ++a) {
    const double delta = q1[a] - q0[a];
    step[a] = delta > 0.0 ? 1 : (delta < 0.0 ? -1 : 0);
    inv_delta[a] = step[a] != 0 ? 1.0 / delta : 0.0;
  }
  constexpr double kNever = std::numeric_limits<double>::infinity();
  int cell[3];
  for (int a = 0; a < 3; ++a) cell[a] = fine[a] >> level;
  double t_max[3];
  auto boundaryT = [&](int a) {
    if (step[a] == 0) return kNever;
    const double size = static_cast<double>(1 << level);
    const double boundary = static_cast<double>(cell[a] + (step[a] > 0 ? 1 : 0)) * size;
    return (boundary - q0[a]) * inv_delta[a];
  };
  for (int a = 0; a < 3; ++a) t_max[a] = boundaryT(a);

  // Every iteration moves one cell; a segment inside a window of at most 2^21 fine cells crosses fewer
  // than this many boundaries per level, so the cap only guards against a broken invariant.
  const long long max_iterations = 3LL * ((1LL << 21) + 2) * windows.num_levels;
  for (long long it = 0; it < max_iterations; ++it) {
    if (end_inside && level == owner && cell[0] == target[0] && cell[1] == target[1] && cell[2] == target[2]) {
      break;
    }
    visit(level, grid::Index3(cell[0], cell[1], cell[2]));
    int a = t_max[0] <= t_max[1] ? 0 : 1;
    if (t_max[2] < t_max[a]) a = 2;
    if (!(t_max[a] <= 1.0)) break;  // the segment ends in this cell (also catches a zero-length ray)
    cell[a] += step[a];
    if (windows.contains(level, cell)) {
      t_max[a] = boundaryT(a);
      continue;
    }
    // Leaving window l at t_max[a]: the ray enters the parent of the new cell, which has a child outside
    // window l (so it is active) and lies in window l + 1 by the margin.
    do {
      for (int b = 0; b < 3; ++b) cell[b] >>= 1;
      ++level;
    } while (level < windows.num_levels && !windows.contains(level, cell));
    if (level >= windows.num_levels) break;  // left the outer window: a free ray ends here
    for (int b = 0; b < 3; ++b) t_max[b] = boundaryT(b);
  }
  if (!end_inside) return false;
  *end_level = owner;
  *end_cell = grid::Index3(target[0], target[1], target[2]);
  return true;
}

}  // namespace detail

template <class Visitor>
bool castRay(const grid::Geometry& geometry, RayCaster caster, const grid::Point3& origin_m,
             const grid::Point3& end_m, Visitor&& visit, int* end_level, grid::Index3* end_cell) {
  switch (caster) {
    case RayCaster::kMultiresBresenham:
      return detail::castMultiresBresenham(geometry, origin_m, end_m, visit, end_level, end_cell);
    case RayCaster::kMultiresVoxelTraversal:
      return detail::castMultiresVoxelTraversal(geometry, origin_m, end_m, visit, end_level, end_cell);
    case RayCaster::kFinestBresenham:
      break;
  }
  return detail::castFinestBresenham(geometry, origin_m, end_m, visit, end_level, end_cell);
}

}  // namespace scrollgrid::occupancy
