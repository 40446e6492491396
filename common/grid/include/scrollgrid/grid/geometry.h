#pragma once
// Geometry of the multiresolution scrolling grid (thesis sec. 3.1, eq. 3.1-3.5).
//
// L levels, level 0 finest, cell size r_l = r0 * 2^l. Every level has the same dimensions d (powers of
// two, z may differ from x and y) and is a 3D circular buffer stored in one 1D array. The offset o^l is
// the world index, in level-l cells, of the window's lowest corner: level l holds the cells v with
// o^l <= v < o^l + d. All levels are centred from the same finest cell c0 of the robot:
// o^l = (c0 >> l) - d/2, so window l always nests inside window l+1.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::grid {

using Index3 = Eigen::Vector3i;  // integer world coordinate of a cell, at some level
using Point3 = Eigen::Vector3d;  // world position in metres

inline constexpr int kMaxLevels = 8;
inline constexpr int kMinDimCells = 4;
inline constexpr int kMaxDimCells = 1024;

struct GridConfig {
  int num_levels = 3;
  Index3 dims_cells{64, 64, 32};  // per level, each a power of two in [4, 1024]
  double finest_cell_m = 0.15;

  // Empty when valid, else the first reason it is not.
  std::string invalidReason() const;
  Status validate() const;
};

// Floor division by 2^n and its inverse on world coordinates: arithmetic shifts, defined on negative
// values in C++20 (eq. 3.4).
inline int parentCoord(int v, int n = 1) { return v >> n; }
inline Index3 parentOf(const Index3& v, int n = 1) { return {v.x() >> n, v.y() >> n, v.z() >> n}; }
// The child of v with the lowest coordinates, n levels finer; its 2^n-cube of descendants follows.
inline Index3 firstChildOf(const Index3& v, int n = 1) {
  return {v.x() * (1 << n), v.y() * (1 << n), v.z() * (1 << n)};
}

// The finest cell containing p: floor(p / r0). Every level derives from this, never from floor(p / r_l).
// Precondition: |p / r0| < 2^31 per axis (callers range-check input first; the ray casters clamp).
inline Index3 fineCellOf(const Point3& p_m, double finest_cell_inv) {
  return {static_cast<int>(std::floor(p_m.x() * finest_cell_inv)),
          static_cast<int>(std::floor(p_m.y() * finest_cell_inv)),
          static_cast<int>(std::floor(p_m.z() * finest_cell_inv))};
}

// Offsets of all levels centred on the finest cell c0: o^l = (c0 >> l) - d/2.
using LevelOffsets = std::array<Index3, kMaxLevels>;

class Geometry {
 public:
  // Validates the configuration; the grid is centred on the fine cell (0, 0, 0).
  static Result<Geometry> create(const GridConfig& config);

  const GridConfig& config() const { return config_; }
  int numLevels() const { return config_.num_levels; }
  const Index3& dims() const { return config_.dims_cells; }
  std::size_t cellsPerLevel() const { return cells_per_level_; }
  std::size_t totalCells() const { return cells_per_level_ * static_cast<std::size_t>(numLevels()); }
  int coarsestLevel() const { return numLevels() - 1; }
  double finestCellM() const { return config_.finest_cell_m; }
  double finestCellInv() const { return finest_cell_inv_; }
  double cellSizeM(int level) const { return config_.finest_cell_m * static_cast<double>(1 << level); }

  // --- centring ---
  const Index3& centreCell() const { return c0_; }  // finest cell of the robot
  const Index3& offset(int level) const { return offsets_[level]; }
  const LevelOffsets& offsets() const { return offsets_; }
  LevelOffsets offsetsFor(const Index3& c0) const;
  // Partial offset b = (c0 >> l) & 1 of level l inside level l+1 (margins d/2 + b below, d/2 - b above).
  Index3 partialOffset(int level) const;
  // Re-centres on c0 (offsets only; moving the data is the grid's business).
  void setCentre(const Index3& c0);

  // --- circular-buffer indexing (eq. 3.2, 3.3): the same for every level ---
  std::size_t wrapIndex(const Index3& v) const {
    return (static_cast<std::size_t>(v.x() & mask_.x()) << shift_x_) |
           (static_cast<std::size_t>(v.y() & mask_.y()) << shift_y_) |
           static_cast<std::size_t>(v.z() & mask_.z());
  }
  // Index of (level, v) in an array holding all levels one after the other.
  std::size_t levelIndex(int level, const Index3& v) const {
    return static_cast<std::size_t>(level) * cells_per_level_ + wrapIndex(v);
  }

  // --- inside tests (eq. 3.5) ---
  bool isInside(int level, const Index3& v) const {
    const Index3& o = offsets_[level];
    return ((v.x() - o.x()) & ~mask_.x()) == 0 && ((v.y() - o.y()) & ~mask_.y()) == 0 &&
           ((v.z() - o.z()) & ~mask_.z()) == 0;
  }
  // All 2x2x2 children of level-l cell v lie inside level l-1 (false at level 0).
  bool isFullyCovered(int level, const Index3& v) const {
    if (level == 0) return false;
    const Index3 c = firstChildOf(v);
    return isInside(level - 1, c) && isInside(level - 1, Index3(c.array() + 1));
  }
  // Inside its window and not entirely covered by the finer window. A partly covered cell is active.
  bool isActive(int level, const Index3& v) const { return isInside(level, v) && !isFullyCovered(level, v); }

  // The finest level containing the finest cell v0 (its owner), or -1 outside the outer window.
  int ownerLevel(const Index3& v0) const {
    for (int l = 0; l < numLevels(); ++l) {
      if (isInside(l, parentOf(v0, l))) return l;
    }
    return -1;
  }
  // The finest level containing the world point p, or -1 outside the outer window.
  int ownerLevelOf(const Point3& p_m) const { return ownerLevel(fineCellOf(p_m, finest_cell_inv_)); }

  // Window of level l in finest-cell coordinates: [lo, hi) per axis.
  Index3 fineLo(int level) const { return firstChildOf(offsets_[level], level); }
  Index3 fineHi(int level) const { return firstChildOf(Index3(offsets_[level] + dims()), level); }
  // Outer window in metres: [lo, hi) per axis.
  Point3 outerLoM() const { return fineLo(coarsestLevel()).cast<double>() * finestCellM(); }
  Point3 outerHiM() const { return fineHi(coarsestLevel()).cast<double>() * finestCellM(); }

  // Centre of cell v of level l, in metres.
  Point3 cellCentreM(int level, const Index3& v) const {
    return (v.cast<double>().array() + 0.5).matrix() * cellSizeM(level);
  }
  Index3 cellOf(int level, const Point3& p_m) const {
    return parentOf(fineCellOf(p_m, finest_cell_inv_), level);
  }

  // World coordinate of the cell stored at grid coordinate g (0 <= g < d) of level l, g = v - o^l.
  Index3 cellAtGrid(int level, const Index3& g) const { return g + offsets_[level]; }

 private:
  Geometry() = default;

  GridConfig config_;
  Index3 mask_{0, 0, 0};
  int shift_x_ = 0;
  int shift_y_ = 0;
  std::size_t cells_per_level_ = 0;
  double finest_cell_inv_ = 0.0;
  Index3 c0_{0, 0, 0};
  LevelOffsets offsets_{};
};

}  // namespace scrollgrid::grid
