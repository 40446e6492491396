// The corridor search: paths around walls and through forests keep the clearance (checked densely
// against the field), blocked goals are replaced by free ones, impossible goals give a best effort.

#include "scrollgrid/planning/corridor_search.h"

#include <random>

#include <gtest/gtest.h>

#include "support/analytic_fields.h"
#include "support/random.h"

namespace scrollgrid::planning {
namespace {

// Minimum field distance along the polyline, sampled every 2 cm.
double pathClearance(const DistanceField& field, const std::vector<Eigen::Vector3d>& path) {
  double best = 1e9;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double len = (path[i] - path[i - 1]).norm();
    const int n = std::max(1, static_cast<int>(len / 0.02));
    for (int k = 0; k <= n; ++k)
      best =
          std::min(best, field.distanceAt(path[i - 1] + (path[i] - path[i - 1]) * (double(k) / n), nullptr));
  }
  return best;
}

TEST(CorridorSearch, GoesAroundAWallAcrossTheStraightLine) {
  // Wall x in [4, 4.5], y in [-2, 2]: the straight line from (0,0) to (8,0) crosses it.
  const test::AnalyticField wall = test::makeWall(4.0, 0.5, -2.0, 2.0, 5.0);
  CorridorSearch sut;
  const SearchResult r = sut.search(wall, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(8, 0, 1));
  ASSERT_TRUE(r.found);
  ASSERT_GE(r.path_m.size(), 3u);
  EXPECT_LT((r.path_m.front() - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);
  EXPECT_LT((r.path_m.back() - Eigen::Vector3d(8, 0, 1)).norm(), 0.3);
  // Shortcutting leaves segments whose samples every half cell keep the clearance; between samples the
  // distance can dip by at most a quarter cell (the field is 1-Lipschitz).
  EXPECT_GE(pathClearance(wall, r.path_m), sut.options().clearance_m - 0.25 * sut.options().resolution_m);
  double max_y = 0.0;
  for (const auto& p : r.path_m) max_y = std::max(max_y, std::abs(p.y()));
  EXPECT_GT(max_y, 2.0) << "the path must pass the wall's end";
  EXPECT_LT(polylineLengthM(r.path_m), 14.0);
}

TEST(CorridorSearch, FindsClearPathsThroughForests) {
  int found = 0;
  for (int seed = 1; seed <= 30; ++seed) {
    test::ForestPatchParams p;
    p.x0_m = 0.0;
    p.x1_m = 12.0;
    p.y0_m = -6.0;
    p.y1_m = 6.0;
    p.density_per_m2 = 0.1;
    p.keep_clear_m = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(10.0, 0.0)};
    p.seed = static_cast<std::uint64_t>(seed);
    const test::AnalyticField forest = test::makeForestPatch(p);
    CorridorSearch sut;
    const SearchResult r = sut.search(forest, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(10, 0, 1));
    found += r.found;
    if (!r.found) continue;
    EXPECT_GE(pathClearance(forest, r.path_m), sut.options().clearance_m - 0.25 * sut.options().resolution_m)
        << "seed " << seed;
    EXPECT_LT(polylineLengthM(r.path_m), 10.0 * 1.6) << "seed " << seed;
  }
  EXPECT_GE(found, 28);
}

TEST(CorridorSearch, BlockedGoalIsReplacedByTheNearestFreeNode) {
  test::AnalyticField f(1.0);
  f.addCylinder(test::Cylinder{Eigen::Vector2d(6.0, 0.0), 0.8});
  CorridorSearch sut;
  const SearchResult r = sut.search(f, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(6, 0, 1));  // goal inside
  ASSERT_TRUE(r.found);
  const Eigen::Vector3d end = r.path_m.back();
  EXPECT_GE(f.distanceAt(end, nullptr), sut.options().clearance_m);
  EXPECT_LT((end - Eigen::Vector3d(6, 0, 1)).norm(),
            0.8 + sut.options().clearance_m + sut.options().resolution_m);
}

TEST(CorridorSearch, UnreachableGoalGivesTheNearestReachableNode) {
  // The goal is enclosed by a box wall all around (a closed room), too large to substitute.
  test::AnalyticField f(1.0);
  f.addBox(test::Box{Eigen::Vector3d(4, -5, -5), Eigen::Vector3d(4.5, 5, 5)});
  CorridorSearch sut(SearchOptions{.horizontal_margin_m = 1.0, .vertical_margin_m = 0.3});
  const SearchResult r = sut.search(f, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(8, 0, 1));
  EXPECT_FALSE(r.found);
  ASSERT_FALSE(r.path_m.empty());
  EXPECT_LT(r.path_m.back().x(), 4.0);
  EXPECT_GT(r.path_m.back().x(), 2.5);
}

TEST(CorridorSearch, StartsNextToAnObstacle) {
  // The start is 0.2 m from a tree, below the search clearance: the vehicle must still get out.
  test::AnalyticField f(1.0);
  f.addCylinder(test::Cylinder{Eigen::Vector2d(0.0, 0.7), 0.5});
  CorridorSearch sut;
  const SearchResult r = sut.search(f, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(6, 0, 1));
  EXPECT_TRUE(r.found);
  EXPECT_GE(pathClearance(f, r.path_m), 0.2 - 1e-3);
}

TEST(CorridorSearch, RespectsTheDeadline) {
  const test::AnalyticField wall = test::makeWall(4.0, 0.5, -50.0, 50.0, 5.0);
  CorridorSearch sut(SearchOptions{.horizontal_margin_m = 20.0});
  const SearchResult r =
      sut.search(wall, Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(8, 0, 1), std::chrono::steady_clock::now());
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.found);
  EXPECT_LE(r.expansions, 128);
}

TEST(Polyline, PointAlongAndLength) {
  const std::vector<Eigen::Vector3d> path = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(3, 0, 0),
                                             Eigen::Vector3d(3, 4, 0)};
  EXPECT_DOUBLE_EQ(polylineLengthM(path), 7.0);
  EXPECT_LT((pointAlong(path, -1.0) - path[0]).norm(), 1e-15);
  EXPECT_LT((pointAlong(path, 1.5) - Eigen::Vector3d(1.5, 0, 0)).norm(), 1e-15);
  EXPECT_LT((pointAlong(path, 5.0) - Eigen::Vector3d(3, 2, 0)).norm(), 1e-15);
  EXPECT_LT((pointAlong(path, 70.0) - path[2]).norm(), 1e-15);
}

}  // namespace
}  // namespace scrollgrid::planning
