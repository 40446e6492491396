#pragma once
// A distance patch: the distances of the blocks (coarsest cells) a change mask flags, so that a process
// holding a copy of the field before an update brings it up to date by copying only what changed
// (services/edt -> planner, docs/MESSAGES.md). Order: the flagged blocks by increasing mask index
// ((gx * dy + gy) * dz + gz); per block the levels 0..L-1; per level the block's cells inside that
// level's window, x, then y, then z (z fastest). Both sides derive the order from the geometry after
// the update and the mask, so the patch carries values only.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "scrollgrid/edt/map_delta.h"
#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::edt {

// Calls f(level, box_lo, box_hi) for every flagged block and level, in patch order: the block's cells
// of that level inside the level's window, [box_lo, box_hi) (possibly empty). The mask must not be
// full and must match the geometry (dims, coarse offset).
template <class F>
void forEachPatchBox(const grid::Geometry& geometry, const ChangeMask& mask, F&& f) {
  const Index3& d = geometry.dims();
  const int coarsest = geometry.coarsestLevel();
  const std::uint8_t* flags = mask.blocks.data();
  const std::size_t n = mask.blocks.size(), yz = static_cast<std::size_t>(d.y()) * d.z();
  for (std::size_t i = 0; i < n; ++i) {
    if (i + 8 <= n) {  // most blocks are not flagged: skip them eight at a time
      std::uint64_t word;
      std::memcpy(&word, flags + i, sizeof word);
      if (word == 0) {
        i += 7;
        continue;
      }
    }
    if (flags[i] == 0) continue;
    const Index3 g(static_cast<int>(i / yz), static_cast<int>(i / d.z() % d.y()),
                   static_cast<int>(i % d.z()));
    const Index3 block = mask.coarse_offset + g;
    for (int l = 0; l <= coarsest; ++l) {
      const int side = 1 << (coarsest - l);
      const Index3 first = grid::firstChildOf(block, coarsest - l);
      f(l, first.cwiseMax(geometry.offset(l)),
        Index3(first.array() + side).cwiseMin(Index3(geometry.offset(l) + d)));
    }
  }
}

// Calls f(slot, count) for runs of consecutive cells of the patch, in patch order: the cells with
// levelIndex slot .. slot + count - 1 (z runs, split where z wraps).
template <class F>
void forEachPatchRun(const grid::Geometry& geometry, const ChangeMask& mask, F&& f) {
  const int dz = geometry.dims().z();
  forEachPatchBox(geometry, mask, [&](int level, const Index3& lo, const Index3& hi) {
    for (int x = lo.x(); x < hi.x(); ++x)
      for (int y = lo.y(); y < hi.y(); ++y) {
        const std::size_t row = geometry.levelIndex(level, Index3(x, y, 0));
        for (int z = lo.z(); z < hi.z();) {
          const int wz = z & (dz - 1), count = std::min(hi.z() - z, dz - wz);
          f(row + static_cast<std::size_t>(wz), count);
          z += count;
        }
      }
  });
}

// The number of cells in the patch of mask on geometry.
std::size_t patchCellCount(const grid::Geometry& geometry, const ChangeMask& mask);

// True when the mask fits the geometry: not full, its dims and coarse offset those of the geometry.
bool maskMatches(const grid::Geometry& geometry, const ChangeMask& mask);

}  // namespace scrollgrid::edt
