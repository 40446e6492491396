// Start and goal on either side of the forest.

#include "scrollgrid/sim/mission.h"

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

}  // namespace
}  // namespace scrollgrid::sim
