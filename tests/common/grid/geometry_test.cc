#include "scrollgrid/grid/geometry.h"

#include <set>

#include <gtest/gtest.h>

#include "scrollgrid/grid/box.h"
#include "support/random.h"

namespace scrollgrid::grid {
namespace {

// Floor division and modulo written plainly, the oracle for the bit operations.
int floorDiv(int a, int b) { return a / b - ((a % b != 0) && ((a < 0) != (b < 0))); }
int floorMod(int a, int b) { return a - floorDiv(a, b) * b; }

Geometry make(Index3 dims, int levels, double r0 = 0.15) {
  GridConfig c;
  c.dims_cells = dims;
  c.num_levels = levels;
  c.finest_cell_m = r0;
  return Geometry::create(c).value();
}

TEST(GeometryTest, ShiftsMatchFloorDivisionIncludingNegatives) {
  auto rng = test::seededRng(1);
  std::uniform_int_distribution<int> coord(-(1 << 20), 1 << 20);
  for (int i = 0; i < 20000; ++i) {
    const int v = i < 200 ? i - 100 : coord(rng);
    for (int n = 0; n < kMaxLevels; ++n) {
      ASSERT_EQ(parentCoord(v, n), floorDiv(v, 1 << n)) << "v=" << v << " n=" << n;
    }
  }
}

TEST(GeometryTest, WrapIndexIsAFloorModuloRoundTrip) {
  const Geometry g = make({16, 8, 4}, 3);
  auto rng = test::seededRng(2);
  std::uniform_int_distribution<int> coord(-100000, 100000);
  for (int i = 0; i < 20000; ++i) {
    const Index3 v(coord(rng), coord(rng), coord(rng));
    const std::size_t idx = g.wrapIndex(v);
    const std::size_t expected =
        (static_cast<std::size_t>(floorMod(v.x(), 16)) * 8 + floorMod(v.y(), 8)) * 4 + floorMod(v.z(), 4);
    ASSERT_EQ(idx, expected) << v.transpose();
    ASSERT_LT(idx, g.cellsPerLevel());
  }
}

TEST(GeometryTest, WindowCellsMapToDistinctSlots) {
  Geometry g = make({8, 8, 4}, 2);
  g.setCentre({-13, 7, -3});
  for (int l = 0; l < g.numLevels(); ++l) {
    std::set<std::size_t> seen;
    forEachCell(windowBox(g.offset(l), g.dims()), [&](const Index3& v) { seen.insert(g.wrapIndex(v)); });
    EXPECT_EQ(seen.size(), g.cellsPerLevel()) << "level " << l;
  }
}

TEST(GeometryTest, InsideTestMatchesRangeCheck) {
  Geometry g = make({16, 16, 8}, 4);
  auto rng = test::seededRng(3);
  std::uniform_int_distribution<int> coord(-300, 300);
  for (int t = 0; t < 50; ++t) {
    g.setCentre({coord(rng), coord(rng), coord(rng)});
    for (int i = 0; i < 2000; ++i) {
      const int l = i % g.numLevels();
      const Index3 v(coord(rng), coord(rng), coord(rng));
      const Index3 o = g.offset(l);
      const bool expected = (v.array() >= o.array()).all() && (v.array() < (o + g.dims()).array()).all();
      ASSERT_EQ(g.isInside(l, v), expected)
          << "level " << l << " v " << v.transpose() << " o " << o.transpose();
    }
  }
}

TEST(GeometryTest, CentringNestsEveryLevelWithTheRobotInCellHalfD) {
  Geometry g = make({16, 16, 8}, 4);
  auto rng = test::seededRng(4);
  std::uniform_int_distribution<int> coord(-5000, 5000);
  for (int t = 0; t < 2000; ++t) {
    const Index3 c0(coord(rng), coord(rng), coord(rng));
    g.setCentre(c0);
    for (int l = 0; l < g.numLevels(); ++l) {
      // The robot sits in grid cell d/2 of every level.
      ASSERT_EQ(Index3(parentOf(c0, l) - g.offset(l)), Index3(g.dims() / 2)) << "level " << l;
      if (l + 1 < g.numLevels()) {
        // Margins of level l inside level l+1 (in level-l cells): d/2 + b below and d/2 - b above.
        const Index3 b = g.partialOffset(l);
        const Index3 below = g.fineLo(l) - g.fineLo(l + 1);
        const Index3 above = g.fineHi(l + 1) - g.fineHi(l);
        ASSERT_EQ(Index3(below / (1 << l)), Index3(g.dims() / 2 + b))
            << "level " << l << " c0 " << c0.transpose();
        ASSERT_EQ(Index3(above / (1 << l)), Index3(g.dims() / 2 - b))
            << "level " << l << " c0 " << c0.transpose();
      }
    }
  }
}

TEST(GeometryTest, EveryFineCellOfTheOuterWindowHasExactlyOneActiveOwner) {
  Geometry g = make({8, 8, 4}, 3);
  for (const Index3& c0 : {Index3(0, 0, 0), Index3(-1, 3, -5), Index3(7, -9, 2), Index3(-31, -17, 13)}) {
    g.setCentre(c0);
    const Box outer{g.fineLo(g.coarsestLevel()), g.fineHi(g.coarsestLevel())};
    forEachCell(outer, [&](const Index3& v0) {
      int active = 0;
      for (int l = 0; l < g.numLevels(); ++l) active += g.isActive(l, parentOf(v0, l)) ? 1 : 0;
      // A partly covered coarse cell stays active, so a fine cell may see two active cells; its owner is the
      // finest, and that one is always active.
      const int owner = g.ownerLevel(v0);
      ASSERT_GE(owner, 0);
      ASSERT_TRUE(g.isActive(owner, parentOf(v0, owner))) << v0.transpose();
      ASSERT_GE(active, 1);
      for (int l = 0; l < owner; ++l) ASSERT_FALSE(g.isInside(l, parentOf(v0, l)));
    });
    EXPECT_EQ(g.ownerLevel(Index3(outer.hi)), -1);
    EXPECT_EQ(g.ownerLevel(Index3(outer.lo.array() - 1)), -1);
  }
}

TEST(GeometryTest, CoveredBoxHoldsExactlyTheFullyCoveredCells) {
  Geometry g = make({8, 8, 4}, 3);
  for (const Index3& c0 : {Index3(0, 0, 0), Index3(-1, 3, -5), Index3(5, -7, 3)}) {
    g.setCentre(c0);
    for (int l = 1; l < g.numLevels(); ++l) {
      const Box covered = coveredBox(g.offset(l - 1), g.dims());
      forEachCell(windowBox(g.offset(l), g.dims()), [&](const Index3& v) {
        ASSERT_EQ(covered.contains(v), g.isFullyCovered(l, v)) << "level " << l << " v " << v.transpose();
      });
    }
  }
}

TEST(GeometryTest, BoxDifferenceVisitsEachCellOnce) {
  auto rng = test::seededRng(5);
  std::uniform_int_distribution<int> lo(-6, 6), size(0, 7);
  for (int t = 0; t < 500; ++t) {
    const Box a{Index3(lo(rng), lo(rng), lo(rng)), Index3::Zero()};
    const Box b{Index3(lo(rng), lo(rng), lo(rng)), Index3::Zero()};
    Box aa{a.lo, Index3(a.lo.x() + size(rng), a.lo.y() + size(rng), a.lo.z() + size(rng))};
    Box bb{b.lo, Index3(b.lo.x() + size(rng), b.lo.y() + size(rng), b.lo.z() + size(rng))};
    std::multiset<std::tuple<int, int, int>> got, expected;
    forEachCellInDifference(aa, bb, [&](const Index3& v) { got.insert({v.x(), v.y(), v.z()}); });
    forEachCell(aa, [&](const Index3& v) {
      if (!bb.contains(v)) expected.insert({v.x(), v.y(), v.z()});
    });
    ASSERT_EQ(got, expected) << "case " << t;
  }
}

TEST(GeometryTest, RejectsBadConfigurations) {
  GridConfig c;
  c.num_levels = 0;
  EXPECT_FALSE(Geometry::create(c).isOk());
  c.num_levels = 9;
  EXPECT_FALSE(Geometry::create(c).isOk());
  c = GridConfig{};
  c.dims_cells = {64, 48, 32};
  EXPECT_FALSE(Geometry::create(c).isOk());
  EXPECT_NE(Geometry::create(c).status().message().find("dims_cells[1]"), std::string::npos);
  c.dims_cells = {2, 64, 64};
  EXPECT_FALSE(Geometry::create(c).isOk());
  c = GridConfig{};
  c.finest_cell_m = std::nan("");
  EXPECT_FALSE(Geometry::create(c).isOk());
  c.finest_cell_m = -0.1;
  EXPECT_FALSE(Geometry::create(c).isOk());
  c = GridConfig{};
  c.dims_cells = {1024, 1024, 1024};
  c.num_levels = 8;
  EXPECT_FALSE(Geometry::create(c).isOk());
  EXPECT_TRUE(Geometry::create(GridConfig{}).isOk());
}

TEST(GeometryTest, CellCentresAndPointLookupAgree) {
  Geometry g = make({16, 16, 8}, 3, 0.15);
  auto rng = test::seededRng(6);
  std::uniform_real_distribution<double> pos(-50, 50);
  for (int i = 0; i < 5000; ++i) {
    const Point3 p(pos(rng), pos(rng), pos(rng));
    for (int l = 0; l < 3; ++l) {
      const Index3 v = g.cellOf(l, p);
      const Point3 c = g.cellCentreM(l, v);
      ASSERT_LE((p - c).cwiseAbs().maxCoeff(), 0.5 * g.cellSizeM(l) + 1e-9);
    }
  }
}

}  // namespace
}  // namespace scrollgrid::grid
