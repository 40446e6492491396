#include "support/naive_grid_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "scrollgrid/base/check.h"

namespace scrollgrid::test_support {

namespace {

constexpr std::uint8_t kUnknownValue = 128;

std::string str(const Index3& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

}  // namespace

int naiveFloorDivPow2(int a, int n) {
  const int b = 1 << n;
  int q = a / b;  // truncates toward zero
  if (a % b != 0 && a < 0) q -= 1;
  return q;
}

Index3 naiveAncestor(const Index3& v, int n) {
  return {naiveFloorDivPow2(v.x(), n), naiveFloorDivPow2(v.y(), n), naiveFloorDivPow2(v.z(), n)};
}

std::uint8_t naiveCoarseToFine(std::uint8_t v) {
  const double exact = 255.0 / 4.0 + static_cast<double>(v) / 2.0;
  if (v > kUnknownValue) return static_cast<std::uint8_t>(std::ceil(exact));
  if (v < kUnknownValue) return static_cast<std::uint8_t>(std::floor(exact));
  return kUnknownValue;
}

NaiveGridModel::NaiveGridModel(const grid::GridConfig& config, occupancy::ScrollPolicy policy)
    : num_levels_(config.num_levels), dims_(config.dims_cells), policy_(policy) {
  SCROLLGRID_CHECK(num_levels_ >= 1, "the model needs at least one level");
  offsets_.resize(static_cast<std::size_t>(num_levels_));
  levels_.resize(static_cast<std::size_t>(num_levels_));
  for (int l = 0; l < num_levels_; ++l) offsets_[static_cast<std::size_t>(l)] = centredOffset(centre_, l);
  for (int l = 0; l < num_levels_; ++l) {
    LevelCells& cells = levels_[static_cast<std::size_t>(l)];
    forEachWindowCell(offset(l), [&](const Index3& v) {
      cells.emplace_hint(cells.end(), keyOf(v), isFullyCovered(l, v) ? std::uint8_t{0} : kUnknownValue);
    });
  }
}

Index3 NaiveGridModel::centredOffset(const Index3& c0, int level) const {
  return naiveAncestor(c0, level) - Index3(dims_.x() / 2, dims_.y() / 2, dims_.z() / 2);
}

bool NaiveGridModel::insideBox(const Index3& offset, const Index3& dims, const Index3& v) {
  for (int a = 0; a < 3; ++a) {
    if (v[a] < offset[a] || v[a] >= offset[a] + dims[a]) return false;
  }
  return true;
}

bool NaiveGridModel::coveredBy(const Index3& finer_offset, const Index3& dims, const Index3& v) {
  // The children of v span 2v .. 2v + 1 on every axis.
  for (int dx = 0; dx < 2; ++dx) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dz = 0; dz < 2; ++dz) {
        const Index3 child(2 * v.x() + dx, 2 * v.y() + dy, 2 * v.z() + dz);
        if (!insideBox(finer_offset, dims, child)) return false;
      }
    }
  }
  return true;
}

template <class Fn>
void NaiveGridModel::forEachWindowCell(const Index3& offset, Fn&& fn) const {
  for (int x = offset.x(); x < offset.x() + dims_.x(); ++x) {
    for (int y = offset.y(); y < offset.y() + dims_.y(); ++y) {
      for (int z = offset.z(); z < offset.z() + dims_.z(); ++z) fn(Index3(x, y, z));
    }
  }
}

bool NaiveGridModel::isInside(int level, const Index3& cell) const {
  if (level < 0 || level >= num_levels_) return false;
  return insideBox(offset(level), dims_, cell);
}

bool NaiveGridModel::isFullyCovered(int level, const Index3& cell) const {
  if (level <= 0 || level >= num_levels_) return false;
  return coveredBy(offset(level - 1), dims_, cell);
}

int NaiveGridModel::ownerLevel(const Index3& v0) const {
  for (int l = 0; l < num_levels_; ++l) {
    if (isInside(l, naiveAncestor(v0, l))) return l;
  }
  return -1;
}

std::uint8_t NaiveGridModel::value(int level, const Index3& cell) const {
  SCROLLGRID_CHECK(isInside(level, cell), "NaiveGridModel::value outside the level's window");
  return levels_[static_cast<std::size_t>(level)].at(keyOf(cell));
}

void NaiveGridModel::setValue(int level, const Index3& cell, std::uint8_t value) {
  SCROLLGRID_CHECK(isInside(level, cell), "NaiveGridModel::setValue outside the level's window");
  levels_[static_cast<std::size_t>(level)].at(keyOf(cell)) = value;
}

ModelScrollCounts NaiveGridModel::scrollToCentre(const Index3& c0) {
  ModelScrollCounts counts;
  const int top = coarsestLevel();
  const std::vector<Index3> old_offsets = offsets_;
  std::vector<Index3> new_offsets(static_cast<std::size_t>(num_levels_));
  for (int l = 0; l < num_levels_; ++l) new_offsets[static_cast<std::size_t>(l)] = centredOffset(c0, l);
  auto inside_new = [&](int l, const Index3& v) {
    return insideBox(new_offsets[static_cast<std::size_t>(l)], dims_, v);
  };

  // The coarsest level: keep what stays, entering cells unknown, leaving cells dropped.
  {
    const LevelCells& old_cells = levels_[static_cast<std::size_t>(top)];
    LevelCells next;
    forEachWindowCell(new_offsets[static_cast<std::size_t>(top)], [&](const Index3& v) {
      const auto it = old_cells.find(keyOf(v));
      // Window cells come in increasing key order: append at the end.
      next.emplace_hint(next.end(), keyOf(v), it != old_cells.end() ? it->second : kUnknownValue);
    });
    levels_[static_cast<std::size_t>(top)] = std::move(next);
  }

  for (int l = top - 1; l >= 0; --l) {
    LevelCells& coarser = levels_[static_cast<std::size_t>(l + 1)];  // already on its new window
    const LevelCells& old_cells = levels_[static_cast<std::size_t>(l)];

    // Fine-to-coarse (eq. 3.7) for the cells leaving level l.
    for (const auto& [key, val] : old_cells) {
      const Index3 v(key[0], key[1], key[2]);
      if (inside_new(l, v) || val == 0) continue;
      const Index3 parent = naiveAncestor(v, 1);
      if (inside_new(l + 1, parent)) {
        std::uint8_t& p = coarser.at(keyOf(parent));
        p = std::max(p, val);
        continue;
      }
      if (!inside_new(top, naiveAncestor(v, top - l))) {
        ++counts.discarded;  // the region left the outer window
        continue;
      }
      if (policy_ == occupancy::ScrollPolicy::kRescue) {
        bool sent = false;
        for (int k = l + 2; k <= top && !sent; ++k) {
          const Index3 a = naiveAncestor(v, k - l);
          if (inside_new(k, a)) {
            std::uint8_t& p = levels_[static_cast<std::size_t>(k)].at(keyOf(a));
            p = std::max(p, val);
            sent = true;
          }
        }
        SCROLLGRID_CHECK(sent, "an ancestor inside the outer window must exist");
        ++counts.rescued;
      } else if (val > kUnknownValue) {
        ++counts.lost_obstacles;
      }
    }

    // New offset, then coarse-to-fine (eq. 3.6) for the cells entering level l.
    LevelCells next;
    forEachWindowCell(new_offsets[static_cast<std::size_t>(l)], [&](const Index3& v) {
      const auto it = old_cells.find(keyOf(v));
      const std::uint8_t value =
          it != old_cells.end() ? it->second : naiveCoarseToFine(coarser.at(keyOf(naiveAncestor(v, 1))));
      next.emplace_hint(next.end(), keyOf(v), value);
    });
    levels_[static_cast<std::size_t>(l)] = std::move(next);
  }

  offsets_ = new_offsets;
  centre_ = c0;

  // Clearing: coarse cells that the new finer window covers entirely and the old one did not.
  for (int l = 1; l <= top; ++l) {
    const Index3& new_finer = new_offsets[static_cast<std::size_t>(l - 1)];
    const Index3& old_finer = old_offsets[static_cast<std::size_t>(l - 1)];
    for (auto& [key, val] : levels_[static_cast<std::size_t>(l)]) {
      const Index3 v(key[0], key[1], key[2]);
      if (coveredBy(new_finer, dims_, v) && !coveredBy(old_finer, dims_, v)) val = 0;
    }
  }
  return counts;
}

std::string describeMismatches(const NaiveGridModel& model, const occupancy::OccupancyGrid& grid,
                               int max_reports) {
  std::ostringstream out;
  const grid::Geometry& g = grid.geometry();
  if (g.numLevels() != model.numLevels() || g.dims() != model.dims()) {
    out << "configuration differs: grid " << g.numLevels() << " levels dims " << str(g.dims()) << ", model "
        << model.numLevels() << " levels dims " << str(model.dims()) << "\n";
    return out.str();
  }
  if (g.centreCell() != model.centre()) {
    out << "centre differs: grid " << str(g.centreCell()) << " model " << str(model.centre()) << "\n";
  }
  bool offsets_differ = false;
  for (int l = 0; l < model.numLevels(); ++l) {
    if (g.offset(l) != model.offset(l)) {
      out << "level " << l << " offset differs: grid " << str(g.offset(l)) << " model "
          << str(model.offset(l)) << "\n";
      offsets_differ = true;
    }
  }
  if (offsets_differ) return out.str();  // cell values would be read at other cells

  long long mismatches = 0;
  for (int l = 0; l < model.numLevels(); ++l) {
    model.forEachCell(l, [&](const Index3& v, std::uint8_t expected) {
      const std::uint8_t actual = grid.value(l, v);
      if (actual == expected) return;
      if (mismatches < max_reports) {
        out << "level " << l << " cell " << str(v)
            << (model.isFullyCovered(l, v) ? " (occluded)" : " (active)") << ": grid "
            << static_cast<int>(actual) << " model " << static_cast<int>(expected) << "\n";
      }
      ++mismatches;
    });
  }
  if (mismatches > 0) out << mismatches << " mismatching cells in all\n";
  return out.str();
}

}  // namespace scrollgrid::test_support
