// Batch multiresolution EDT against the brute-force reference, within the bound of docs/EDT.md.

#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "edt_test_util.h"

namespace scrollgrid::edt {
namespace {

using testing::describe;
using testing::fillRandom;
using testing::kFree;
using testing::kOcc;
using testing::makeEdt;
using testing::makeGrid;
using testing::stateBoundM;

struct Errors {
  double max_over = 0.0;   // d_edt - d_ref > 0
  double max_under = 0.0;  // d_ref - d_edt > 0
  long long cells = 0;
  long long differ = 0;  // cells with |error| > 1e-4 m
};

// Compares every active cell (never occluded ones); returns the errors seen.
Errors expectWithinBound(const occupancy::OccupancyGrid& grid, const MultiresEdt& edt, double bound_m,
                         const std::string& what, bool unknown_is_obstacle = false) {
  const test::EdtReference ref = test::bruteForceEdt(grid, edt.truncationM(), unknown_is_obstacle);
  Errors e;
  int failures = 0;
  test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
    const double got = edt.distanceM(l, v);
    const double want = ref.at(l, v);
    ++e.cells;
    e.max_over = std::max(e.max_over, got - want);
    e.max_under = std::max(e.max_under, want - got);
    if (std::abs(got - want) > 1e-4) ++e.differ;
    if (std::abs(got - want) > bound_m + 1e-4 && failures++ < 5) {
      ADD_FAILURE() << what << ": level " << l << " cell " << describe(v) << " edt " << got
                    << " m, reference " << want << " m, bound " << bound_m << " m";
    }
  });
  return e;
}

struct Case {
  Index3 dims;
  int levels;
};

TEST(EdtBatch, UniformIsExact) {
  auto rng = test::seededRng(1);
  std::uniform_int_distribution<int> c(-40, 40);
  for (const double density : {0.0, 0.01, 0.05, 0.3, 1.0}) {
    for (int rep = 0; rep < 4; ++rep) {
      occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 1, 0.15, Index3(c(rng), c(rng), c(rng)));
      fillRandom(&grid, density, 0.1, rng);
      MultiresEdt edt = makeEdt(grid);
      ASSERT_TRUE(edt.computeBatch(grid).isOk());
      const Errors e = expectWithinBound(grid, edt, 0.0, "uniform density " + std::to_string(density));
      EXPECT_EQ(e.differ, 0);
    }
  }
}

// Many random small grids, L = 1..4, random centres (negative too, both partial-offset parities),
// densities from empty to full.
TEST(EdtBatch, RandomGridsWithinStatedBound) {
  auto rng = test::seededRng(2);
  std::uniform_int_distribution<int> c(-70, 70);
  const Case cases[] = {{Index3(16, 16, 8), 1}, {Index3(16, 16, 8), 2}, {Index3(16, 16, 8), 3},
                        {Index3(16, 16, 8), 4}, {Index3(8, 8, 8), 1},   {Index3(8, 8, 8), 2},
                        {Index3(8, 8, 8), 3},   {Index3(8, 8, 8), 4}};
  const double densities[] = {0.0, 0.002, 0.01, 0.03, 0.1, 0.4, 1.0};
  for (const Case& k : cases) {
    Errors worst;
    for (int rep = 0; rep < 14; ++rep) {
      Index3 c0(c(rng), c(rng), c(rng));
      // Force both parities of the partial offsets across repetitions.
      if (rep % 2 == 0) c0 = Index3(c0.x() | 1, c0.y() | 2, c0.z() & ~1);
      occupancy::OccupancyGrid grid = makeGrid(k.dims, k.levels, 0.15, c0);
      const double density = densities[rep % 7];
      fillRandom(&grid, density, 0.1, rng);
      for (const bool in_place : {false, true}) {  // NOLINT
        EdtOptions opt;
        opt.incremental = !in_place;
        opt.truncation_m = rep % 3 == 0 ? 2.0 : 1.0;
        MultiresEdt edt = makeEdt(grid, opt);
        ASSERT_TRUE(edt.computeBatch(grid).isOk());
        const std::string what = "L=" + std::to_string(k.levels) + " dims " + describe(k.dims) + " c0 " +
                                 describe(c0) + " density " + std::to_string(density) +
                                 (in_place ? " in place" : " axis grids");
        const Errors e = expectWithinBound(grid, edt, stateBoundM(k.levels, 0.15), what);
        worst.max_over = std::max(worst.max_over, e.max_over);
        worst.max_under = std::max(worst.max_under, e.max_under);
        worst.cells += e.cells;
        worst.differ += e.differ;
      }
    }
    std::printf(
        "L=%d dims %dx%dx%d: max over %.4f m, max under %.4f m, %lld of %lld cells differ, bound %.4f m\n",
        k.levels, k.dims.x(), k.dims.y(), k.dims.z(), worst.max_over, worst.max_under, worst.differ,
        worst.cells, stateBoundM(k.levels, 0.15));
    if (k.levels == 1) {
      EXPECT_EQ(worst.differ, 0);
    }
  }
}

// Skipping blocks farther than T from anything finite changes nothing.
TEST(EdtBatch, SparseEqualsDense) {
  auto rng = test::seededRng(6);
  std::uniform_int_distribution<int> c(-70, 70);
  for (int levels = 1; levels <= 4; ++levels) {
    for (const double density : {0.0, 0.001, 0.01, 0.1}) {
      const Index3 dims = levels == 4 ? Index3(8, 8, 8) : Index3(16, 16, 8);
      occupancy::OccupancyGrid grid = makeGrid(dims, levels, 0.15, Index3(c(rng), c(rng), c(rng)));
      fillRandom(&grid, density, 0.05, rng);
      for (const bool incremental : {false, true}) {
        EdtOptions dense_opt;
        dense_opt.sparse_batch = false;
        dense_opt.incremental = incremental;
        EdtOptions sparse_opt = dense_opt;
        sparse_opt.sparse_batch = true;
        MultiresEdt dense = makeEdt(grid, dense_opt), sparse = makeEdt(grid, sparse_opt);
        ASSERT_TRUE(dense.computeBatch(grid).isOk());
        ASSERT_TRUE(sparse.computeBatch(grid).isOk());
        test::forEachActiveCell(grid.geometry(), [&](int l, const Index3& v) {
          ASSERT_EQ(sparse.squaredDistanceM2(l, v), dense.squaredDistanceM2(l, v))
              << "L=" << levels << " density " << density << " level " << l << " cell " << describe(v);
        });
      }
    }
  }
}

TEST(EdtBatch, UnknownAsObstacle) {
  auto rng = test::seededRng(3);
  for (int levels = 1; levels <= 3; ++levels) {
    occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), levels, 0.15, Index3(-5, 9, 3));
    fillRandom(&grid, 0.0, 0.02, rng);
    EdtOptions opt;
    opt.unknown_is_obstacle = true;
    MultiresEdt edt = makeEdt(grid, opt);
    ASSERT_TRUE(edt.computeBatch(grid).isOk());
    expectWithinBound(grid, edt, stateBoundM(levels, 0.15), "unknown as obstacle", true);
  }
}

// One-cell walls through the whole window at every level, along each axis.
TEST(EdtBatch, OneCellWalls) {
  for (int levels = 1; levels <= 4; ++levels) {
    for (int axis = 0; axis < 3; ++axis) {
      occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), levels, 0.15, Index3(3, -7, 5));
      const grid::Geometry& g = grid.geometry();
      const double wall_m = 0.15 * 2.5;  // a plane crossing every level's window
      test::forEachActiveCell(g, [&](int l, const Index3& v) {
        const bool on = g.cellOf(l, grid::Point3::Constant(wall_m))[axis] == v[axis];
        ASSERT_TRUE(grid.setValue(l, v, on ? kOcc : kFree).isOk());
      });
      MultiresEdt edt = makeEdt(grid);
      ASSERT_TRUE(edt.computeBatch(grid).isOk());
      expectWithinBound(grid, edt, stateBoundM(levels, 0.15), "wall axis " + std::to_string(axis));
    }
  }
}

// Obstacles only on the outer window's border cells, and on the finest window's border.
TEST(EdtBatch, ObstaclesOnWindowBorder) {
  for (int levels = 1; levels <= 4; ++levels) {
    for (int which = 0; which < 2; ++which) {
      occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), levels, 0.15, Index3(-3, 5, -1));
      const grid::Geometry& g = grid.geometry();
      const int border_level = which == 0 ? g.coarsestLevel() : 0;
      test::forEachActiveCell(g, [&](int l, const Index3& v) {
        const Index3 q = v - g.offset(l);
        const bool border =
            l == border_level && ((q.array() == 0).any() || (q.array() == g.dims().array() - 1).any());
        ASSERT_TRUE(grid.setValue(l, v, border ? kOcc : kFree).isOk());
      });
      MultiresEdt edt = makeEdt(grid);
      ASSERT_TRUE(edt.computeBatch(grid).isOk());
      expectWithinBound(grid, edt, stateBoundM(levels, 0.15),
                        "border of level " + std::to_string(border_level));
    }
  }
}

TEST(EdtBatch, EmptyGridIsTruncationEverywhere) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 3, 0.15, Index3(1, 2, 3));
  auto rng = test::seededRng(4);
  fillRandom(&grid, 0.0, 0.5, rng);
  MultiresEdt edt = makeEdt(grid);
  ASSERT_TRUE(edt.computeBatch(grid).isOk());
  test::forEachActiveCell(grid.geometry(),
                          [&](int l, const Index3& v) { ASSERT_EQ(edt.distanceM(l, v), 1.0); });
}

TEST(EdtBatch, FullGridIsZeroEverywhere) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 4, 0.15, Index3(-9, 2, 7));
  auto rng = test::seededRng(5);
  fillRandom(&grid, 1.0, 0.0, rng);
  MultiresEdt edt = makeEdt(grid);
  ASSERT_TRUE(edt.computeBatch(grid).isOk());
  test::forEachActiveCell(grid.geometry(),
                          [&](int l, const Index3& v) { ASSERT_EQ(edt.distanceM(l, v), 0.0); });
}

TEST(EdtBatch, RejectsOtherConfiguration) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 2, 0.15, Index3::Zero());
  grid::GridConfig other = grid.geometry().config();
  other.num_levels = 3;
  auto sut = MultiresEdt::create(other, {});
  ASSERT_TRUE(sut.isOk());
  EXPECT_FALSE(sut.value().computeBatch(grid).isOk());
  EdtOptions bad;
  bad.truncation_m = -1.0;
  EXPECT_FALSE(MultiresEdt::create(other, bad).isOk());
  for (const int threads : {0, -2, 65}) {
    EdtOptions no_threads;
    no_threads.threads = threads;
    auto r = MultiresEdt::create(other, no_threads);
    ASSERT_FALSE(r.isOk()) << threads;
    EXPECT_NE(r.status().message().find("threads"), std::string::npos) << r.status().message();
  }
}

}  // namespace
}  // namespace scrollgrid::edt
