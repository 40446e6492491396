#pragma once
// A deliberately simple reference model of the multiresolution scrolling occupancy grid, for tests.
//
// Per level a std::map from world cell coordinates (level-l integers) to the cell value, holding exactly
// the cells of that level's window. No circular buffers and no bit tricks: parents come from floor
// division written out, windows from comparisons. Scrolling applies the rules of
// ../shared/design/INTERPRETATION.md cell by cell:
//   1. new offsets o^l = floor(c0 / 2^l) - d/2 from the new centre fine cell c0;
//   2. the coarsest level keeps the cells still inside its window, entering cells become unknown (128),
//      leaving cells are dropped;
//   3. for l = second coarsest down to 0: every cell leaving level l with a value != 0 goes into its
//      parent at l+1 by max (eq. 3.7) when the parent is inside l+1's new window; otherwise, with
//      ScrollPolicy::kRescue, into the nearest ancestor inside its new window (counted as rescued), with
//      ScrollPolicy::kLiteral it is dropped (counted as a lost obstacle when occupied); values whose
//      region left the outer window are counted as discarded under both policies. Then level l takes
//      its new offset and every entering cell gets eq. 3.6 of its parent at l+1;
//   4. for l = 1..L-1 the cells that the new window of l-1 covers entirely, and the old one did not,
//      become 0.
// Initial state: centre (0, 0, 0), active cells 128, occluded cells 0.

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "scrollgrid/grid/geometry.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::test_support {

using grid::Index3;

// Counters of one scroll, with the meaning of occupancy::ScrollReport's.
struct ModelScrollCounts {
  long long rescued = 0;
  long long lost_obstacles = 0;
  long long discarded = 0;
};

// floor(a / 2^n) by ordinary division and a correction for negative remainders.
int naiveFloorDivPow2(int a, int n);
// The level-(l+n) ancestor of level-l cell v, by naiveFloorDivPow2 per axis.
Index3 naiveAncestor(const Index3& v, int n);
// Eq. 3.6 on exact arithmetic: 255 / 4 + v / 2, rounded up above 128, down below 128; 128 stays.
std::uint8_t naiveCoarseToFine(std::uint8_t v);

class NaiveGridModel {
 public:
  NaiveGridModel(const grid::GridConfig& config, occupancy::ScrollPolicy policy);

  int numLevels() const { return num_levels_; }
  int coarsestLevel() const { return num_levels_ - 1; }
  const Index3& dims() const { return dims_; }
  const Index3& centre() const { return centre_; }
  const Index3& offset(int level) const { return offsets_[static_cast<std::size_t>(level)]; }
  occupancy::ScrollPolicy policy() const { return policy_; }

  // o^l = floor(c0 / 2^l) - d/2.
  Index3 centredOffset(const Index3& c0, int level) const;

  // Window and coverage tests by plain comparisons on the current offsets.
  bool isInside(int level, const Index3& cell) const;
  bool isFullyCovered(int level, const Index3& cell) const;  // all 8 children inside level-1
  bool isActive(int level, const Index3& cell) const {
    return isInside(level, cell) && !isFullyCovered(level, cell);
  }
  // The finest level whose window contains the finest cell v0, or -1 outside the outer window.
  int ownerLevel(const Index3& v0) const;

  // Cell access; the cell must be inside the level's window (aborts otherwise).
  std::uint8_t value(int level, const Index3& cell) const;
  void setValue(int level, const Index3& cell, std::uint8_t value);

  // Re-centres on the finest cell c0, moving the data by the rules above.
  ModelScrollCounts scrollToCentre(const Index3& c0);

  // Visits every cell of the level's window: fn(const Index3& cell, std::uint8_t value).
  template <class Fn>
  void forEachCell(int level, Fn&& fn) const {
    for (const auto& [key, v] : levels_[static_cast<std::size_t>(level)])
      fn(Index3(key[0], key[1], key[2]), v);
  }

 private:
  using Key = std::array<int, 3>;
  using LevelCells = std::map<Key, std::uint8_t>;

  static Key keyOf(const Index3& v) { return {v.x(), v.y(), v.z()}; }
  static bool insideBox(const Index3& offset, const Index3& dims, const Index3& v);
  static bool coveredBy(const Index3& finer_offset, const Index3& dims, const Index3& v);
  template <class Fn>
  void forEachWindowCell(const Index3& offset, Fn&& fn) const;

  int num_levels_ = 1;
  Index3 dims_{4, 4, 4};
  occupancy::ScrollPolicy policy_ = occupancy::ScrollPolicy::kRescue;
  Index3 centre_{0, 0, 0};
  std::vector<Index3> offsets_;
  std::vector<LevelCells> levels_;
};

// Compares every cell of every level (occluded ones too) and every offset of the model with the real
// grid, reading the grid through value(level, cell) at the model's window cells. Empty when they agree,
// else the first max_reports mismatches (level, cell, both values) and the number of mismatching cells.
std::string describeMismatches(const NaiveGridModel& model, const occupancy::OccupancyGrid& grid,
                               int max_reports = 8);

}  // namespace scrollgrid::test_support
