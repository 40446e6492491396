#pragma once
// Half-open integer boxes [lo, hi) of cells and iteration over them and over their differences: the
// slabs that leave or enter a window when it scrolls.

#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::grid {

struct Box {
  Index3 lo{0, 0, 0};
  Index3 hi{0, 0, 0};  // exclusive

  bool empty() const { return (hi.array() <= lo.array()).any(); }
  bool contains(const Index3& v) const {
    return (v.array() >= lo.array()).all() && (v.array() < hi.array()).all();
  }
  long long volume() const {
    if (empty()) return 0;
    const Index3 s = hi - lo;
    return static_cast<long long>(s.x()) * s.y() * s.z();
  }
  Box intersect(const Box& o) const { return {lo.cwiseMax(o.lo), hi.cwiseMin(o.hi)}; }
};

// The window of a level with offset o and dimensions d.
inline Box windowBox(const Index3& offset, const Index3& dims) { return {offset, Index3(offset + dims)}; }
// Cells of the coarser level that the finer window (offset, dims) covers entirely: all 8 children inside.
inline Box coveredBox(const Index3& finer_offset, const Index3& dims) {
  const Index3 hi = finer_offset + dims;
  return {Index3((finer_offset.x() + 1) >> 1, (finer_offset.y() + 1) >> 1, (finer_offset.z() + 1) >> 1),
          Index3(hi.x() >> 1, hi.y() >> 1, hi.z() >> 1)};
}

template <class Fn>
void forEachCell(const Box& b, Fn&& fn) {
  for (int x = b.lo.x(); x < b.hi.x(); ++x)
    for (int y = b.lo.y(); y < b.hi.y(); ++y)
      for (int z = b.lo.z(); z < b.hi.z(); ++z) fn(Index3(x, y, z));
}

// Visits each cell of a that is not in b exactly once, as at most three slabs.
template <class Fn>
void forEachCellInDifference(const Box& a, const Box& b, Fn&& fn) {
  if (a.empty()) return;
  const Box i = a.intersect(b);
  if (i.empty()) {
    forEachCell(a, fn);
    return;
  }
  // x outside i, then x inside and y outside, then x, y inside and z outside.
  forEachCell(Box{a.lo, Index3(i.lo.x(), a.hi.y(), a.hi.z())}, fn);
  forEachCell(Box{Index3(i.hi.x(), a.lo.y(), a.lo.z()), a.hi}, fn);
  forEachCell(Box{Index3(i.lo.x(), a.lo.y(), a.lo.z()), Index3(i.hi.x(), i.lo.y(), a.hi.z())}, fn);
  forEachCell(Box{Index3(i.lo.x(), i.hi.y(), a.lo.z()), Index3(i.hi.x(), a.hi.y(), a.hi.z())}, fn);
  forEachCell(Box{Index3(i.lo.x(), i.lo.y(), a.lo.z()), Index3(i.hi.x(), i.hi.y(), i.lo.z())}, fn);
  forEachCell(Box{Index3(i.lo.x(), i.lo.y(), i.hi.z()), Index3(i.hi.x(), i.hi.y(), a.hi.z())}, fn);
}

}  // namespace scrollgrid::grid
