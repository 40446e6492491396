#include "scrollgrid/edt/map_delta.h"

#include "scrollgrid/base/check.h"

namespace scrollgrid::edt {

void MapDelta::addScroll(const occupancy::ScrollReport& report) {
  if (report.moved()) scrolls.push_back({report.old_offsets, report.new_offsets});
  changes.insert(changes.end(), report.state_changes.begin(), report.state_changes.end());
}

void MapDelta::addUpdate(const occupancy::UpdateReport& report) { addChanges(report.flipped); }

void MapDelta::addChanges(std::span<const occupancy::CellChange> changes_in) {
  changes.insert(changes.end(), changes_in.begin(), changes_in.end());
}

void MapDelta::clear() {
  scrolls.clear();
  changes.clear();
}

bool ChangeMask::covers(int level, const Index3& cell) const {
  if (full) return true;
  const Index3 block = grid::parentOf(cell, coarsest_level - level);
  const Index3 g = block - coarse_offset;
  if ((g.array() < 0).any() || (g.array() >= dims_cells.array()).any()) return false;
  return blocks[(static_cast<std::size_t>(g.x()) * dims_cells.y() + g.y()) * dims_cells.z() + g.z()] != 0;
}

std::size_t ChangeMask::changedBlocks() const {
  std::size_t n = 0;
  for (std::uint8_t b : blocks) n += b != 0;
  return n;
}

std::vector<std::uint8_t> ChangeMask::columns() const {
  std::vector<std::uint8_t> cols(static_cast<std::size_t>(dims_cells.x()) * dims_cells.y(), full ? 1 : 0);
  if (full) return cols;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (blocks[i]) cols[i / dims_cells.z()] = 1;
  }
  return cols;
}

void ChangeMask::merge(const ChangeMask& earlier) {
  SCROLLGRID_CHECK(
      earlier.full || (earlier.blocks.size() == static_cast<std::size_t>(earlier.dims_cells.prod()) &&
                       earlier.coarsest_level == coarsest_level),
      "ChangeMask::merge: the earlier mask's geometry does not match");
  SCROLLGRID_CHECK(full || blocks.size() == static_cast<std::size_t>(dims_cells.prod()),
                   "ChangeMask::merge: the mask has no geometry");
  if (full) return;
  if (earlier.full) {
    full = true;
    blocks.assign(blocks.size(), 1);
    return;
  }
  const Index3& d = earlier.dims_cells;
  for (int x = 0; x < d.x(); ++x) {
    for (int y = 0; y < d.y(); ++y) {
      for (int z = 0; z < d.z(); ++z) {
        const std::size_t i = (static_cast<std::size_t>(x) * d.y() + y) * d.z() + z;
        if (!earlier.blocks[i]) continue;
        const Index3 g = Index3(x, y, z) + earlier.coarse_offset - coarse_offset;
        if ((g.array() < 0).any() || (g.array() >= dims_cells.array()).any()) continue;
        blocks[(static_cast<std::size_t>(g.x()) * dims_cells.y() + g.y()) * dims_cells.z() + g.z()] = 1;
      }
    }
  }
}

}  // namespace scrollgrid::edt
