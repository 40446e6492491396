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
  int end[3] = {0, 0, 0};   // the end cell, or the cell where the segment leaves the outer window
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

// floor(v) as an int without a libm call (the baseline x86-64 target has no rounding instruction); values
// beyond +-2^30 fine cells (far outside any window) are clamped first so the conversion stays defined.
inline int floorToInt(double v) {
  constexpr double kLimit = static_cast<double>(1 << 30);
  v = v < -kLimit ? -kLimit : (v > kLimit ? kLimit : v);
  const int t = static_cast<int>(v);  // truncation toward zero
  return t - (static_cast<double>(t) > v ? 1 : 0);
}

// The integer endpoints of the Bresenham casters. An end outside the outer window is replaced by the cell
// where the segment leaves it: the exit point at the exact boundary, floored, then clamped into the window
// on every axis (the clamp moves a coordinate lying on the high face, or rounded just past a face, onto
// the inner side: the clipped end cell is always inside and touches the exit point).
inline FineRay fineRayOf(const grid::Geometry& geometry, const grid::Point3& origin_m,
                         const grid::Point3& end_m) {
  FineRay ray;
  const double inv = geometry.finestCellInv();
  const double q0[3] = {origin_m.x() * inv, origin_m.y() * inv, origin_m.z() * inv};
  const double q1[3] = {end_m.x() * inv, end_m.y() * inv, end_m.z() * inv};
  const int outer = geometry.coarsestLevel();
  int lo[3];
  int hi[3];  // exclusive
  for (int a = 0; a < 3; ++a) {
    ray.origin[a] = floorToInt(q0[a]);
    ray.end[a] = floorToInt(q1[a]);
    lo[a] = geometry.offset(outer)[a] * (1 << outer);
    hi[a] = lo[a] + (geometry.dims()[a] << outer);
  }
  ray.end_inside = ray.end[0] >= lo[0] && ray.end[0] < hi[0] && ray.end[1] >= lo[1] && ray.end[1] < hi[1] &&
                   ray.end[2] >= lo[2] && ray.end[2] < hi[2];
  if (ray.end_inside) return ray;

  double t = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double delta = q1[a] - q0[a];
    if (q1[a] >= hi[a] && delta > 0.0) t = std::fmin(t, (hi[a] - q0[a]) / delta);
    if (q1[a] < lo[a] && delta < 0.0) t = std::fmin(t, (lo[a] - q0[a]) / delta);
  }
  t = std::fmax(t, 0.0);
  for (int a = 0; a < 3; ++a) {
    const int v = floorToInt(q0[a] + t * (q1[a] - q0[a]));
    ray.end[a] = v < lo[a] ? lo[a] : (v > hi[a] - 1 ? hi[a] - 1 : v);
  }
  return ray;
}

// --- A.1 finest-resolution Bresenham ---------------------------------------------------------------

// (x, y, z) from coordinates named by role: driving axis K, then the minor axes (K + 1) % 3, (K + 2) % 3.
template <int K>
grid::Index3 fromRoles(int k, int j, int m) {
  if constexpr (K == 0) {
    return {k, j, m};
  } else if constexpr (K == 1) {
    return {m, k, j};
  } else {
    return {j, m, k};
  }
}

// A minor axis of the Bresenham line in event form: the fine step at which its (mirrored, increasing)
// coordinate next reaches a multiple of the cell size 2^l. With offset m(i) = floor((2 i d + n) / (2 n)),
// the axis reaches offset M at step T(M) = ceil((2 n M - n) / D), D = 2 d. Kept as T and R = T D - (2 n M -
// n) in [0, D); one cell further is M + 2^l, i.e. 2 n 2^l more in the numerator, added without dividing.
struct MinorAxisEvents {
  static constexpr int kNever = 1 << 30;  // beyond any step index, with room to add increments

  int next = kNever;
  int rem = 0;
  int incr_q = 0;  // floor(2 n 2^l / D)
  int incr_r = 0;  // (2 n 2^l) mod D
  int denom = 0;   // D, 0 when the axis does not move

  // The first step at which an axis with |delta| = d (driving length n) has moved by offset >= 1:
  // T(offset) = ceil((2 n offset - n) / (2 d)), kNever when d = 0.
  static int stepReaching(int offset, int d, int n) {
    if (d == 0) return kNever;
    const std::int64_t num = 2 * static_cast<std::int64_t>(n) * offset - n;
    const std::int64_t den = 2 * static_cast<std::int64_t>(d);
    const std::int64_t t = num + den <= 0xffffffffLL
                               ? static_cast<std::uint32_t>(num + den - 1) / static_cast<std::uint32_t>(den)
                               : (num + den - 1) / den;
    return t < kNever ? static_cast<int>(t) : kNever;
  }

  // At mirrored fine coordinate q (q0 at step 0), |delta| = d, driving length n, cells of 2^level.
  void init(int q, int q0, int d, int n, int level) {
    if (d == 0) {
      *this = MinorAxisEvents();
      return;
    }
    const std::int64_t boundary = (static_cast<std::int64_t>(q >> level) + 1) * (std::int64_t{1} << level);
    const std::int64_t num = 2 * static_cast<std::int64_t>(n) * (boundary - q0) - n;  // > 0
    const std::int64_t den = 2 * static_cast<std::int64_t>(d);
    // 32-bit divisions (much faster than 64-bit ones on common cores) whenever the values fit, which they
    // do for any ray shorter than about 2^15 fine cells.
    const std::int64_t t = num + den <= 0xffffffffLL
                               ? static_cast<std::uint32_t>(num + den - 1) / static_cast<std::uint32_t>(den)
                               : (num + den - 1) / den;
    const std::uint32_t delta = static_cast<std::uint32_t>(2 * n) << level;  // < 2^30
    next = static_cast<int>(t);
    rem = static_cast<int>(t * den - num);
    incr_q = static_cast<int>(delta / static_cast<std::uint32_t>(den));
    incr_r = static_cast<int>(delta % static_cast<std::uint32_t>(den));
    denom = static_cast<int>(den);
  }
  // Moves on to the following boundary when `when`. `when` is data: masks, not a branch (compilers turn a
  // conditional here into a jump, which mispredicts on most rays).
  void advanceIf(bool when) {
    const int mask = -static_cast<int>(when);
    const int borrow = (rem - incr_r) >> 31;  // -1 when the remainder wraps
    next += (incr_q - borrow) & mask;
    rem += ((denom & borrow) - incr_r) & mask;
  }
  // Cells twice as large: the increment doubles.
  void doubleCellSize() {
    const int r2 = 2 * incr_r;
    const int carry = static_cast<int>(denom != 0) & static_cast<int>(r2 >= denom);
    incr_q = 2 * incr_q + carry;
    incr_r = r2 - (carry ? denom : 0);
  }
};

// Walks the fine Bresenham line from ray.origin to ray.end along driving axis K and visits the owner
// cell of every step, consecutive repeats collapsed, the end cell only when include_end. Returns the
// owner level of the end cell.
//
// Every decreasing axis is mirrored (q = ~p; since (~p) >> l == ~(p >> l) the mirror commutes with taking
// parents), so all coordinates increase and a window is left exactly when a coordinate reaches its
// exclusive upper limit: one compare per axis. Level 0 is walked step by step (every step is a new cell).
// Coarser levels are walked one cell at a time: the next step at which each axis crosses a multiple of 2^l
// is known exactly (MinorAxisEvents), so the loop runs once per visited cell, not 2^l times, and branches
// only to stop or change level. Windows are left at multiples of 2^l, so leaving one is such an event too.
template <int K, class Visitor>
int finestBresenham(const grid::Geometry& geometry, const FineRay& ray, int start_level, bool include_end,
                    Visitor& visit) {
  constexpr int J = (K + 1) % 3;
  constexpr int M = (K + 2) % 3;
  const int flip_k = ray.end[K] < ray.origin[K] ? -1 : 0;
  const int flip_j = ray.end[J] < ray.origin[J] ? -1 : 0;
  const int flip_m = ray.end[M] < ray.origin[M] ? -1 : 0;
  const int qk0 = ray.origin[K] ^ flip_k;
  const int qj0 = ray.origin[J] ^ flip_j;
  const int qm0 = ray.origin[M] ^ flip_m;
  const int n = (ray.end[K] ^ flip_k) - qk0;
  const int dj = (ray.end[J] ^ flip_j) - qj0;
  const int dm = (ray.end[M] ^ flip_m) - qm0;
  const int num_levels = geometry.numLevels();
  const grid::Index3& dims = geometry.dims();
  // Exclusive upper limit of window `level` along an axis, in mirrored cells of that level.
  auto limit = [&](int level, int axis, int flip) {
    const int o = geometry.offset(level)[axis];
    return flip != 0 ? -o : o + dims[axis];
  };

  int level = start_level;
  // Once per visited cell: inlined (the compiler does not always, and a call per cell costs a fifth).
  auto emit = [&](int ck, int cj, int cm) __attribute__((always_inline)) {
    visit(level, fromRoles<K>(ck ^ flip_k, cj ^ flip_j, cm ^ flip_m));
  };

  int i = 0;
  int qk = qk0;
  int qj = qj0;
  int qm = qm0;
  if (level == 0) {
    if (n == 0) {
      if (include_end) emit(qk, qj, qm);
      return level;
    }
    emit(qk, qj, qm);
    // The step that leaves level 0: along the driving axis direct, along a minor axis the step at which it
    // reaches its limit (divisions, once per ray, off the loop's critical path). The loop then needs no
    // per-step test but its count.
    const int leave = std::min(limit(0, K, flip_k) - qk0,
                               std::min(MinorAxisEvents::stepReaching(limit(0, J, flip_j) - qj0, dj, n),
                                        MinorAxisEvents::stepReaching(limit(0, M, flip_m) - qm0, dm, n)));
    const int last = std::min(leave, n);
    const int two_dj = 2 * dj;
    const int two_dm = 2 * dm;
    const int two_n = 2 * n;
    // e = 2 i d + n - 2 n (m + 1) for the current offset m of a minor axis; m grows when e reaches 0.
    int err_j = -n;
    int err_m = -n;
    auto stepOnce = [&]() {
      ++qk;
      err_j += two_dj;
      const int adv_j = ~(err_j >> 31);  // all ones when err_j >= 0 (masks: the choice is data)
      qj -= adv_j;
      err_j -= two_n & adv_j;
      err_m += two_dm;
      const int adv_m = ~(err_m >> 31);
      qm -= adv_m;
      err_m -= two_n & adv_m;
    };
    for (i = 1; i < last; ++i) {
      stepOnce();
      emit(qk, qj, qm);
    }
    stepOnce();          // step `last`
    if (last < leave) {  // the end, still in level 0
      if (include_end) emit(qk, qj, qm);
      return level;
    }
    level = 1;
  }

  // Coarser levels, from step i at fine position q, whose cell is not in the window of level - 1.
  int ck = qk >> level;
  int cj = qj >> level;
  int cm = qm >> level;
  int xk = limit(level, K, flip_k);
  int xj = limit(level, J, flip_j);
  int xm = limit(level, M, flip_m);
  while (level + 1 < num_levels && ((ck >= xk) | (cj >= xj) | (cm >= xm))) {
    ++level;
    ck >>= 1;
    cj >>= 1;
    cm >>= 1;
    xk = limit(level, K, flip_k);
    xj = limit(level, J, flip_j);
    xm = limit(level, M, flip_m);
  }
  if (i == n) {
    if (include_end) emit(ck, cj, cm);
    return level;
  }
  emit(ck, cj, cm);
  int size_k = 1 << level;
  int next_k = (ck + 1) * size_k - qk0;
  MinorAxisEvents ev_j;
  MinorAxisEvents ev_m;
  ev_j.init(qj, qj0, dj, n, level);
  ev_m.init(qm, qm0, dm, n, level);
  for (;;) {
    // The axes whose boundary comes first (several on a tie) step; compared pairwise so that the selects
    // below do not wait for the minimum.
    const bool ak = (next_k <= ev_j.next) & (next_k <= ev_m.next);
    const bool aj = (ev_j.next <= next_k) & (ev_j.next <= ev_m.next);
    const bool am = (ev_m.next <= next_k) & (ev_m.next <= ev_j.next);
    const int s = std::min(next_k, std::min(ev_j.next, ev_m.next));
    if (s > n) break;
    ck += ak ? 1 : 0;
    cj += aj ? 1 : 0;
    cm += am ? 1 : 0;
    next_k += size_k & -static_cast<int>(ak);  // a mask: a select here may become a mispredicted jump
    ev_j.advanceIf(aj);
    ev_m.advanceIf(am);
    if ((ck == xk) | (cj == xj) | (cm == xm)) [[unlikely]] {
      // Into a coarser window. Along each axis the next boundary of the parent cell is the current next
      // boundary when the cell index is odd, else the one after it.
      do {
        next_k += (ck & 1) == 0 ? size_k : 0;
        ev_j.advanceIf((cj & 1) == 0);
        ev_m.advanceIf((cm & 1) == 0);
        ck >>= 1;
        cj >>= 1;
        cm >>= 1;
        size_k <<= 1;
        ev_j.doubleCellSize();
        ev_m.doubleCellSize();
        ++level;
        xk = limit(level, K, flip_k);
        xj = limit(level, J, flip_j);
        xm = limit(level, M, flip_m);
      } while (level + 1 < num_levels && ((ck >= xk) | (cj >= xj) | (cm >= xm)));
    }
    if (s == n) {
      if (include_end) emit(ck, cj, cm);
      break;
    }
    emit(ck, cj, cm);
  }
  return level;
}

template <class Visitor>
bool castFinestBresenham(const grid::Geometry& geometry, const grid::Point3& origin_m,
                         const grid::Point3& end_m, Visitor& visit, int* end_level, grid::Index3* end_cell) {
  const FineRay ray = fineRayOf(geometry, origin_m, end_m);
  const grid::Index3 origin(ray.origin[0], ray.origin[1], ray.origin[2]);
  int start_level = 0;
  if (!geometry.isInside(0, origin)) [[unlikely]] {
    start_level = geometry.ownerLevel(origin);
    SCROLLGRID_DCHECK(false, "castRay: the origin must lie inside the finest level");
    if (start_level < 0) return false;  // origin outside the grid: nothing to cast
  }
  const int dx = std::abs(ray.end[0] - ray.origin[0]);
  const int dy = std::abs(ray.end[1] - ray.origin[1]);
  const int dz = std::abs(ray.end[2] - ray.origin[2]);
  const bool include_end = !ray.end_inside;
  int level = 0;
  if (dx >= dy && dx >= dz) {
    level = finestBresenham<0>(geometry, ray, start_level, include_end, visit);
  } else if (dy >= dz) {
    level = finestBresenham<1>(geometry, ray, start_level, include_end, visit);
  } else {
    level = finestBresenham<2>(geometry, ray, start_level, include_end, visit);
  }
  if (!ray.end_inside) return false;
  *end_level = level;
  *end_cell = grid::Index3(ray.end[0] >> level, ray.end[1] >> level, ray.end[2] >> level);
  return true;
}

// --- A.2 multiresolution Bresenham -----------------------------------------------------------------

// Integer Bresenham from a to b with the tie rule above, one step at a time. The driving axis needs no
// special case: with |delta| = n its error term advances it on every step.
class BresenhamWalk {
 public:
  BresenhamWalk(const int a[3], const int b[3]) {
    for (int ax = 0; ax < 3; ++ax) {
      p_[ax] = a[ax];
      step_[ax] = b[ax] >= a[ax] ? 1 : -1;
      delta2_[ax] = 2 * std::abs(b[ax] - a[ax]);
    }
    n_ = std::max(delta2_[0], std::max(delta2_[1], delta2_[2])) / 2;
    err_[0] = err_[1] = err_[2] = -n_;
  }
  const int* cell() const { return p_; }
  int steps() const { return n_; }
  void step() {
    for (int ax = 0; ax < 3; ++ax) {
      err_[ax] += delta2_[ax];
      const int adv = ~(err_[ax] >> 31);  // all ones when err >= 0 (a mask: the choice is data)
      p_[ax] += step_[ax] & adv;
      err_[ax] -= (2 * n_) & adv;
    }
  }

 private:
  int p_[3];
  int step_[3];
  int delta2_[3];
  int err_[3];
  int n_ = 0;
};

template <class Visitor>
bool castMultiresBresenham(const grid::Geometry& geometry, const grid::Point3& origin_m,
                           const grid::Point3& end_m, Visitor& visit, int* end_level,
                           grid::Index3* end_cell) {
  const FineWindows fine_windows(geometry);
  const LevelWindows windows(geometry);
  const FineRay ray = fineRayOf(geometry, origin_m, end_m);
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
// with cells of 2^l fine cells. Stops at the end cell, at t = 1, or when the ray leaves the outer window.
// Cells are half-open, as everywhere: a ray running along a face belongs to the cells above it.
template <class Visitor>
bool castMultiresVoxelTraversal(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                const grid::Point3& end_m, Visitor& visit, int* end_level,
                                grid::Index3* end_cell) {
  const LevelWindows windows(geometry);
  const double inv = geometry.finestCellInv();
  const double q0[3] = {origin_m.x() * inv, origin_m.y() * inv, origin_m.z() * inv};
  const double q1[3] = {end_m.x() * inv, end_m.y() * inv, end_m.z() * inv};
  const grid::Index3 fine(floorToInt(q0[0]), floorToInt(q0[1]), floorToInt(q0[2]));
  const grid::Index3 fine_end(floorToInt(q1[0]), floorToInt(q1[1]), floorToInt(q1[2]));
  int level = 0;
  if (!geometry.isInside(0, fine)) [[unlikely]] {
    level = geometry.ownerLevel(fine);
    SCROLLGRID_DCHECK(false, "castRay: the origin must lie inside the finest level");
    if (level < 0) return false;  // origin outside the grid: nothing to cast
  }
  const int owner = geometry.ownerLevel(fine_end);
  const bool end_inside = owner >= 0;
  int target[3] = {0, 0, 0};
  if (end_inside) {
    for (int a = 0; a < 3; ++a) target[a] = fine_end[a] >> owner;
  }

  // All state in scalars (x, y, z): indexing arrays by the chosen axis would put a store-to-load round trip
  // on the loop-carried path. An axis that does not move has its next boundary at kNever, finite so that
  // multiplying it by a 0/1 selector stays finite.
  static constexpr double kNever = 1e300;
  const double dqx = q1[0] - q0[0];
  const double dqy = q1[1] - q0[1];
  const double dqz = q1[2] - q0[2];
  const int sx = dqx > 0.0 ? 1 : (dqx < 0.0 ? -1 : 0);
  const int sy = dqy > 0.0 ? 1 : (dqy < 0.0 ? -1 : 0);
  const int sz = dqz > 0.0 ? 1 : (dqz < 0.0 ? -1 : 0);
  const double ix = sx != 0 ? 1.0 / dqx : 0.0;
  const double iy = sy != 0 ? 1.0 / dqy : 0.0;
  const double iz = sz != 0 ? 1.0 / dqz : 0.0;
  int cx = fine[0] >> level;
  int cy = fine[1] >> level;
  int cz = fine[2] >> level;
  double tx, ty, tz;     // ray parameter of the next boundary per axis
  double dtx, dty, dtz;  // between two boundaries
  // From the cell index, so increments never accumulate across a level change.
  auto boundaryT = [](int c, int step, double size, double q, double inv_d) {
    if (step == 0) return kNever;
    return (static_cast<double>(c + (step > 0 ? 1 : 0)) * size - q) * inv_d;
  };
  auto startLevel = [&]() {
    const double size = static_cast<double>(1 << level);
    tx = boundaryT(cx, sx, size, q0[0], ix);
    ty = boundaryT(cy, sy, size, q0[1], iy);
    tz = boundaryT(cz, sz, size, q0[2], iz);
    dtx = sx != 0 ? size * std::fabs(ix) : kNever;
    dty = sy != 0 ? size * std::fabs(iy) : kNever;
    dtz = sz != 0 ? size * std::fabs(iz) : kNever;
  };
  startLevel();
  unsigned lox = static_cast<unsigned>(windows.lo[level][0]);
  unsigned loy = static_cast<unsigned>(windows.lo[level][1]);
  unsigned loz = static_cast<unsigned>(windows.lo[level][2]);
  const unsigned size_x = windows.size[0];
  const unsigned size_y = windows.size[1];
  const unsigned size_z = windows.size[2];

  // Terminates: every iteration moves one cell along one axis in the direction of travel, so the ray leaves
  // each window after finitely many steps even if t stopped growing (a huge finite delta).
  const int end_level_or_none = end_inside ? owner : -1;
  const int end_x = target[0];
  const int end_y = target[1];
  const int end_z = target[2];
  for (;;) {
    if (((level ^ end_level_or_none) | (cx ^ end_x) | (cy ^ end_y) | (cz ^ end_z)) == 0) break;
    visit(level, grid::Index3(cx, cy, cz));
    // One axis per step, x before y before z on a tie (the cell between is touched at an edge or corner).
    const bool ax = (tx <= ty) & (tx <= tz);
    const bool ay = !ax & (ty <= tz);
    const bool az = !ax & !ay;
    const double t = std::min(tx, std::min(ty, tz));
    if (!(t <= 1.0)) break;            // the segment ends in this cell (also a zero-length ray)
    cx += sx & -static_cast<int>(ax);  // masks, not selects: compilers branch on these, and they are data
    cy += sy & -static_cast<int>(ay);
    cz += sz & -static_cast<int>(az);
    tx += dtx * static_cast<double>(ax);
    ty += dty * static_cast<double>(ay);
    tz += dtz * static_cast<double>(az);
    if (((static_cast<unsigned>(cx) - lox >= size_x) | (static_cast<unsigned>(cy) - loy >= size_y) |
         (static_cast<unsigned>(cz) - loz >= size_z)) == 0) {
      continue;
    }
    // Leaving window l: the ray enters the parent of the new cell, which has a child outside window l (so
    // it is active) and lies in window l + 1 by the margin.
    int c[3] = {cx, cy, cz};
    do {
      for (int b = 0; b < 3; ++b) c[b] >>= 1;
      ++level;
    } while (level < windows.num_levels && !windows.contains(level, c));
    if (level >= windows.num_levels) break;  // left the outer window: a free ray ends here
    cx = c[0];
    cy = c[1];
    cz = c[2];
    lox = static_cast<unsigned>(windows.lo[level][0]);
    loy = static_cast<unsigned>(windows.lo[level][1]);
    loz = static_cast<unsigned>(windows.lo[level][2]);
    startLevel();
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
