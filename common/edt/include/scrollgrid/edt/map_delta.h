#pragma once
// The EDT's input seam (docs/ARCHITECTURE.md): a map delta is the scroll of each level plus the cells
// whose occupancy state flipped, since the EDT last ran. It may coalesce several occupancy updates and
// scrolls, from this process or decoded from a message; it is plain data.

#include <cstdint>
#include <span>
#include <vector>

#include "scrollgrid/grid/geometry.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::edt {

using grid::Index3;
using grid::Point3;

// One scroll: the offsets of all levels before and after.
struct ScrollStep {
  grid::LevelOffsets old_offsets{};
  grid::LevelOffsets new_offsets{};
};

struct MapDelta {
  std::vector<ScrollStep> scrolls;             // in the order they happened
  std::vector<occupancy::CellChange> changes;  // flips and scroll state changes, any order, repeats allowed

  // Appends a scroll and its fine-to-coarse state changes.
  void addScroll(const occupancy::ScrollReport& report);
  // Appends the flipped cells of an occupancy update.
  void addUpdate(const occupancy::UpdateReport& report);
  void addChanges(std::span<const occupancy::CellChange> changes_in);
  void clear();
  bool empty() const { return scrolls.empty() && changes.empty(); }
};

// Which parts of the distance field changed in the last update, at the granularity of coarsest-level
// cells ("blocks"): a block is the coarsest cell and every finer cell inside it. A consumer copies the
// cells of the flagged blocks (all levels) and nothing else. Plain data, for a message.
struct ChangeMask {
  bool full = false;  // everything may have changed (first update, resynchronisation)
  int coarsest_level = 0;
  Index3 dims_cells{0, 0, 0};     // of one level
  Index3 coarse_offset{0, 0, 0};  // offset of the coarsest level when the mask was made
  // One byte per coarsest cell in grid order (gx * dy + gy) * dz + gz, g = V - coarse_offset; 1 = changed.
  std::vector<std::uint8_t> blocks;

  // True when the block containing (level, cell) is flagged (or the mask is full).
  bool covers(int level, const Index3& cell) const;
  std::size_t changedBlocks() const;
  // Coarse columns (X, Y) holding a changed block: dims x * y bytes, index gx * dy + gy.
  std::vector<std::uint8_t> columns() const;
  // Also flags what `earlier` flags (a mask of an update before this one, possibly before a scroll: its
  // blocks that left this mask's window are dropped, they are no longer in the field). Both masks need
  // their geometry (coarsest_level, dims_cells, coarse_offset); a full one makes the result full.
  void merge(const ChangeMask& earlier);
};

}  // namespace scrollgrid::edt
