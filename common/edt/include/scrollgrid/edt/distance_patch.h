#pragma once
// A distance patch: the distances of the blocks (coarsest cells) a change mask flags, so that a process
// holding a copy of the field before an update brings it up to date by copying only what changed
// (services/edt -> planner, docs/MESSAGES.md). Order: the flagged blocks by increasing mask index
// ((gx * dy + gy) * dz + gz); per block the levels 0..L-1; per level the block's cells inside that
// level's window, x, then y, then z (z fastest). Both sides derive the order from the geometry after
// the update and the mask, so the patch carries values only.

#include <cstddef>

#include "scrollgrid/edt/map_delta.h"
#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::edt {

// Calls f(level, cell) for every cell of the patch, in patch order. The mask must not be full and
// must match the geometry (dims, coarse offset).
template <class F>
void forEachPatchCell(const grid::Geometry& geometry, const ChangeMask& mask, F&& f) {
  const Index3& d = geometry.dims();
  const int coarsest = geometry.coarsestLevel();
  for (int gx = 0; gx < d.x(); ++gx)
    for (int gy = 0; gy < d.y(); ++gy)
      for (int gz = 0; gz < d.z(); ++gz) {
        if (mask.blocks[(static_cast<std::size_t>(gx) * d.y() + gy) * d.z() + gz] == 0) continue;
        const Index3 block = mask.coarse_offset + Index3(gx, gy, gz);
        for (int l = 0; l <= coarsest; ++l) {
          const int n = 1 << (coarsest - l);
          const Index3 first = grid::firstChildOf(block, coarsest - l);
          const Index3 lo = first.cwiseMax(geometry.offset(l));
          const Index3 hi = Index3(first.array() + n).cwiseMin(Index3(geometry.offset(l) + d));
          for (int x = lo.x(); x < hi.x(); ++x)
            for (int y = lo.y(); y < hi.y(); ++y)
              for (int z = lo.z(); z < hi.z(); ++z) f(l, Index3(x, y, z));
        }
      }
}

// The number of cells in the patch of mask on geometry.
std::size_t patchCellCount(const grid::Geometry& geometry, const ChangeMask& mask);

// True when the mask fits the geometry: not full, its dims and coarse offset those of the geometry.
bool maskMatches(const grid::Geometry& geometry, const ChangeMask& mask);

}  // namespace scrollgrid::edt
