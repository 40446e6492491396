#include "support/raycast_reference.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <tuple>

namespace scrollgrid::test {

bool LevelCell::operator<(const LevelCell& o) const {
  return std::make_tuple(level, cell.x(), cell.y(), cell.z()) <
         std::make_tuple(o.level, o.cell.x(), o.cell.y(), o.cell.z());
}

std::ostream& operator<<(std::ostream& os, const LevelCell& c) {
  return os << "L" << c.level << "(" << c.cell.x() << "," << c.cell.y() << "," << c.cell.z() << ")";
}

std::string toString(const std::vector<LevelCell>& cells) {
  std::ostringstream os;
  os << "[";
  for (std::size_t i = 0; i < cells.size(); ++i) os << (i ? " " : "") << cells[i];
  os << "]";
  return os.str();
}

std::vector<grid::Index3> referenceBresenhamLine(const grid::Index3& a, const grid::Index3& b) {
  int k = 0;
  for (int ax = 1; ax < 3; ++ax) {
    if (std::abs(b[ax] - a[ax]) > std::abs(b[k] - a[k])) k = ax;
  }
  const std::int64_t n = std::abs(b[k] - a[k]);
  std::vector<grid::Index3> cells;
  if (n == 0) {
    cells.push_back(a);
    return cells;
  }
  for (std::int64_t i = 0; i <= n; ++i) {
    grid::Index3 c;
    for (int ax = 0; ax < 3; ++ax) {
      const std::int64_t d = b[ax] - a[ax];
      const std::int64_t mag = (2 * i * std::abs(d) + n) / (2 * n);  // both sides >= 0: truncation is floor
      c[ax] = a[ax] + static_cast<int>(d >= 0 ? mag : -mag);
    }
    cells.push_back(c);
  }
  return cells;
}

std::vector<LevelCell> collapsedOwnerCells(const grid::Geometry& geometry,
                                           const std::vector<grid::Index3>& fine_cells) {
  std::vector<LevelCell> out;
  for (const grid::Index3& f : fine_cells) {
    const int l = geometry.ownerLevel(f);
    const LevelCell c{l, l >= 0 ? grid::parentOf(f, l) : f};
    if (out.empty() || out.back() != c) out.push_back(c);
  }
  return out;
}

bool segmentMeetsBox(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  long double t0 = 0.0L;
  long double t1 = 1.0L;
  for (int ax = 0; ax < 3; ++ax) {
    const long double pa = a[ax];
    const long double d = static_cast<long double>(b[ax]) - pa;
    const long double l = lo[ax];
    const long double h = hi[ax];
    if (d == 0.0L) {
      if (pa < l || pa > h) return false;
      continue;
    }
    long double ta = (l - pa) / d;
    long double tb = (h - pa) / d;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

TouchedOwners referenceTouchedOwners(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                     const grid::Point3& end_m, double tol_cells) {
  const double inv = geometry.finestCellInv();
  const Eigen::Vector3d q0 = origin_m * inv;
  const Eigen::Vector3d q1 = end_m * inv;
  // Only the part of the segment within the outer window grown by two cells can meet a cell of the grid.
  const Eigen::Vector3d lo_w = geometry.fineLo(geometry.coarsestLevel()).cast<double>().array() - 2.0;
  const Eigen::Vector3d hi_w = geometry.fineHi(geometry.coarsestLevel()).cast<double>().array() + 2.0;
  double t_lo = 0.0;
  double t_hi = 1.0;
  for (int ax = 0; ax < 3; ++ax) {
    const double d = q1[ax] - q0[ax];
    if (d == 0.0) continue;
    double ta = (lo_w[ax] - q0[ax]) / d;
    double tb = (hi_w[ax] - q0[ax]) / d;
    if (ta > tb) std::swap(ta, tb);
    t_lo = std::max(t_lo, ta);
    t_hi = std::min(t_hi, tb);
  }
  TouchedOwners out;
  if (t_lo > t_hi) return out;
  const double length = (t_hi - t_lo) * (q1 - q0).norm();
  const long long samples = static_cast<long long>(std::ceil(length / 0.1)) + 1;

  std::set<std::tuple<int, int, int>> candidates;
  grid::Index3 previous(0, 0, 0);
  for (long long s = 0; s <= samples; ++s) {
    const double t = t_lo + (t_hi - t_lo) * static_cast<double>(s) / static_cast<double>(samples);
    const Eigen::Vector3d q = q0 + t * (q1 - q0);
    const grid::Index3 f(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
    if (s > 0 && f == previous) continue;
    previous = f;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) candidates.insert({f.x() + dx, f.y() + dy, f.z() + dz});
  }

  for (const auto& [x, y, z] : candidates) {
    const grid::Index3 f(x, y, z);
    const int l = geometry.ownerLevel(f);
    if (l < 0) continue;
    const Eigen::Vector3d lo = f.cast<double>();
    const Eigen::Vector3d hi = lo + Eigen::Vector3d::Ones();
    const Eigen::Vector3d tol = Eigen::Vector3d::Constant(tol_cells);
    const LevelCell owner{l, grid::parentOf(f, l)};
    if (segmentMeetsBox(q0, q1, lo - tol, hi + tol)) out.may.insert(owner);
    if (segmentMeetsBox(q0, q1, lo + tol, hi - tol)) out.must.insert(owner);
  }
  return out;
}

Eigen::Vector3d referenceOuterExitCells(const grid::Geometry& geometry, const grid::Point3& origin_m,
                                        const grid::Point3& end_m) {
  const double inv = geometry.finestCellInv();
  const Eigen::Vector3d q0 = origin_m * inv;
  const Eigen::Vector3d q1 = end_m * inv;
  const grid::Index3 lo = geometry.fineLo(geometry.coarsestLevel());
  const grid::Index3 hi = geometry.fineHi(geometry.coarsestLevel());
  long double t = 1.0L;
  for (int ax = 0; ax < 3; ++ax) {
    const long double d = static_cast<long double>(q1[ax]) - q0[ax];
    if (q1[ax] >= hi[ax] && d > 0) t = std::min(t, (hi[ax] - static_cast<long double>(q0[ax])) / d);
    if (q1[ax] < lo[ax] && d < 0) t = std::min(t, (lo[ax] - static_cast<long double>(q0[ax])) / d);
  }
  Eigen::Vector3d x;
  for (int ax = 0; ax < 3; ++ax) {
    x[ax] = static_cast<double>(q0[ax] + t * (static_cast<long double>(q1[ax]) - q0[ax]));
  }
  return x;
}

bool cellsTouch(const LevelCell& a, const LevelCell& b) {
  for (int ax = 0; ax < 3; ++ax) {
    const long long alo = static_cast<long long>(a.cell[ax]) << a.level;
    const long long ahi = alo + (1LL << a.level);
    const long long blo = static_cast<long long>(b.cell[ax]) << b.level;
    const long long bhi = blo + (1LL << b.level);
    if (ahi < blo || bhi < alo) return false;
  }
  return true;
}

}  // namespace scrollgrid::test
