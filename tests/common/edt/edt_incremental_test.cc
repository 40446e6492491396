// Truncated incremental EDT: equals the batch after random flips and scrolls; change masks have no
// false negatives.

#include <cstdio>

#include <gtest/gtest.h>

#include "edt_test_util.h"

namespace scrollgrid::edt {
namespace {

using testing::describe;
using testing::kFree;
using testing::kOcc;
using testing::makeEdt;
using testing::makeGrid;

struct Snapshot {
  std::vector<Index3> cell;  // per levelIndex slot: the world cell it held (if active)
  std::vector<char> active;
  std::vector<float> value;
};

Snapshot snapshot(const MultiresEdt& edt) {
  const grid::Geometry& g = edt.geometry();
  Snapshot s;
  s.cell.assign(g.totalCells(), Index3::Zero());
  s.active.assign(g.totalCells(), 0);
  s.value.assign(g.totalCells(), 0.0f);
  test::forEachActiveCell(g, [&](int l, const Index3& v) {
    const std::size_t i = g.levelIndex(l, v);
    s.cell[i] = v;
    s.active[i] = 1;
    s.value[i] = edt.squaredDistanceM2(l, v);
  });
  return s;
}

// One random flip of an active cell; appended to the delta when its state changed.
void randomFlip(occupancy::OccupancyGrid* grid, MapDelta* delta, std::mt19937_64& rng) {
  const grid::Geometry& g = grid->geometry();
  std::uniform_int_distribution<int> level(0, g.numLevels() - 1);
  for (int tries = 0; tries < 100; ++tries) {
    const int l = level(rng);
    const Index3 q(std::uniform_int_distribution<int>(0, g.dims().x() - 1)(rng),
                   std::uniform_int_distribution<int>(0, g.dims().y() - 1)(rng),
                   std::uniform_int_distribution<int>(0, g.dims().z() - 1)(rng));
    const Index3 v = g.cellAtGrid(l, q);
    if (!g.isActive(l, v)) continue;
    const int pick = std::uniform_int_distribution<int>(0, 9)(rng);
    const std::uint8_t value = pick < 5 ? kOcc : (pick < 8 ? kFree : occupancy::kUnknown);
    const occupancy::CellState before = grid->state(l, v);
    ASSERT_TRUE(grid->setValue(l, v, value).isOk());
    if (grid->state(l, v) != before) delta->changes.push_back({static_cast<std::int8_t>(l), v, value});
    return;
  }
}

struct Config {
  Index3 dims;
  int levels;
  double truncation_m;
  double p_occupied = 0.03;
  bool small_scrolls_only = false;  // steps of -2..2 cells (the flight's case)
};

void runRandomSequence(const Config& cfg, std::uint64_t salt, int steps, int* mask_blocks, int* total_blocks,
                       long long* filled_blocks = nullptr) {
  auto rng = test::seededRng(salt);
  occupancy::OccupancyGrid grid = makeGrid(cfg.dims, cfg.levels, 0.15, Index3(-3, 6, 1));
  testing::fillRandom(&grid, cfg.p_occupied, 0.05, rng);
  EdtOptions opt;
  opt.truncation_m = cfg.truncation_m;
  MultiresEdt sut = makeEdt(grid, opt);
  ASSERT_TRUE(sut.computeBatch(grid).isOk());
  std::uniform_int_distribution<int> small(-2, 2), big(-40, 40), kind(0, 9), count(0, 12);
  for (int step = 0; step < steps; ++step) {
    const Snapshot before = snapshot(sut);
    MapDelta delta;
    // One to three occupancy updates and scrolls coalesced into one delta.
    const int parts = 1 + step % 3;
    for (int p = 0; p < parts; ++p) {
      const int k = cfg.small_scrolls_only ? kind(rng) % 4 : kind(rng);
      if (k < 6) {
        Index3 c0 = grid.geometry().centreCell();
        if (k < 4) {
          c0 += Index3(small(rng), small(rng), small(rng));
        } else if (k == 4) {
          c0 += Index3(big(rng), 0, 0);  // large jump along one axis
        } else {
          c0 += Index3(big(rng), big(rng), big(rng));
        }
        delta.addScroll(grid.scrollToCentre(c0));
      }
      for (int f = count(rng); f > 0; --f) randomFlip(&grid, &delta, rng);
    }
    auto mask = sut.update(grid, delta);
    ASSERT_TRUE(mask.isOk()) << mask.status().message();
    ASSERT_FALSE(mask.value().full) << "step " << step;
    if (filled_blocks) *filled_blocks += sut.lastStats().filled_blocks;
    MultiresEdt batch = makeEdt(grid, opt);
    ASSERT_TRUE(batch.computeBatch(grid).isOk());
    const grid::Geometry& g = grid.geometry();
    int failures = 0;
    test::forEachActiveCell(g, [&](int l, const Index3& v) {
      const float got = sut.squaredDistanceM2(l, v), want = batch.squaredDistanceM2(l, v);
      if (std::abs(got - want) > 1e-5f && failures++ < 5) {
        ADD_FAILURE() << "L=" << cfg.levels << " step " << step << ": level " << l << " cell " << describe(v)
                      << " incremental " << std::sqrt(got) << " m, batch " << std::sqrt(want) << " m";
      }
      const std::size_t i = g.levelIndex(l, v);
      const bool same_cell = before.active[i] && before.cell[i] == v;
      const bool changed = !same_cell || before.value[i] != got;
      if (changed && !mask.value().covers(l, v) && failures++ < 5) {
        ADD_FAILURE() << "L=" << cfg.levels << " step " << step << ": change mask misses level " << l
                      << " cell " << describe(v) << (same_cell ? " (value changed)" : " (newly active)");
      }
    });
    if (failures) return;
    *mask_blocks += static_cast<int>(mask.value().changedBlocks());
    *total_blocks += static_cast<int>(g.cellsPerLevel());
  }
}

// With T = 2 m on 8-cell windows the truncation spans more than a finer window's margin inside its
// parent (3 finest cells, 0.45 m), so lines of three levels share the rescanned ancestor cells.
TEST(EdtIncremental, EqualsBatchAfterRandomFlipsAndScrolls) {
  const Config configs[] = {
      {Index3(16, 16, 8), 1, 1.0}, {Index3(16, 16, 8), 2, 1.0}, {Index3(16, 16, 8), 3, 1.0},
      {Index3(16, 16, 8), 3, 0.5}, {Index3(8, 8, 8), 4, 1.0},   {Index3(8, 8, 8), 2, 2.0},
      {Index3(8, 8, 8), 3, 2.0},   {Index3(8, 8, 8), 4, 2.0},   {Index3(16, 16, 8), 3, 2.0}};
  std::uint64_t salt = 100;
  for (const Config& c : configs) {
    int mask_blocks = 0, total = 0;
    runRandomSequence(c, salt++, 60, &mask_blocks, &total);
    if (HasFailure()) return;
    std::printf("L=%d T=%.1f: change masks flag %.1f %% of blocks\n", c.levels, c.truncation_m,
                total ? 100.0 * mask_blocks / total : 0.0);
  }
}

// Threads share each pass by rows of groups: the distances and the change masks are the same as with
// one thread, bit for bit, batch and incremental, through random flips and scrolls.
TEST(EdtIncremental, ThreadsGiveTheSameResults) {
  const Config configs[] = {
      {Index3(16, 16, 8), 3, 1.0, 0.05}, {Index3(8, 8, 8), 4, 1.0, 0.05}, {Index3(16, 16, 8), 1, 1.0, 0.05}};
  std::uint64_t salt = 300;
  for (const Config& c : configs) {
    auto rng = test::seededRng(salt++);
    occupancy::OccupancyGrid grid = makeGrid(c.dims, c.levels, 0.15, Index3(5, -2, 3));
    testing::fillRandom(&grid, c.p_occupied, 0.05, rng);
    EdtOptions one_opt, many_opt;
    many_opt.threads = 3;
    MultiresEdt one = makeEdt(grid, one_opt), many = makeEdt(grid, many_opt);
    ASSERT_TRUE(one.computeBatch(grid).isOk());
    ASSERT_TRUE(many.computeBatch(grid).isOk());
    std::uniform_int_distribution<int> small(-2, 2), big(-30, 30), count(0, 40);
    for (int step = 0; step < 40; ++step) {
      MapDelta delta;
      Index3 c0 = grid.geometry().centreCell() + Index3(small(rng), small(rng), small(rng));
      if (step % 7 == 3) c0 += Index3(big(rng), big(rng), 0);
      delta.addScroll(grid.scrollToCentre(c0));
      for (int f = count(rng); f > 0; --f) randomFlip(&grid, &delta, rng);
      auto a = one.update(grid, delta), b = many.update(grid, delta);
      ASSERT_TRUE(a.isOk() && b.isOk());
      ASSERT_EQ(a.value().blocks, b.value().blocks) << "L=" << c.levels << " step " << step;
      ASSERT_EQ(one.lastStats().vertices, many.lastStats().vertices) << "L=" << c.levels << " step " << step;
      test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
        ASSERT_EQ(one.squaredDistanceM2(l, v), many.squaredDistanceM2(l, v))
            << "L=" << c.levels << " step " << step << " level " << l << " cell " << describe(v);
      });
    }
  }
}

// Sparse maps and small scrolls: most rescans near the moved window faces see only T^2 inputs and are
// written without a scan (UpdateStats::filled_blocks); the result must still equal the batch.
TEST(EdtIncremental, SparseMapsWithSmallScrollsEqualBatch) {
  const Config configs[] = {{Index3(32, 32, 16), 3, 1.0, 0.002, true},
                            {Index3(32, 32, 16), 2, 1.0, 0.002, true},
                            {Index3(16, 16, 16), 3, 0.5, 0.005, true},
                            {Index3(32, 32, 16), 3, 1.0, 0.002, false}};
  std::uint64_t salt = 400;
  long long filled = 0;
  for (const Config& c : configs) {
    int mask_blocks = 0, total = 0;
    runRandomSequence(c, salt++, 40, &mask_blocks, &total, &filled);
    if (HasFailure()) return;
  }
  EXPECT_GT(filled, 0);
}

// A sparse map scrolled along x by 1-6 finest cells per step, the flight's pattern: the outer window's
// faces move too, and the T^2 shortcut fills blocks within T of them (inputs that left the window are
// checked through their wrapped slots). Fixed seeds; every step must equal the batch (1e-5 m^2 as above:
// outputs kept from before a scroll of the outer window were computed with vertex positions relative
// to its old edge, and can differ from the batch's in the last bit).
TEST(EdtIncremental, OuterFaceFillsEqualBatch) {
  long long face_filled = 0;
  for (const int levels : {2, 3}) {
    auto rng = test::seededRng(500 + levels);
    occupancy::OccupancyGrid grid = makeGrid(Index3(32, 32, 16), levels, 0.15, Index3(-7, 3, 2));
    testing::fillRandom(&grid, 0.003, 0.02, rng);
    MultiresEdt sut = makeEdt(grid);
    ASSERT_TRUE(sut.computeBatch(grid).isOk());
    std::uniform_int_distribution<int> step_cells(1, 6), count(0, 6);
    for (int step = 0; step < 50; ++step) {
      MapDelta delta;
      delta.addScroll(grid.scrollToCentre(grid.geometry().centreCell() + Index3(step_cells(rng), 0, 0)));
      for (int f = count(rng); f > 0; --f) randomFlip(&grid, &delta, rng);
      auto mask = sut.update(grid, delta);
      ASSERT_TRUE(mask.isOk());
      ASSERT_FALSE(mask.value().full);
      face_filled += sut.lastStats().face_filled_blocks;
      MultiresEdt batch = makeEdt(grid);
      ASSERT_TRUE(batch.computeBatch(grid).isOk());
      int failures = 0;
      test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
        const float got = sut.squaredDistanceM2(l, v), want = batch.squaredDistanceM2(l, v);
        if (std::abs(got - want) > 1e-5f && failures++ < 5) {
          ADD_FAILURE() << "L=" << levels << " step " << step << ": level " << l << " cell " << describe(v)
                        << " incremental " << got << " m^2, batch " << want << " m^2";
        }
      });
      if (failures) return;
    }
  }
  EXPECT_GT(face_filled, 0);
}

TEST(EdtIncremental, FlipsOnlyTouchFewBlocks) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(32, 32, 16), 3, 0.15, Index3(0, 0, 0));
  auto rng = test::seededRng(200);
  testing::fillRandom(&grid, 0.01, 0.0, rng);
  MultiresEdt sut = makeEdt(grid);
  ASSERT_TRUE(sut.computeBatch(grid).isOk());
  MapDelta delta;
  const Index3 v(3, -2, 1);
  ASSERT_TRUE(grid.setValue(0, v, kOcc).isOk());
  delta.changes.push_back({0, v, kOcc});
  auto mask = sut.update(grid, delta);
  ASSERT_TRUE(mask.isOk());
  EXPECT_FALSE(mask.value().full);
  EXPECT_TRUE(mask.value().covers(0, v));
  EXPECT_GT(mask.value().changedBlocks(), 0u);
  EXPECT_LE(mask.value().changedBlocks(), 5u * 5u * 5u);  // within T = 1 m (2 coarse cells) of the flip
}

TEST(EdtIncremental, InconsistentDeltaFallsBackToBatch) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 2, 0.15, Index3(0, 0, 0));
  MultiresEdt sut = makeEdt(grid);
  // Not initialised: a full recompute.
  auto first = sut.update(grid, {});
  ASSERT_TRUE(first.isOk());
  EXPECT_TRUE(first.value().full);
  // A scroll the delta does not report.
  grid.scrollToCentre(Index3(5, 0, 0));
  auto second = sut.update(grid, {});
  ASSERT_TRUE(second.isOk());
  EXPECT_TRUE(second.value().full);
  EXPECT_EQ(sut.geometry().offset(0), grid.geometry().offset(0));
}

TEST(EdtIncremental, NeedsAxisGrids) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 2, 0.15, Index3(0, 0, 0));
  EdtOptions opt;
  opt.incremental = false;
  MultiresEdt sut = makeEdt(grid, opt);
  EXPECT_FALSE(sut.update(grid, {}).isOk());
}

TEST(EdtState, ExportImportRoundTrip) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 3, 0.15, Index3(-4, 2, 9));
  auto rng = test::seededRng(300);
  testing::fillRandom(&grid, 0.05, 0.0, rng);
  MultiresEdt a = makeEdt(grid);
  ASSERT_TRUE(a.computeBatch(grid).isOk());
  const DistanceState s = a.exportState();
  MultiresEdt b = makeEdt(makeGrid(Index3(8, 8, 8), 3, 0.15, Index3::Zero()));
  ASSERT_TRUE(b.importState(s).isOk());
  test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
    ASSERT_NEAR(a.distanceM(l, v), b.distanceM(l, v), 1e-6);
  });
  DistanceState bad = s;
  bad.distances_m[3] = std::nanf("");
  EXPECT_FALSE(b.importState(bad).isOk());
  bad = s;
  bad.distances_m.pop_back();
  EXPECT_FALSE(b.importState(bad).isOk());
}

}  // namespace
}  // namespace scrollgrid::edt
