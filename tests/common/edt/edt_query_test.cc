// Distance and gradient queries: finite differences, analytic scenes, level boundaries, outside.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "edt_test_util.h"
#include "support/edt_reference.h"
#include "support/random.h"

namespace scrollgrid::edt {
namespace {

using testing::kFree;
using testing::kOcc;
using testing::makeEdt;
using testing::makeGrid;
using testing::stateBoundM;

grid::Point3 randomPointInside(const grid::Geometry& g, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const grid::Point3 lo = g.outerLoM(), hi = g.outerHiM();
  return lo + (hi - lo).cwiseProduct(grid::Point3(u(rng), u(rng), u(rng)));
}

// True when p is at least margin (in cells of its owner level) from where the 8-cell stencil or the
// owner level changes.
// True when the 8-cell stencil of p stays inside the outer window (next to its edge the
// interpolation blends toward T, the value outside).
bool stencilInside(const grid::Geometry& g, const grid::Point3& p) {
  const int l = g.ownerLevelOf(p);
  if (l < 0) return false;
  const double r = g.cellSizeM(l);
  return ((p - g.outerLoM()).array() > r).all() && ((g.outerHiM() - p).array() > r).all();
}

bool awayFromStencilChanges(const grid::Geometry& g, const grid::Point3& p, double margin_m) {
  const int l = g.ownerLevelOf(p);
  if (l < 0) return false;
  const double r = g.cellSizeM(l);
  for (int a = 0; a < 3; ++a) {
    const double u = p[a] / r - 0.5;
    const double frac = u - std::floor(u);
    if (frac * r < margin_m || (1.0 - frac) * r < margin_m) return false;
    for (const double s : {-margin_m, margin_m}) {
      grid::Point3 q = p;
      q[a] += s;
      if (g.ownerLevelOf(q) != l) return false;
    }
  }
  return true;
}

TEST(EdtQuery, GradientMatchesFiniteDifferences) {
  auto rng = test::seededRng(21);
  for (int levels = 1; levels <= 3; ++levels) {
    occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), levels, 0.15, Index3(5, -3, 2));
    testing::fillRandom(&grid, 0.03, 0.0, rng);
    MultiresEdt sut = makeEdt(grid);
    ASSERT_TRUE(sut.computeBatch(grid).isOk());
    const double h = 1e-6;
    int checked = 0;
    for (int i = 0; i < 3000; ++i) {
      const grid::Point3 p = randomPointInside(grid.geometry(), rng);
      if (!awayFromStencilChanges(grid.geometry(), p, 10 * h)) continue;
      Eigen::Vector3d grad;
      sut.distanceAt(p, &grad);
      for (int a = 0; a < 3; ++a) {
        grid::Point3 lo = p, hi = p;
        lo[a] -= h;
        hi[a] += h;
        const double fd = (sut.distanceAt(hi) - sut.distanceAt(lo)) / (2 * h);
        ASSERT_NEAR(grad[a], fd, 1e-4) << "L=" << levels << " axis " << a << " at " << p.transpose();
      }
      ++checked;
    }
    EXPECT_GT(checked, 1000);
  }
}

// An occupied plane z = z_c (cell centres): the interpolated distance is |p_z - z_c| exactly with one
// level once the point is a cell away from the plane; with L levels the error is within the stated
// query bound delta_L + 2 sqrt(3) r_l (docs/EDT.md).
TEST(EdtQuery, PlaneScene) {
  for (int levels = 1; levels <= 3; ++levels) {
    occupancy::OccupancyGrid grid = makeGrid(Index3(32, 32, 16), levels, 0.1, Index3(0, 0, 0));
    const grid::Geometry& g = grid.geometry();
    const double plane_m = -0.35;  // inside level 0's window (z from -0.8 m to 0.8 m)
    test::forEachActiveCell(g, [&](int l, const Index3& v) {
      const bool on = g.cellOf(l, grid::Point3(0, 0, plane_m)).z() == v.z();
      ASSERT_TRUE(grid.setValue(l, v, on ? kOcc : kFree).isOk());
    });
    MultiresEdt sut = makeEdt(grid);
    ASSERT_TRUE(sut.computeBatch(grid).isOk());
    const double zc0 = g.cellCentreM(0, g.cellOf(0, grid::Point3(0, 0, plane_m))).z();
    auto rng = test::seededRng(22 + levels);
    double worst = 0.0;
    for (int i = 0; i < 5000; ++i) {
      const grid::Point3 p = randomPointInside(g, rng);
      const int l = g.ownerLevelOf(p);
      // The true distance to the plane of the level-0 centres; coarser levels' plane cells are centred
      // elsewhere, which the budget covers.
      if (!stencilInside(g, p)) continue;
      const double want = std::min(1.0, std::abs(p.z() - zc0));
      if (want < 0.1 || want > 0.9) continue;
      const double got = sut.distanceAt(p);
      const double budget =
          levels == 1 ? 1e-5 : stateBoundM(levels, 0.1) + 2 * std::sqrt(3.0) * g.cellSizeM(l);
      worst = std::max(worst, std::abs(got - want));
      ASSERT_NEAR(got, want, budget) << "L=" << levels << " at " << p.transpose() << " level " << l;
    }
    std::printf("plane L=%d: max |error| %.4f m\n", levels, worst);
  }
}

// A vertical cylinder of radius 0.5 m: cells whose centre is inside are occupied. Budget against the
// true distance max(0, rho - R): r sqrt(2) for the discretisation plus r for interpolation with one
// level, plus delta_L + 2 sqrt(3) r_l with L levels.
TEST(EdtQuery, CylinderScene) {
  for (int levels = 1; levels <= 3; ++levels) {
    occupancy::OccupancyGrid grid = makeGrid(Index3(32, 32, 16), levels, 0.1, Index3(0, 0, 0));
    const grid::Geometry& g = grid.geometry();
    const Eigen::Vector2d axis(0.23, -0.31);
    const double radius = 0.5;
    test::forEachActiveCell(g, [&](int l, const Index3& v) {
      const grid::Point3 c = g.cellCentreM(l, v);
      const bool in = (Eigen::Vector2d(c.x(), c.y()) - axis).norm() <= radius;
      ASSERT_TRUE(grid.setValue(l, v, in ? kOcc : kFree).isOk());
    });
    MultiresEdt sut = makeEdt(grid);
    ASSERT_TRUE(sut.computeBatch(grid).isOk());
    auto rng = test::seededRng(30 + levels);
    double worst = 0.0;
    for (int i = 0; i < 5000; ++i) {
      const grid::Point3 p = randomPointInside(g, rng);
      const int l = g.ownerLevelOf(p);
      const double rho = (Eigen::Vector2d(p.x(), p.y()) - axis).norm();
      if (!stencilInside(g, p)) continue;
      const double want = std::max(0.0, rho - radius);
      if (want > 0.7) continue;  // stay clear of the truncation
      const double got = sut.distanceAt(p);
      const double r = g.cellSizeM(l);
      double budget = r * std::sqrt(2.0) + r;
      if (levels > 1) budget += stateBoundM(levels, 0.1) + 2 * std::sqrt(3.0) * r;
      worst = std::max(worst, std::abs(got - want));
      ASSERT_NEAR(got, want, budget) << "L=" << levels << " at " << p.transpose() << " level " << l;
    }
    std::printf("cylinder L=%d: max |error| %.4f m\n", levels, worst);
  }
}

// Across a level boundary the interpolation switches stencils; the jump is at most
// 2 delta_L + 6 sqrt(3) r_l (r_l the finer level), docs/EDT.md.
TEST(EdtQuery, BoundedJumpAcrossLevelBoundaries) {
  auto rng = test::seededRng(40);
  for (int levels = 2; levels <= 3; ++levels) {
    occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), levels, 0.15, Index3(3, 8, -5));
    testing::fillRandom(&grid, 0.02, 0.0, rng);
    MultiresEdt sut = makeEdt(grid);
    ASSERT_TRUE(sut.computeBatch(grid).isOk());
    const grid::Geometry& g = grid.geometry();
    double worst = 0.0;
    int crossings = 0;
    for (int i = 0; i < 20000; ++i) {
      const grid::Point3 p = randomPointInside(g, rng);
      const int a = i % 3;
      // Snap to the nearest boundary of level l along axis a.
      const int l = std::uniform_int_distribution<int>(0, levels - 2)(rng);
      const double lo = g.fineLo(l)[a] * 0.15, hi = g.fineHi(l)[a] * 0.15;
      grid::Point3 q = p;
      q[a] = i % 2 ? lo : hi;
      grid::Point3 q2 = q;
      q[a] -= 1e-7;
      q2[a] += 1e-7;
      const int l1 = g.ownerLevelOf(q), l2 = g.ownerLevelOf(q2);
      if (l1 == l2 || l1 < 0 || l2 < 0) continue;
      ++crossings;
      const double jump = std::abs(sut.distanceAt(q) - sut.distanceAt(q2));
      worst = std::max(worst, jump);
      const double bound = 2 * stateBoundM(levels, 0.15) + 6 * std::sqrt(3.0) * g.cellSizeM(std::min(l1, l2));
      ASSERT_LE(jump, bound) << "at " << q.transpose() << " levels " << l1 << "/" << l2;
    }
    EXPECT_GT(crossings, 1000);
    std::printf("level boundary L=%d: max jump %.4f m over %d crossings\n", levels, worst, crossings);
  }
}

TEST(EdtQuery, TruncationOutsideTheGrid) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 2, 0.15, Index3::Zero());
  auto rng = test::seededRng(41);
  testing::fillRandom(&grid, 0.5, 0.0, rng);
  MultiresEdt sut = makeEdt(grid);
  ASSERT_TRUE(sut.computeBatch(grid).isOk());
  Eigen::Vector3d grad;
  EXPECT_EQ(sut.distanceAt(grid::Point3(100, 0, 0), &grad), 1.0);
  EXPECT_EQ(grad, Eigen::Vector3d::Zero());
  EXPECT_EQ(sut.distanceAt(grid::Point3(0, 0, std::nan(""))), 1.0);
  EXPECT_EQ(sut.distanceAt(grid.geometry().outerHiM()), 1.0);  // the high edge is outside
}

TEST(EdtQuery, BatchMatchesSingleQueries) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), 3, 0.15, Index3(-7, 4, 1));
  auto rng = test::seededRng(42);
  testing::fillRandom(&grid, 0.02, 0.0, rng);
  MultiresEdt sut = makeEdt(grid);
  ASSERT_TRUE(sut.computeBatch(grid).isOk());
  std::vector<grid::Point3> pts(200);
  for (auto& p : pts) p = randomPointInside(grid.geometry(), rng);
  std::vector<double> d(pts.size());
  std::vector<Eigen::Vector3d> gr(pts.size());
  sut.distancesAt(pts, d, gr);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector3d g1;
    EXPECT_EQ(d[i], sut.distanceAt(pts[i], &g1));
    EXPECT_EQ(gr[i], g1);
  }
  std::vector<double> d2(pts.size());
  sut.distancesAt(pts, d2, {});
  EXPECT_EQ(d, d2);
}

// At a cell centre the interpolation returns the cell's own value.
TEST(EdtQuery, InterpolatesCellValuesAtCentres) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 3, 0.15, Index3(1, -2, 3));
  auto rng = test::seededRng(43);
  testing::fillRandom(&grid, 0.05, 0.0, rng);
  MultiresEdt sut = makeEdt(grid);
  ASSERT_TRUE(sut.computeBatch(grid).isOk());
  const grid::Geometry& g = grid.geometry();
  test::forEachActiveCell(g, [&](int l, const Index3& v) {
    const grid::Point3 c = g.cellCentreM(l, v);
    if (g.ownerLevelOf(c) != l) return;  // a partly covered cell's centre is owned by the finer level
    ASSERT_NEAR(sut.distanceAt(c), sut.distanceM(l, v), 1e-6) << "level " << l << " " << testing::describe(v);
  });
}

}  // namespace
}  // namespace scrollgrid::edt

namespace scrollgrid::edt {
namespace {

using testing::fillRandom;

// The distance from p to the nearest occupied cell's volume (its box), brute force over every active cell.
double distanceToOccupiedBoxes(const occupancy::OccupancyGrid& grid, const Point3& p, double limit_m) {
  const grid::Geometry& g = grid.geometry();
  double best = limit_m;
  test::forEachActiveCell(g, [&](int l, const Index3& v) {
    if (grid.state(l, v) != occupancy::CellState::kOccupied) return;
    const Point3 c = g.cellCentreM(l, v);
    const double h = 0.5 * g.cellSizeM(l);
    const Eigen::Vector3d out = ((p - c).cwiseAbs().array() - h).max(0.0).matrix();
    best = std::min(best, out.norm());
  });
  return best;
}

// MultiresEdt::lowerBoundAt's promise, a conservative distance: never above the true distance to
// the occupied volume, on random multiresolution grids (L = 1..3, both partial-offset parities) and
// random points in them; and not far below it where the nearest obstacle lies in the finest level.
TEST(EdtQuery, LowerBoundNeverExceedsTheDistanceToOccupiedVolumes) {
  auto rng = test::seededRng(23);
  std::uniform_int_distribution<int> c(-40, 40);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double densities[] = {0.002, 0.01, 0.03, 0.1};
  double worst_gap_fine = 0.0;
  long long points = 0;
  for (int levels = 1; levels <= 3; ++levels) {
    for (int rep = 0; rep < 8; ++rep) {
      Index3 c0(c(rng), c(rng), c(rng));
      if (rep % 2 == 0) c0 = Index3(c0.x() | 1, c0.y() | 2, c0.z() & ~1);
      occupancy::OccupancyGrid grid = makeGrid(Index3(16, 16, 8), levels, 0.15, c0);
      fillRandom(&grid, densities[rep % 4], 0.1, rng);
      EdtOptions opt;
      opt.truncation_m = 1.0;
      MultiresEdt edt = makeEdt(grid, opt);
      ASSERT_TRUE(edt.computeBatch(grid).isOk());
      const grid::Geometry& g = grid.geometry();
      const int outer = levels - 1;
      const double r = g.cellSizeM(outer);
      const Eigen::Vector3d lo = g.offset(outer).cast<double>() * r;
      const Eigen::Vector3d span = g.dims().cast<double>() * r;
      for (int i = 0; i < 400; ++i) {
        const Point3 p = lo + Eigen::Vector3d(unit(rng), unit(rng), unit(rng)).cwiseProduct(span);
        const double truth = distanceToOccupiedBoxes(grid, p, 1e9);
        const double bound = edt.lowerBoundAt(p);
        ++points;
        EXPECT_LE(bound, truth + 1e-9) << "L=" << levels << " p " << p.transpose() << " truth " << truth;
        if (levels == 1 && bound > 0.0 && truth < 0.7)
          worst_gap_fine = std::max(worst_gap_fine, truth - bound);
      }
    }
  }
  std::printf("lower bound: %lld points, largest gap below the truth (one level, near obstacles) %.3f m\n",
              points, worst_gap_fine);
  EXPECT_LE(worst_gap_fine, 2.0 * std::sqrt(3.0) * 0.15);
}

TEST(EdtQuery, LowerBoundOfANonFinitePointIsNaN) {
  occupancy::OccupancyGrid grid = makeGrid(Index3(8, 8, 8), 2, 0.15, Index3::Zero());
  MultiresEdt edt = makeEdt(grid);
  ASSERT_TRUE(edt.computeBatch(grid).isOk());
  EXPECT_TRUE(std::isnan(edt.lowerBoundAt(Point3(std::numeric_limits<double>::quiet_NaN(), 0, 0))));
}

}  // namespace
}  // namespace scrollgrid::edt
