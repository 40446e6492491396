// Start and goal on either side of the forest.

#include "scrollgrid/sim/mission.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace scrollgrid::sim {
namespace {

TEST(Mission, StartAndGoalLieOnEitherSideWithClearance) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    ForestParams fp;
    fp.seed = seed;
    const Forest forest = Forest::generate(fp).value();
    MissionParams mp;
    mp.seed = seed;
    const Result<Mission> sut = makeMission(forest, mp);
    ASSERT_TRUE(sut.isOk()) << sut.status().message();
    const Mission& m = sut.value();
    EXPECT_DOUBLE_EQ(m.start_m.x(), -5.0);
    EXPECT_DOUBLE_EQ(m.goal_m.x(), 55.0);
    EXPECT_DOUBLE_EQ(m.start_m.y(), m.goal_m.y());
    EXPECT_DOUBLE_EQ(m.start_m.z(), 1.0);  // the stated default altitude
    EXPECT_DOUBLE_EQ(m.goal_m.z(), 1.0);
    EXPECT_GE(forest.clearanceM(m.start_m), 2.0);
    EXPECT_GE(forest.clearanceM(m.goal_m), 2.0);
    EXPECT_DOUBLE_EQ(m.distanceM(), 60.0);
    EXPECT_NEAR(m.headingRad(), 0.0, 1e-12);
  }
}

TEST(Mission, LateralPositionFollowsTheSeedAndIsRepeatable) {
  const Forest forest({}, 50.0);
  MissionParams mp;
  mp.seed = 9;
  const Mission a = makeMission(forest, mp).value(), b = makeMission(forest, mp).value();
  EXPECT_EQ(a.start_m, b.start_m);
  EXPECT_GE(a.start_m.y(), 12.5);
  EXPECT_LE(a.start_m.y(), 37.5);
  mp.seed = 10;
  EXPECT_NE(makeMission(forest, mp).value().start_m.y(), a.start_m.y());
}

TEST(Mission, MovesTheLineOffATreeNearTheStart) {
  Tree t;
  t.position_m = {-5.0, 25.0};  // on the requested start
  t.trunk_radius_m = 0.3;
  t.height_m = 10.0;
  t.crown_base_m = 8.0;  // far above: only the trunk matters
  t.crown_radius_m = 2.0;
  const Forest forest({t}, 50.0);
  MissionParams mp;
  mp.y_m = 25.0;
  mp.altitude_m = 1.5;
  const Mission m = makeMission(forest, mp).value();
  EXPECT_GE(forest.clearanceM(m.start_m), 2.0);
  EXPECT_NEAR(std::abs(m.start_m.y() - 25.0), 2.5, 1e-9);  // the nearest 0.25 m step with 2 m clearance
  EXPECT_DOUBLE_EQ(m.start_m.z(), 1.5);
}

TEST(Mission, FailsWhenNoLineHasClearance) {
  std::vector<Tree> wall;
  for (double y = 0.0; y <= 10.0; y += 0.5) {
    Tree t;
    t.position_m = {0.0, y};
    wall.push_back(t);
  }
  const Forest forest(wall, 10.0);
  MissionParams mp;
  mp.margin_m = 0.0;
  EXPECT_FALSE(makeMission(forest, mp).isOk());
  mp.altitude_m = -1.0;
  EXPECT_FALSE(makeMission(forest, mp).isOk());
}

// A forest of trees without crowns: trunks of radius 0.2 m.
Tree trunk(double x, double y, double r = 0.2) {
  Tree t;
  t.position_m = Eigen::Vector2d(x, y);
  t.trunk_radius_m = r;
  t.height_m = 10.0;
  t.crown_base_m = 9.0;
  t.crown_radius_m = 0.0;
  return t;
}

Mission lineAtY(double y) {
  Mission m;
  m.start_m = Point3(-5.0, y, 1.0);
  m.goal_m = Point3(15.0, y, 1.0);
  return m;
}

TEST(Passage, OpenGroundIsPassable) {
  EXPECT_TRUE(hasPassage(Forest({}, 10.0), lineAtY(5.0), PassageParams{}).value());
}

TEST(Passage, AWallOfTrunksBlocksUnlessAGapFitsTheVehicle) {
  // Trunks along x = 5 every `pitch` metres from y = -20 to 30 (beyond the box): the gap between two
  // trunk surfaces is pitch - 0.4 m; the vehicle (radius 0.35 m) needs 0.7 m.
  auto wall = [](double pitch) {
    std::vector<Tree> trees;
    for (double y = -20.0; y <= 30.0; y += pitch) trees.push_back(trunk(5.0, y));
    return Forest(trees, 10.0);
  };
  // With 0.1 m cells gaps below 2 (0.35 - 0.1 sqrt(3) / 2) = 0.53 m are blocked for certain; gaps
  // between that and 0.7 m may pass (the lattice cannot tell); wider gaps pass.
  PassageParams p;
  p.cell_m = 0.1;
  EXPECT_FALSE(hasPassage(wall(0.6), lineAtY(5.0), p).value());  // 0.2 m gaps
  EXPECT_FALSE(hasPassage(wall(0.9), lineAtY(5.0), p).value());  // 0.5 m gaps
  EXPECT_TRUE(hasPassage(wall(1.5), lineAtY(5.0), p).value());   // 1.1 m gaps
  // A wall that ends within the box can be flown round; one that ends beyond it cannot.
  std::vector<Tree> short_wall;
  for (double y = 0.0; y <= 12.0; y += 0.5) short_wall.push_back(trunk(5.0, y));
  EXPECT_TRUE(hasPassage(Forest(short_wall, 10.0), lineAtY(5.0), p).value());
  p.lateral_margin_m = 5.0;  // the box's edge at y = 10: the wall reaches past it
  EXPECT_FALSE(hasPassage(Forest(short_wall, 10.0), lineAtY(5.0), p).value());
}

TEST(Passage, PassesUnderACrownButNotThroughIt) {
  // One tree whose crown (radius 30 m at its base) covers the whole box from z = 1.5 m up; trunk 0.2 m.
  Tree t = trunk(5.0, 5.0);
  t.crown_base_m = 1.5;
  t.crown_radius_m = 30.0;
  t.height_m = 40.0;
  const Forest forest({t}, 10.0);
  PassageParams p;
  p.z_hi_m = 1.6;
  // Below the crown base there is room: from 0.35 m above the ground to 0.35 m below the crown.
  EXPECT_TRUE(hasPassage(forest, lineAtY(0.0), p).value());
  // A crown from 0.9 m: the start itself (z = 1 m) lies inside it.
  Tree low = t;
  low.crown_base_m = 0.9;
  EXPECT_FALSE(hasPassage(Forest({low}, 10.0), lineAtY(0.0), p).value());
}

TEST(Passage, RejectsBadParameters) {
  PassageParams p;
  p.cell_m = 0.0;
  EXPECT_FALSE(hasPassage(Forest({}, 10.0), lineAtY(5.0), p).isOk());
  p = {};
  p.z_hi_m = 0.1;
  EXPECT_FALSE(hasPassage(Forest({}, 10.0), lineAtY(5.0), p).isOk());
}

// The same search with every tree checked at every node.
bool naivePassage(const Forest& forest, const Mission& m, const PassageParams& p) {
  const double h = p.cell_m, needed = p.radius_m - h * std::sqrt(3.0) / 2.0;
  const Point3 lo(std::min(m.start_m.x(), m.goal_m.x()) - p.lateral_margin_m,
                  std::min(m.start_m.y(), m.goal_m.y()) - p.lateral_margin_m, p.z_lo_m);
  const int nx =
      static_cast<int>(std::ceil((std::abs(m.goal_m.x() - m.start_m.x()) + 2 * p.lateral_margin_m) / h)) + 1;
  const int ny =
      static_cast<int>(std::ceil((std::abs(m.goal_m.y() - m.start_m.y()) + 2 * p.lateral_margin_m) / h)) + 1;
  const int nz = static_cast<int>(std::ceil((p.z_hi_m - p.z_lo_m) / h)) + 1;
  auto free = [&](int i, int j, int k) { return forest.clearanceM(lo + Point3(i, j, k) * h) >= needed; };
  auto node = [&](const Point3& q) {
    return std::array<int, 3>{std::clamp(static_cast<int>(std::lround((q.x() - lo.x()) / h)), 0, nx - 1),
                              std::clamp(static_cast<int>(std::lround((q.y() - lo.y()) / h)), 0, ny - 1),
                              std::clamp(static_cast<int>(std::lround((q.z() - lo.z()) / h)), 0, nz - 1)};
  };
  const std::array<int, 3> s = node(m.start_m), g = node(m.goal_m);
  if (!free(s[0], s[1], s[2]) || !free(g[0], g[1], g[2])) return false;
  std::set<std::array<int, 3>> seen{s};
  std::vector<std::array<int, 3>> todo{s};
  while (!todo.empty()) {
    const std::array<int, 3> c = todo.back();
    todo.pop_back();
    if (c == g) return true;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const std::array<int, 3> q{c[0] + di, c[1] + dj, c[2] + dk};
          if (q[0] < 0 || q[1] < 0 || q[2] < 0 || q[0] >= nx || q[1] >= ny || q[2] >= nz) continue;
          if (seen.count(q) || !free(q[0], q[1], q[2])) continue;
          seen.insert(q);
          todo.push_back(q);
        }
  }
  return false;
}

TEST(Passage, EqualsTheNaiveSearchOnRandomForests) {
  // Mesh trees block far less than cones: they need denser forests for both answers to occur.
  for (const auto& [kind, density] : {std::pair{TreeKind::kCone, 0.15}, std::pair{TreeKind::kMesh, 1.8}}) {
    int passable = 0;
    for (std::uint64_t seed = 1; seed <= 30; ++seed) {
      ForestParams fp;
      fp.trees = kind;
      fp.side_m = 12.0;
      fp.density_per_m2 = density + 0.02 * static_cast<double>(seed % 10);
      fp.seed = seed;
      const Forest forest = Forest::generate(fp).value();
      Mission m;
      m.start_m = Point3(-2.0, 3.0 + 0.2 * static_cast<double>(seed % 30), 1.0);
      m.goal_m = Point3(14.0, m.start_m.y(), 1.0);
      PassageParams p;
      p.cell_m = kind == TreeKind::kMesh ? 0.2 : 0.25;
      p.lateral_margin_m = 3.0;
      const bool got = hasPassage(forest, m, p).value();
      EXPECT_EQ(got, naivePassage(forest, m, p)) << toString(kind) << " seed " << seed;
      passable += got ? 1 : 0;
    }
    // Both answers occur, so the comparison covers both.
    EXPECT_GT(passable, 0) << toString(kind);
    EXPECT_LT(passable, 30) << toString(kind);
  }
}

}  // namespace
}  // namespace scrollgrid::sim
