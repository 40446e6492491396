// Scrolling of the multiresolution occupancy grid (thesis sec. 3.3, Algorithm 1) against the naive
// reference model of tests/support, and the grid invariants after every scroll.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/grid/geometry.h"
#include "scrollgrid/occupancy/log_odds.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "support/naive_grid_model.h"

namespace scrollgrid::occupancy {
namespace {

using test_support::ModelScrollCounts;
using test_support::naiveAncestor;
using test_support::naiveCoarseToFine;
using test_support::NaiveGridModel;

constexpr double kFinestCellM = 0.15;

std::string str(const Index3& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

const char* policyName(ScrollPolicy p) { return p == ScrollPolicy::kRescue ? "Rescue" : "Literal"; }

struct ScrollCase {
  Index3 dims;
  int levels;
  ScrollPolicy policy;
  int scrolls;  // length of random walks
};

std::string caseName(const ::testing::TestParamInfo<ScrollCase>& info) {
  const ScrollCase& c = info.param;
  std::ostringstream s;
  s << "d" << c.dims.x() << "x" << c.dims.y() << "x" << c.dims.z() << "_L" << c.levels << "_"
    << policyName(c.policy);
  return s.str();
}

OccupancyGrid makeGrid(const Index3& dims, int levels, ScrollPolicy policy) {
  OccupancyGridOptions options = OccupancyGridOptions::multires(dims, levels, kFinestCellM);
  options.scroll_policy = policy;
  Result<OccupancyGrid> grid = OccupancyGrid::create(options);
  SCROLLGRID_CHECK(grid.isOk(), grid.status().message().c_str());
  return std::move(grid).value();
}

grid::GridConfig configOf(const Index3& dims, int levels) {
  grid::GridConfig c;
  c.num_levels = levels;
  c.dims_cells = dims;
  c.finest_cell_m = kFinestCellM;
  return c;
}

// Log-odds values across 0..255, many occupied and many free, some unknown and extremes.
std::uint8_t randomValue(std::mt19937& rng) {
  const int kind = std::uniform_int_distribution<int>(0, 99)(rng);
  if (kind < 40) return static_cast<std::uint8_t>(std::uniform_int_distribution<int>(129, 255)(rng));
  if (kind < 80) return static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, 127)(rng));
  if (kind < 88) return 128;
  static constexpr std::uint8_t kEdges[] = {0, 1, 127, 129, 130, 254, 255};
  return kEdges[std::uniform_int_distribution<int>(0, 6)(rng)];
}

// Writes random values into random active cells of every level, in the grid and the model alike.
::testing::AssertionResult writeRandomCells(OccupancyGrid& sut, NaiveGridModel& model, std::mt19937& rng,
                                            int count) {
  const Index3 d = model.dims();
  for (int i = 0; i < count; ++i) {
    const int level = std::uniform_int_distribution<int>(0, model.numLevels() - 1)(rng);
    const Index3 g(std::uniform_int_distribution<int>(0, d.x() - 1)(rng),
                   std::uniform_int_distribution<int>(0, d.y() - 1)(rng),
                   std::uniform_int_distribution<int>(0, d.z() - 1)(rng));
    const Index3 cell = model.offset(level) + g;
    if (!model.isActive(level, cell)) continue;
    const std::uint8_t v = randomValue(rng);
    const Status s = sut.setValue(level, cell, v);
    if (!s) {
      return ::testing::AssertionFailure()
             << "setValue rejected active level " << level << " cell " << str(cell) << ": " << s.message();
    }
    model.setValue(level, cell, v);
  }
  return ::testing::AssertionSuccess();
}

// Fine cells to check ownership and obstacle preservation on: all of the outer window when it is small,
// else a random sample of it and of a margin around it.
std::vector<Index3> fineCellsToCheck(const NaiveGridModel& model, std::mt19937& rng) {
  const int top = model.coarsestLevel();
  const Index3 lo = model.offset(top) * (1 << top);
  const Index3 span = model.dims() * (1 << top);
  std::vector<Index3> cells;
  const long long volume = static_cast<long long>(span.x()) * span.y() * span.z();
  if (volume <= 8192) {
    cells.reserve(static_cast<std::size_t>(volume));
    for (int x = 0; x < span.x(); ++x)
      for (int y = 0; y < span.y(); ++y)
        for (int z = 0; z < span.z(); ++z) cells.emplace_back(lo + Index3(x, y, z));
  } else {
    cells.reserve(2048);
    for (int i = 0; i < 2048; ++i) {
      cells.emplace_back(lo.x() + std::uniform_int_distribution<int>(0, span.x() - 1)(rng),
                         lo.y() + std::uniform_int_distribution<int>(0, span.y() - 1)(rng),
                         lo.z() + std::uniform_int_distribution<int>(0, span.z() - 1)(rng));
    }
  }
  // A margin: cells just outside every face of the outer window, and its corners.
  for (int a = 0; a < 3; ++a) {
    Index3 below = lo + span / 2;
    Index3 above = below;
    below[a] = lo[a] - 1;
    above[a] = lo[a] + span[a];
    cells.push_back(below);
    cells.push_back(above);
  }
  cells.emplace_back(lo - Index3::Ones());
  cells.emplace_back(lo + span);
  return cells;
}

// Fine cells whose owner is occupied, among the given ones (read from the grid, which has just been
// compared with the model cell by cell).
std::vector<Index3> occupiedFineCells(const OccupancyGrid& sut, const std::vector<Index3>& fine_cells) {
  std::vector<Index3> out;
  for (const Index3& v0 : fine_cells) {
    Index3 cell(0, 0, 0);
    const int l = sut.ownerOf(v0, &cell);
    if (l >= 0 && sut.state(l, cell) == CellState::kOccupied) out.push_back(v0);
  }
  return out;
}

// Window structure, ownership and occluded cells of the real grid.
::testing::AssertionResult checkInvariants(const OccupancyGrid& sut, const NaiveGridModel& model,
                                           const std::vector<Index3>& fine_cells) {
  const grid::Geometry& g = sut.geometry();
  for (int l = 0; l < model.numLevels(); ++l) {
    bool failed = false;
    std::ostringstream why;
    model.forEachCell(l, [&](const Index3& v, std::uint8_t) {
      if (failed) return;
      if (!g.isInside(l, v)) {
        why << "geometry says level " << l << " cell " << str(v) << " is outside its window";
        failed = true;
      } else if (g.isFullyCovered(l, v) != model.isFullyCovered(l, v) ||
                 g.isActive(l, v) != model.isActive(l, v)) {
        why << "level " << l << " cell " << str(v) << ": geometry active " << g.isActive(l, v)
            << " model active " << model.isActive(l, v);
        failed = true;
      } else if (model.isFullyCovered(l, v) && sut.value(l, v) != kOccludedValue) {
        why << "occluded level " << l << " cell " << str(v) << " holds " << static_cast<int>(sut.value(l, v))
            << ", expected 0";
        failed = true;
      }
    });
    if (failed) return ::testing::AssertionFailure() << why.str();
  }
  for (const Index3& v0 : fine_cells) {
    const int expected = model.ownerLevel(v0);
    const int owner = g.ownerLevel(v0);
    Index3 owner_cell(0, 0, 0);
    const int owner_of = sut.ownerOf(v0, &owner_cell);
    if (owner != expected || owner_of != expected) {
      return ::testing::AssertionFailure() << "fine cell " << str(v0) << ": geometry owner level " << owner
                                           << ", ownerOf " << owner_of << ", model " << expected;
    }
    if (expected < 0) continue;
    const Index3 cell = naiveAncestor(v0, expected);
    if (owner_cell != cell) {
      return ::testing::AssertionFailure()
             << "fine cell " << str(v0) << ": ownerOf names cell " << str(owner_cell) << ", expected "
             << str(cell) << " at level " << expected;
    }
    if (!g.isActive(expected, cell)) {
      return ::testing::AssertionFailure() << "fine cell " << str(v0) << ": owner level " << expected
                                           << " cell " << str(cell) << " is not active";
    }
    int owners = 0;  // levels containing v0 whose finer neighbour does not
    for (int l = 0; l < model.numLevels(); ++l) {
      const bool in = g.isInside(l, naiveAncestor(v0, l));
      const bool in_finer = l > 0 && g.isInside(l - 1, naiveAncestor(v0, l - 1));
      if (in && !in_finer) ++owners;
    }
    if (owners != 1) {
      return ::testing::AssertionFailure() << "fine cell " << str(v0) << " has " << owners << " owners";
    }
  }
  return ::testing::AssertionSuccess();
}

// Scrolls both to c0 and compares everything: cells, offsets, report, counters.
::testing::AssertionResult scrollBoth(OccupancyGrid& sut, NaiveGridModel& model, const Index3& c0,
                                      ModelScrollCounts* counts_out = nullptr,
                                      ScrollReport* report_out = nullptr) {
  const Index3 old_centre = model.centre();
  std::vector<Index3> old_offsets;
  for (int l = 0; l < model.numLevels(); ++l) old_offsets.push_back(model.offset(l));
  const ScrollReport report = sut.scrollToCentre(c0);
  const ModelScrollCounts counts = model.scrollToCentre(c0);
  if (counts_out != nullptr) *counts_out = counts;
  if (report_out != nullptr) *report_out = report;
  std::ostringstream where;
  where << "scroll from " << str(old_centre) << " to " << str(c0) << ": ";
  const std::string diff = test_support::describeMismatches(model, sut);
  if (!diff.empty()) return ::testing::AssertionFailure() << where.str() << "cells differ\n" << diff;
  if (report.rescued != counts.rescued || report.lost_obstacles != counts.lost_obstacles ||
      report.discarded != counts.discarded) {
    return ::testing::AssertionFailure()
           << where.str() << "report rescued/lost_obstacles/discarded " << report.rescued << "/"
           << report.lost_obstacles << "/" << report.discarded << ", model " << counts.rescued << "/"
           << counts.lost_obstacles << "/" << counts.discarded;
  }
  if (report.old_centre != old_centre || report.new_centre != c0) {
    return ::testing::AssertionFailure()
           << where.str() << "report centres " << str(report.old_centre) << " -> " << str(report.new_centre);
  }
  for (int l = 0; l < model.numLevels(); ++l) {
    if (report.old_offsets[static_cast<std::size_t>(l)] != old_offsets[static_cast<std::size_t>(l)] ||
        report.new_offsets[static_cast<std::size_t>(l)] != model.offset(l)) {
      return ::testing::AssertionFailure()
             << where.str() << "report offsets of level " << l << ": "
             << str(report.old_offsets[static_cast<std::size_t>(l)]) << " -> "
             << str(report.new_offsets[static_cast<std::size_t>(l)]) << ", model "
             << str(old_offsets[static_cast<std::size_t>(l)]) << " -> " << str(model.offset(l));
    }
  }
  return ::testing::AssertionSuccess();
}

// After a scroll, every fine cell that was occupied and is still inside the outer window has an
// occupied owner.
::testing::AssertionResult obstaclesKept(const OccupancyGrid& sut, const NaiveGridModel& model,
                                         const std::vector<Index3>& occupied_before) {
  for (const Index3& v0 : occupied_before) {
    Index3 cell(0, 0, 0);
    const int l = sut.ownerOf(v0, &cell);
    if (l < 0) continue;  // left the outer window
    if (sut.state(l, cell) != CellState::kOccupied) {
      return ::testing::AssertionFailure()
             << "fine cell " << str(v0) << " was occupied; its owner level " << l << " cell " << str(cell)
             << " now holds " << static_cast<int>(sut.value(l, cell)) << " (model "
             << static_cast<int>(model.value(l, cell)) << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

int fillCount(const NaiveGridModel& model) {
  const Index3 d = model.dims();
  return d.x() * d.y() * d.z() * model.numLevels() / 8 + 8;
}

// Span of the outer window in fine cells.
Index3 outerSpan(const NaiveGridModel& model) { return model.dims() * (1 << model.coarsestLevel()); }

// ---------------------------------------------------------------------------------------------------------
// Random walks.

class ScrollRandomWalk : public ::testing::TestWithParam<ScrollCase> {};

Index3 randomMove(std::mt19937& rng, const Index3& span, int levels) {
  auto uni = [&](int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(rng); };
  const int kind = uni(0, 99);
  Index3 m(0, 0, 0);
  if (kind < 30) {  // one fine cell along one axis
    m[uni(0, 2)] = uni(0, 1) == 0 ? -1 : 1;
  } else if (kind < 45) {  // a few cells on every axis: odd partial offsets
    m = Index3(uni(-3, 3), uni(-3, 3), uni(-3, 3));
  } else if (kind < 55) {  // z only
    m.z() = uni(-span.z() - 2, span.z() + 2);
  } else if (kind < 70) {  // a jump along one axis, up to and past the outer window
    const int a = uni(0, 2);
    m[a] = uni(-span[a] - 4, span[a] + 4);
  } else if (kind < 82) {  // a 3D jump
    m = Index3(uni(-span.x() - 4, span.x() + 4), uni(-span.y() - 4, span.y() + 4),
               uni(-span.z() - 4, span.z() + 4));
  } else if (kind < 92) {  // a power of two along one axis: level boundaries
    const int a = uni(0, 2);
    m[a] = (uni(0, 1) == 0 ? -1 : 1) * (1 << uni(0, levels));
  }  // else: no move
  return m;
}

TEST_P(ScrollRandomWalk, MatchesNaiveModelAndKeepsInvariants) {
  const ScrollCase& c = GetParam();
  OccupancyGrid sut = makeGrid(c.dims, c.levels, c.policy);
  NaiveGridModel model(configOf(c.dims, c.levels), c.policy);
  std::mt19937 rng(20240611u + static_cast<unsigned>(c.levels * 131 + c.dims.x() * 7 + c.dims.z()));
  ASSERT_TRUE(test_support::describeMismatches(model, sut).empty())
      << "initial state\n"
      << test_support::describeMismatches(model, sut);
  const Index3 span = outerSpan(model);
  long long rescued = 0;
  long long lost = 0;
  long long discarded = 0;
  for (int step = 0; step < c.scrolls; ++step) {
    SCOPED_TRACE("scroll " + std::to_string(step));
    ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
    const std::vector<Index3> before = occupiedFineCells(sut, fineCellsToCheck(model, rng));
    Index3 c0 = model.centre() + randomMove(rng, span, c.levels);
    if (step % 50 == 25) c0 = Index3(-3 * span.x() - 1, -2 * span.y() - 3, -span.z() - 5);  // negative region
    ModelScrollCounts counts;
    ASSERT_TRUE(scrollBoth(sut, model, c0, &counts));
    ASSERT_TRUE(checkInvariants(sut, model, fineCellsToCheck(model, rng)));
    if (c.policy == ScrollPolicy::kRescue) {
      ASSERT_TRUE(obstaclesKept(sut, model, before));
    }
    rescued += counts.rescued;
    lost += counts.lost_obstacles;
    discarded += counts.discarded;
  }
  if (c.policy == ScrollPolicy::kRescue) {
    EXPECT_EQ(lost, 0);
  }
  if (c.policy == ScrollPolicy::kLiteral) {
    EXPECT_EQ(rescued, 0);
  }
  if (c.levels == 1) {
    EXPECT_EQ(rescued + lost + discarded, 0) << "one level has nothing to transfer";
  }
  if (c.levels >= 3 && c.policy == ScrollPolicy::kRescue) {
    EXPECT_GT(rescued, 0) << "the walk never needed a rescue";
  }
  if (c.levels >= 3 && c.policy == ScrollPolicy::kLiteral) {
    EXPECT_GT(lost, 0) << "the walk never lost an obstacle";
  }
}

std::vector<ScrollCase> walkCases() {
  std::vector<ScrollCase> cases;
  for (ScrollPolicy p : {ScrollPolicy::kRescue, ScrollPolicy::kLiteral}) {
    for (int l = 1; l <= 4; ++l) cases.push_back({Index3(8, 8, 8), l, p, 200});
    for (int l = 1; l <= 4; ++l) cases.push_back({Index3(8, 8, 4), l, p, 200});
    for (int l = 1; l <= 3; ++l) cases.push_back({Index3(16, 16, 8), l, p, 80});
    cases.push_back({Index3(4, 4, 4), 3, p, 300});
    cases.push_back({Index3(4, 8, 16), 2, p, 200});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Configs, ScrollRandomWalk, ::testing::ValuesIn(walkCases()), caseName);

// ---------------------------------------------------------------------------------------------------------
// Jumps of every size along each axis and in 3D, up to and past the outer window.

class ScrollJumps : public ::testing::TestWithParam<ScrollCase> {};

TEST_P(ScrollJumps, EverySizeAlongEachAxisAndIn3dMatchesNaiveModel) {
  const ScrollCase& c = GetParam();
  OccupancyGrid sut = makeGrid(c.dims, c.levels, c.policy);
  NaiveGridModel model(configOf(c.dims, c.levels), c.policy);
  std::mt19937 rng(77u + static_cast<unsigned>(c.levels * 17 + c.dims.z()));
  const Index3 span = outerSpan(model);
  const Index3 directions[] = {Index3(1, 0, 0), Index3(0, 1, 0), Index3(0, 0, 1), Index3(1, 1, 1),
                               Index3(1, -1, 2)};
  long long lost = 0;
  long long rescued = 0;
  for (const Index3& dir : directions) {
    const int max_size = (span.array() / dir.cwiseAbs().cwiseMax(1).array()).maxCoeff() + 3;
    for (int size = 1; size <= max_size; ++size) {
      for (int sign : {1, -1}) {
        SCOPED_TRACE("direction " + str(dir) + " size " + std::to_string(size * sign));
        // Start from a random cell, negative coordinates included, with both partial-offset parities.
        if (std::uniform_int_distribution<int>(0, 3)(rng) == 0) {
          const Index3 start(std::uniform_int_distribution<int>(-2 * span.x(), span.x())(rng),
                             std::uniform_int_distribution<int>(-2 * span.y(), span.y())(rng),
                             std::uniform_int_distribution<int>(-2 * span.z(), span.z())(rng));
          ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
          ASSERT_TRUE(scrollBoth(sut, model, start));
        }
        ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
        const std::vector<Index3> before = occupiedFineCells(sut, fineCellsToCheck(model, rng));
        ModelScrollCounts counts;
        ASSERT_TRUE(scrollBoth(sut, model, Index3(model.centre() + dir * (size * sign)), &counts));
        ASSERT_TRUE(checkInvariants(sut, model, fineCellsToCheck(model, rng)));
        if (c.policy == ScrollPolicy::kRescue) {
          ASSERT_TRUE(obstaclesKept(sut, model, before));
        }
        lost += counts.lost_obstacles;
        rescued += counts.rescued;
      }
    }
  }
  if (c.policy == ScrollPolicy::kLiteral) {
    EXPECT_GT(lost, 0) << "no large move lost an obstacle";
  }
  if (c.policy == ScrollPolicy::kRescue) {
    EXPECT_EQ(lost, 0);
    EXPECT_GT(rescued, 0);
  }
}

std::vector<ScrollCase> jumpCases() {
  std::vector<ScrollCase> cases;
  for (ScrollPolicy p : {ScrollPolicy::kRescue, ScrollPolicy::kLiteral}) {
    cases.push_back({Index3(8, 8, 4), 3, p, 0});
    cases.push_back({Index3(8, 8, 4), 4, p, 0});
    cases.push_back({Index3(8, 8, 8), 3, p, 0});
    cases.push_back({Index3(8, 8, 8), 4, p, 0});
    cases.push_back({Index3(4, 4, 4), 4, p, 0});
  }
  cases.push_back({Index3(16, 16, 8), 3, ScrollPolicy::kRescue, 0});  // the slowest case, one policy
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Configs, ScrollJumps, ::testing::ValuesIn(jumpCases()), caseName);

// ---------------------------------------------------------------------------------------------------------
// Steps of one fine cell (on any subset of the axes) never need a rescue and never drop anything when
// every axis has at least 4 cells.

class ScrollOneCellSteps : public ::testing::TestWithParam<ScrollCase> {};

TEST_P(ScrollOneCellSteps, NeverLoseRescueOrDiscardData) {
  const ScrollCase& c = GetParam();
  OccupancyGrid sut = makeGrid(c.dims, c.levels, c.policy);
  NaiveGridModel model(configOf(c.dims, c.levels), c.policy);
  std::mt19937 rng(4242u + static_cast<unsigned>(c.levels + c.dims.x()));
  for (int step = 0; step < c.scrolls; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
    const std::vector<Index3> before = occupiedFineCells(sut, fineCellsToCheck(model, rng));
    Index3 m(0, 0, 0);
    if (step % 2 == 0) {
      m[std::uniform_int_distribution<int>(0, 2)(rng)] =
          std::uniform_int_distribution<int>(0, 1)(rng) * 2 - 1;
    } else {
      m = Index3(std::uniform_int_distribution<int>(-1, 1)(rng),
                 std::uniform_int_distribution<int>(-1, 1)(rng),
                 std::uniform_int_distribution<int>(-1, 1)(rng));
    }
    ModelScrollCounts counts;
    ScrollReport report;
    ASSERT_TRUE(scrollBoth(sut, model, Index3(model.centre() + m), &counts, &report));
    ASSERT_EQ(report.rescued, 0) << "move " << str(m);
    ASSERT_EQ(report.lost_obstacles, 0) << "move " << str(m);
    ASSERT_EQ(report.discarded, 0) << "move " << str(m);
    ASSERT_TRUE(obstaclesKept(sut, model, before)) << "move " << str(m);
  }
}

std::vector<ScrollCase> stepCases() {
  std::vector<ScrollCase> cases;
  for (ScrollPolicy p : {ScrollPolicy::kRescue, ScrollPolicy::kLiteral}) {
    cases.push_back({Index3(4, 4, 4), 4, p, 300});
    cases.push_back({Index3(8, 8, 4), 4, p, 200});
    cases.push_back({Index3(8, 8, 8), 3, p, 200});
    cases.push_back({Index3(16, 16, 8), 3, p, 100});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Configs, ScrollOneCellSteps, ::testing::ValuesIn(stepCases()), caseName);

// ---------------------------------------------------------------------------------------------------------
// A named large move: with three levels of 8^3, the robot jumps 12 fine cells in x. The fine obstacle at
// x = -4 leaves level 0, its level-1 parent has already left level 1, and its level-2 ancestor was
// hidden behind level 1 (0).

TEST(ScrollLargeMove, LiteralPolicyLosesAnObstacleThatRescueKeeps) {
  const Index3 dims(8, 8, 8);
  const Index3 obstacle(-4, 0, 0);
  const Index3 target(12, 0, 0);
  for (ScrollPolicy policy : {ScrollPolicy::kLiteral, ScrollPolicy::kRescue}) {
    SCOPED_TRACE(policyName(policy));
    OccupancyGrid sut = makeGrid(dims, 3, policy);
    NaiveGridModel model(configOf(dims, 3), policy);
    ASSERT_TRUE(sut.setValue(0, obstacle, 200));
    model.setValue(0, obstacle, 200);
    ASSERT_EQ(sut.value(2, Index3(-1, 0, 0)), 0) << "the ancestor starts hidden behind level 1";
    ModelScrollCounts counts;
    ScrollReport report;
    ASSERT_TRUE(scrollBoth(sut, model, target, &counts, &report));
    Index3 owner(0, 0, 0);
    ASSERT_EQ(sut.ownerOf(obstacle, &owner), 2);
    ASSERT_EQ(owner, Index3(-1, 0, 0));
    if (policy == ScrollPolicy::kLiteral) {
      EXPECT_EQ(report.lost_obstacles, 1);
      EXPECT_EQ(report.rescued, 0);
      EXPECT_EQ(sut.state(2, owner), CellState::kFree) << "value " << static_cast<int>(sut.value(2, owner));
    } else {
      EXPECT_EQ(report.lost_obstacles, 0);
      EXPECT_GT(report.rescued, 0);
      EXPECT_EQ(sut.value(2, owner), 200);
    }
    EXPECT_GT(report.discarded, 0) << "level-1 cells at x = -4, -3 left the outer window";
  }
}

// A coarse obstacle entering two finer levels takes eq. 3.6 once per level.
TEST(ScrollCoarseToFineThroughLevels, EnteringCellsTakeEq36PerLevel) {
  const Index3 dims(8, 8, 8);
  OccupancyGrid sut = makeGrid(dims, 3, ScrollPolicy::kRescue);
  NaiveGridModel model(configOf(dims, 3), ScrollPolicy::kRescue);
  // Level-2 cell (3, 0, 0) covers fine x 12..15, outside level 1 (fine x -8..7): active.
  const Index3 coarse(3, 0, 0);
  ASSERT_TRUE(sut.setValue(2, coarse, 255));
  model.setValue(2, coarse, 255);
  ASSERT_TRUE(scrollBoth(sut, model, Index3(13, 0, 0)));
  const std::uint8_t once = coarseToFine(255);
  const std::uint8_t twice = coarseToFine(once);
  EXPECT_EQ(once, 192);
  EXPECT_EQ(twice, 160);
  for (int x = 12; x < 16; ++x) {
    for (int y = 0; y < 2; ++y) {
      EXPECT_EQ(sut.value(0, Index3(x, y, 0)), twice) << "level 0 cell " << str(Index3(x, y, 0));
    }
  }
  EXPECT_EQ(sut.value(1, Index3(6, 0, 0)), 0) << "now hidden behind level 0";
  EXPECT_EQ(sut.value(2, coarse), 0) << "now hidden behind level 1";
}

// setValue writes active cells only.
TEST(ScrollSetValue, RejectsOccludedAndOutsideCellsLeavingGridUnchanged) {
  OccupancyGrid sut = makeGrid(Index3(8, 8, 8), 3, ScrollPolicy::kRescue);
  const GridState before = sut.exportState();
  EXPECT_FALSE(sut.setValue(1, Index3(0, 0, 0), 200)) << "level-1 cell (0,0,0) is hidden behind level 0";
  EXPECT_FALSE(sut.setValue(0, Index3(4, 0, 0), 200)) << "outside level 0";
  EXPECT_FALSE(sut.setValue(2, Index3(-5, 0, 0), 200)) << "outside the outer window";
  EXPECT_EQ(sut.exportState().cells, before.cells);
}

// ---------------------------------------------------------------------------------------------------------
// Fig. 3.1: eq. 3.6 applied repeatedly.

TEST(CoarseToFineFig31, MatchesExactEquationRoundedTowardOwnSide) {
  for (int v = 0; v < 256; ++v) {
    const auto u = static_cast<std::uint8_t>(v);
    EXPECT_EQ(static_cast<int>(coarseToFine(u)), static_cast<int>(naiveCoarseToFine(u))) << "value " << v;
  }
}

TEST(CoarseToFineFig31, RepeatedTransfersNeverChangeTheState) {
  const OccupancyParams params = OccupancyParams::multires();
  for (int v = 0; v < 256; ++v) {
    auto x = static_cast<std::uint8_t>(v);
    const CellState state = params.state(x);
    for (int t = 1; t <= 20; ++t) {
      const std::uint8_t next = coarseToFine(x);
      ASSERT_EQ(params.state(next), state) << "value " << v << " changed state at transfer " << t << ": "
                                           << static_cast<int>(x) << " -> " << static_cast<int>(next);
      ASSERT_LE(std::abs(next - 128), std::abs(x - 128))
          << "value " << v << " moved away from unknown at transfer " << t;
      x = next;
    }
  }
}

TEST(CoarseToFineFig31, SettlesWithinSevenTransfers) {
  int slowest = 0;
  for (int v = 0; v < 256; ++v) {
    auto x = static_cast<std::uint8_t>(v);
    int transfers = 0;
    while (coarseToFine(x) != x && transfers < 100) {
      x = coarseToFine(x);
      ++transfers;
    }
    slowest = std::max(slowest, transfers);
    EXPECT_LE(transfers, 7) << "value " << v;
    if (v < 128) {
      EXPECT_TRUE(x == 126 || x == 127) << "free value " << v << " settles at " << static_cast<int>(x);
    } else if (v == 128) {
      EXPECT_EQ(x, 128);
    } else {
      EXPECT_EQ(x, 129) << "occupied value " << v << " settles at " << static_cast<int>(x);
    }
  }
  EXPECT_EQ(slowest, 7) << "0 and 255 take seven transfers";
}

// ---------------------------------------------------------------------------------------------------------
// scrollToOffsets and scrollTo: validation.

::testing::AssertionResult sameState(const GridState& a, const GridState& b) {
  for (int l = 0; l < grid::kMaxLevels; ++l) {
    if (a.offsets[static_cast<std::size_t>(l)] != b.offsets[static_cast<std::size_t>(l)]) {
      return ::testing::AssertionFailure()
             << "level " << l << " offset " << str(a.offsets[static_cast<std::size_t>(l)]) << " vs "
             << str(b.offsets[static_cast<std::size_t>(l)]);
    }
  }
  if (a.cells.size() != b.cells.size()) {
    return ::testing::AssertionFailure() << "cell counts " << a.cells.size() << " vs " << b.cells.size();
  }
  for (std::size_t i = 0; i < a.cells.size(); ++i) {
    if (a.cells[i] != b.cells[i]) {
      return ::testing::AssertionFailure() << "state index " << i << ": " << static_cast<int>(a.cells[i])
                                           << " vs " << static_cast<int>(b.cells[i]);
    }
  }
  return ::testing::AssertionSuccess();
}

TEST(ScrollToOffsets, AcceptsCentredOffsetsAndMatchesModel) {
  for (int levels = 1; levels <= 4; ++levels) {
    SCOPED_TRACE("levels " + std::to_string(levels));
    OccupancyGrid sut = makeGrid(Index3(8, 8, 4), levels, ScrollPolicy::kRescue);
    NaiveGridModel model(configOf(Index3(8, 8, 4), levels), ScrollPolicy::kRescue);
    std::mt19937 rng(99u + static_cast<unsigned>(levels));
    for (int i = 0; i < 40; ++i) {
      ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
      const Index3 c0 = model.centre() + Index3(std::uniform_int_distribution<int>(-40, 40)(rng),
                                                std::uniform_int_distribution<int>(-40, 40)(rng),
                                                std::uniform_int_distribution<int>(-20, 20)(rng));
      const grid::LevelOffsets offsets = sut.geometry().offsetsFor(c0);
      const Result<ScrollReport> report = sut.scrollToOffsets(offsets);
      ASSERT_TRUE(report.isOk()) << "offsets of centre " << str(c0) << ": " << report.status().message();
      const ModelScrollCounts counts = model.scrollToCentre(c0);
      const std::string diff = test_support::describeMismatches(model, sut);
      ASSERT_TRUE(diff.empty()) << "centre " << str(c0) << "\n" << diff;
      EXPECT_EQ(report.value().rescued, counts.rescued);
      EXPECT_EQ(report.value().discarded, counts.discarded);
      EXPECT_EQ(report.value().new_centre, c0);
    }
  }
}

TEST(ScrollToOffsets, RejectsOffsetsNotProducedByCentringLeavingGridUnchanged) {
  OccupancyGrid sut = makeGrid(Index3(8, 8, 4), 3, ScrollPolicy::kRescue);
  NaiveGridModel model(configOf(Index3(8, 8, 4), 3), ScrollPolicy::kRescue);
  std::mt19937 rng(5u);
  ASSERT_TRUE(writeRandomCells(sut, model, rng, 400));
  ASSERT_TRUE(scrollBoth(sut, model, Index3(-5, 3, -1)));
  ASSERT_TRUE(writeRandomCells(sut, model, rng, 400));
  const GridState before = sut.exportState();
  const Index3 centre_before = sut.geometry().centreCell();
  for (const Index3& c0 : {Index3(0, 0, 0), Index3(-5, 3, -1), Index3(7, -9, 3), Index3(-6, 2, 0)}) {
    const grid::LevelOffsets good = sut.geometry().offsetsFor(c0);
    for (int l = 0; l < 3; ++l) {
      for (int a = 0; a < 3; ++a) {
        for (int delta : {-2, -1, 1, 2, 8}) {
          if (l == 0 && std::abs(delta) < 2) continue;  // o^0 +- 1 may be another centre's offsets
          grid::LevelOffsets bad = good;
          bad[static_cast<std::size_t>(l)][a] += delta;
          const Result<ScrollReport> r = sut.scrollToOffsets(bad);
          EXPECT_FALSE(r.isOk()) << "centre " << str(c0) << " with level " << l << " axis " << a
                                 << " moved by " << delta;
          ASSERT_TRUE(sameState(sut.exportState(), before)) << "after a rejected scrollToOffsets";
          ASSERT_EQ(sut.geometry().centreCell(), centre_before);
        }
      }
    }
  }
  ASSERT_TRUE(test_support::describeMismatches(model, sut).empty());
}

// Centred offsets whose windows leave the int range of world coordinates cannot be represented: they
// must be refused like scrollTo refuses positions beyond the representable range and importState refuses
// such offsets, not scrolled to with overflowing window bounds.
TEST(ScrollToOffsets, RejectsCentredOffsetsBeyondTheRepresentableRange) {
  OccupancyGrid sut = makeGrid(Index3(8, 8, 4), 3, ScrollPolicy::kRescue);
  NaiveGridModel model(configOf(Index3(8, 8, 4), 3), ScrollPolicy::kRescue);
  std::mt19937 rng(8u);
  ASSERT_TRUE(writeRandomCells(sut, model, rng, 400));
  const GridState before = sut.exportState();
  const int kMax = std::numeric_limits<int>::max();
  const int kMin = std::numeric_limits<int>::min();
  for (const Index3& c0 : {Index3(kMax - 3, 0, 0), Index3(0, kMin + 4, 0), Index3(0, 0, kMax - 1)}) {
    const grid::LevelOffsets offsets = sut.geometry().offsetsFor(c0);
    // The same offsets in a state are refused by importState.
    GridState s = before;
    s.offsets = offsets;
    EXPECT_FALSE(sut.importState(s)) << "importState with the offsets of centre " << str(c0);
    const Result<ScrollReport> r = sut.scrollToOffsets(offsets);
    EXPECT_FALSE(r.isOk()) << "scrollToOffsets accepted the offsets of centre " << str(c0)
                           << " (level 0 window " << str(offsets[0]) << " + " << str(sut.geometry().dims())
                           << ")";
    if (r.isOk()) return;  // the grid now holds an unrepresentable window; nothing below is meaningful
    ASSERT_TRUE(sameState(sut.exportState(), before)) << "centre " << str(c0);
  }
}

TEST(ScrollToPosition, RejectsNonFiniteOrUnrepresentablePositionsLeavingGridUnchanged) {
  OccupancyGrid sut = makeGrid(Index3(8, 8, 4), 3, ScrollPolicy::kRescue);
  NaiveGridModel model(configOf(Index3(8, 8, 4), 3), ScrollPolicy::kRescue);
  std::mt19937 rng(6u);
  ASSERT_TRUE(writeRandomCells(sut, model, rng, 400));
  ASSERT_TRUE(scrollBoth(sut, model, Index3(2, -3, 1)));
  const GridState before = sut.exportState();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    for (double bad : {nan, inf, -inf, 1e12, -1e12}) {
      Point3 p(0.3, -0.2, 0.1);
      p[a] = bad;
      const Result<ScrollReport> r = sut.scrollTo(p);
      EXPECT_FALSE(r.isOk()) << "axis " << a << " value " << bad;
      ASSERT_TRUE(sameState(sut.exportState(), before)) << "axis " << a << " value " << bad;
      ASSERT_EQ(sut.geometry().centreCell(), Index3(2, -3, 1));
    }
  }
}

TEST(ScrollToPosition, CentresOnTheFineCellOfThePosition) {
  OccupancyGrid sut = makeGrid(Index3(8, 8, 4), 3, ScrollPolicy::kRescue);
  NaiveGridModel model(configOf(Index3(8, 8, 4), 3), ScrollPolicy::kRescue);
  std::mt19937 rng(7u);
  std::uniform_real_distribution<double> coord(-6.0, 6.0);
  for (int i = 0; i < 60; ++i) {
    ASSERT_TRUE(writeRandomCells(sut, model, rng, fillCount(model)));
    const Point3 p(coord(rng), coord(rng), coord(rng) / 2);
    const Index3 c0 = grid::fineCellOf(p, 1.0 / kFinestCellM);
    const Result<ScrollReport> r = sut.scrollTo(p);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    ASSERT_EQ(sut.geometry().centreCell(), c0) << "position " << p.transpose();
    const ModelScrollCounts counts = model.scrollToCentre(c0);
    EXPECT_EQ(r.value().rescued, counts.rescued);
    const std::string diff = test_support::describeMismatches(model, sut);
    ASSERT_TRUE(diff.empty()) << diff;
  }
}

// With a vertical deadband the window keeps its height while the robot stays within it of the centre
// cell, and is centred on the robot's cell as soon as it leaves; x and y always follow the robot. The
// cells match the naive model scrolled to the same centres (any centre is a valid scroll).
TEST(ScrollToPosition, VerticalDeadbandKeepsTheHeightUntilTheRobotLeavesIt) {
  const Index3 dims(8, 8, 16);
  OccupancyGridOptions options = OccupancyGridOptions::multires(dims, 3, kFinestCellM);
  options.vertical_deadband_m = 0.45;
  OccupancyGrid sut = OccupancyGrid::create(options).value();
  NaiveGridModel model(configOf(dims, 3), ScrollPolicy::kRescue);
  std::mt19937 rng(9u);
  std::uniform_real_distribution<double> xy(-3.0, 3.0), dz(-0.3, 0.3);
  double z = 1.0;
  int kept = 0, followed = 0;
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE(writeRandomCells(sut, model, rng, 4));
    z += dz(rng);
    const Point3 p(xy(rng), xy(rng), z);
    const int before_z = sut.geometry().centreCell().z();
    const double centre_z = (before_z + 0.5) * kFinestCellM;
    const Index3 own = grid::fineCellOf(p, 1.0 / kFinestCellM);
    ASSERT_TRUE(sut.scrollTo(p).isOk());
    const Index3 c = sut.geometry().centreCell();
    ASSERT_EQ(c.x(), own.x());
    ASSERT_EQ(c.y(), own.y());
    if (std::abs(z - centre_z) <= 0.5 * kFinestCellM + 0.45 - 1e-9) {
      ASSERT_EQ(c.z(), before_z) << "z " << z;
      kept += own.z() != before_z;
    } else if (std::abs(z - centre_z) > 0.5 * kFinestCellM + 0.45 + 1e-9) {
      ASSERT_EQ(c.z(), own.z()) << "z " << z;
      followed += own.z() != before_z;
    }
    model.scrollToCentre(c);
    const std::string diff = test_support::describeMismatches(model, sut);
    ASSERT_TRUE(diff.empty()) << diff;
  }
  EXPECT_GT(kept, 50);      // crossings of a cell boundary that did not scroll
  EXPECT_GT(followed, 10);  // departures that did

  options.vertical_deadband_m = -0.1;
  EXPECT_FALSE(OccupancyGrid::create(options).isOk());
  options.vertical_deadband_m = kFinestCellM * 16 / 4 + 0.01;  // more than a quarter of the height
  EXPECT_FALSE(OccupancyGrid::create(options).isOk());
  options.vertical_deadband_m = kFinestCellM * 16 / 4;
  EXPECT_TRUE(OccupancyGrid::create(options).isOk());
}

// ---------------------------------------------------------------------------------------------------------
// State export and import.

struct WalkedGrid {
  OccupancyGrid sut;
  NaiveGridModel model;
};

WalkedGrid walkedGrid(const Index3& dims, int levels, unsigned seed) {
  WalkedGrid w{makeGrid(dims, levels, ScrollPolicy::kRescue),
               NaiveGridModel(configOf(dims, levels), ScrollPolicy::kRescue)};
  std::mt19937 rng(seed);
  const Index3 span = outerSpan(w.model);
  for (int i = 0; i < 12; ++i) {
    SCROLLGRID_CHECK(writeRandomCells(w.sut, w.model, rng, fillCount(w.model)), "setValue failed");
    w.sut.scrollToCentre(Index3(w.model.centre() + randomMove(rng, span, levels)));
    w.model.scrollToCentre(w.sut.geometry().centreCell());
  }
  SCROLLGRID_CHECK(writeRandomCells(w.sut, w.model, rng, fillCount(w.model)), "setValue failed");
  return w;
}

TEST(GridState, ExportUsesGridOrderOfEveryLevel) {
  WalkedGrid w = walkedGrid(Index3(8, 4, 16), 3, 11u);
  const GridState s = w.sut.exportState();
  const Index3 d(8, 4, 16);
  ASSERT_EQ(s.cells.size(), static_cast<std::size_t>(3 * d.prod()));
  EXPECT_EQ(s.config.num_levels, 3);
  EXPECT_EQ(s.config.dims_cells, d);
  for (int l = 0; l < 3; ++l) {
    ASSERT_EQ(s.offsets[static_cast<std::size_t>(l)], w.model.offset(l)) << "level " << l;
    for (int gx = 0; gx < d.x(); ++gx)
      for (int gy = 0; gy < d.y(); ++gy)
        for (int gz = 0; gz < d.z(); ++gz) {
          const std::size_t i = static_cast<std::size_t>(l * d.prod() + (gx * d.y() + gy) * d.z() + gz);
          const Index3 cell = w.model.offset(l) + Index3(gx, gy, gz);
          ASSERT_EQ(s.cells[i], w.model.value(l, cell)) << "level " << l << " cell " << str(cell);
        }
  }
}

TEST(GridState, ExportImportRoundTripGivesIdenticalCellsAndScrollsAlike) {
  for (int levels = 1; levels <= 4; ++levels) {
    SCOPED_TRACE("levels " + std::to_string(levels));
    WalkedGrid w = walkedGrid(Index3(8, 8, 4), levels, 12u + static_cast<unsigned>(levels));
    OccupancyGrid fresh = makeGrid(Index3(8, 8, 4), levels, ScrollPolicy::kRescue);
    const GridState s = w.sut.exportState();
    const Status st = fresh.importState(s);
    ASSERT_TRUE(st) << st.message();
    ASSERT_TRUE(sameState(fresh.exportState(), s));
    ASSERT_EQ(fresh.geometry().centreCell(), w.sut.geometry().centreCell());
    std::string diff = test_support::describeMismatches(w.model, fresh);
    ASSERT_TRUE(diff.empty()) << diff;
    // The imported grid continues exactly like the model.
    std::mt19937 rng(3u);
    for (int i = 0; i < 10; ++i) {
      ASSERT_TRUE(writeRandomCells(fresh, w.model, rng, fillCount(w.model)));
      ASSERT_TRUE(
          scrollBoth(fresh, w.model, Index3(w.model.centre() + randomMove(rng, outerSpan(w.model), levels))));
    }
  }
}

TEST(GridState, ImportRejectsMismatchedConfigLeavingGridUnchanged) {
  WalkedGrid w = walkedGrid(Index3(8, 8, 4), 3, 21u);
  const GridState before = w.sut.exportState();
  const GridState other = walkedGrid(Index3(8, 8, 4), 3, 22u).sut.exportState();
  std::vector<std::pair<std::string, GridState>> bad;
  {
    GridState s = other;
    s.config.dims_cells = Index3(8, 4, 8);  // same cell count, other shape
    bad.emplace_back("dims", s);
  }
  {
    GridState s = other;
    s.config.num_levels = 2;
    s.cells.resize(s.cells.size() / 3 * 2);
    bad.emplace_back("levels", s);
  }
  {
    GridState s = other;
    s.config.finest_cell_m = 0.2;
    bad.emplace_back("cell size", s);
  }
  for (const auto& [what, s] : bad) {
    EXPECT_FALSE(w.sut.importState(s)) << what;
    ASSERT_TRUE(sameState(w.sut.exportState(), before)) << what;
    std::string diff = test_support::describeMismatches(w.model, w.sut);
    ASSERT_TRUE(diff.empty()) << what << "\n" << diff;
  }
}

TEST(GridState, ImportRejectsWrongCellCountLeavingGridUnchanged) {
  WalkedGrid w = walkedGrid(Index3(8, 8, 4), 3, 31u);
  const GridState before = w.sut.exportState();
  const GridState other = walkedGrid(Index3(8, 8, 4), 3, 32u).sut.exportState();
  for (long long delta : {-1LL, 1LL, -256LL, -static_cast<long long>(other.cells.size())}) {
    GridState s = other;
    s.cells.resize(static_cast<std::size_t>(static_cast<long long>(s.cells.size()) + delta), 7);
    EXPECT_FALSE(w.sut.importState(s)) << "size changed by " << delta;
    ASSERT_TRUE(sameState(w.sut.exportState(), before)) << "size changed by " << delta;
  }
}

TEST(GridState, ImportRejectsOffsetsNotProducedByCentringLeavingGridUnchanged) {
  WalkedGrid w = walkedGrid(Index3(8, 8, 4), 3, 41u);
  const GridState before = w.sut.exportState();
  GridState s = walkedGrid(Index3(8, 8, 4), 3, 42u).sut.exportState();
  s.offsets[1].x() += 3;
  EXPECT_FALSE(w.sut.importState(s));
  ASSERT_TRUE(sameState(w.sut.exportState(), before));
}

}  // namespace
}  // namespace scrollgrid::occupancy
