// Collision, success and timeout on constructed near misses, and a flown mission.

#include "scrollgrid/sim/run_monitor.h"

#include <cmath>

#include <gtest/gtest.h>

namespace scrollgrid::sim {
namespace {

// One trunk (radius 0.3 m) at (10, 0), its crown far above the flight.
Forest oneTree() {
  Tree t;
  t.position_m = {10.0, 0.0};
  t.trunk_radius_m = 0.3;
  t.height_m = 12.0;
  t.crown_base_m = 6.0;
  t.crown_radius_m = 2.0;
  return Forest({t}, 20.0);
}

Mission line(double y) {
  Mission m;
  m.start_m = {0.0, y, 1.0};
  m.goal_m = {20.0, y, 1.0};
  return m;
}

Odometry at(double t, const Point3& p) {
  Odometry o;
  o.time_s = t;
  o.position_m = p;
  return o;
}

// Flies the mission's line at 2 m/s, sampled at `rate_hz`, until the monitor decides.
RunMetrics flyLine(const Forest& forest, const Mission& m, double rate_hz, RunMonitorParams params = {}) {
  RunMonitor sut = RunMonitor::create(forest, m, params).value();
  const double v = 2.0;
  for (int k = 0; !sut.finished() && k < 100000; ++k) {
    const double t = k / rate_hz;
    const double s = std::min(1.0, v * t / m.distanceM());
    sut.add(at(t, m.start_m + s * (m.goal_m - m.start_m)));
  }
  return sut.metrics();
}

TEST(RunMonitor, NearMissJustOutsideTheRadiusSucceeds) {
  const RunMetrics r = flyLine(oneTree(), line(0.3 + 0.36), 20.0);
  EXPECT_EQ(r.outcome, RunOutcome::kSuccess);
  EXPECT_NEAR(r.min_tree_clearance_m, 0.36, 1e-3);
  EXPECT_NEAR(r.min_clearance_m, 0.36, 1e-3);
  ASSERT_EQ(r.collided.size(), 3u);
  EXPECT_FALSE(r.collided[0]);                      // 0.25 m
  EXPECT_FALSE(r.collided[1]);                      // 0.35 m
  EXPECT_TRUE(r.collided[2]);                       // 0.5 m
  EXPECT_NEAR(r.outcome_time_s, 19.5 / 2.0, 0.01);  // the goal sphere is entered 0.5 m early
}

TEST(RunMonitor, NearMissJustInsideTheRadiusIsACollision) {
  const RunMetrics r = flyLine(oneTree(), line(0.3 + 0.34), 20.0);
  EXPECT_EQ(r.outcome, RunOutcome::kCollision);
  EXPECT_FALSE(r.collided[0]);
  EXPECT_TRUE(r.collided[1]);
  EXPECT_TRUE(r.collided[2]);
  // First contact where the clearance drops below 0.35 m, before the closest approach at x = 10.
  EXPECT_LT(r.collision_point_m.x(), 10.0);
  EXPECT_GT(r.collision_point_m.x(), 9.0);
  EXPECT_NEAR(r.outcome_time_s, r.collision_point_m.x() / 2.0, 0.05);
}

TEST(RunMonitor, CatchesAGrazeBetweenSparseSamples) {
  const Forest forest = oneTree();
  RunMonitor sut = RunMonitor::create(forest, line(0.5), {}).value();
  EXPECT_EQ(sut.add(at(0.0, {5.0, 0.5, 1.0})), RunOutcome::kInProgress);  // 4.7 m clear at both samples
  EXPECT_EQ(sut.add(at(5.0, {15.0, 0.5, 1.0})), RunOutcome::kCollision);  // the segment passes 0.2 m away
  EXPECT_NEAR(sut.metrics().min_clearance_m, 0.2, 1e-3);
  EXPECT_TRUE(sut.metrics().collided[0]);
}

TEST(RunMonitor, RadiusIsConfigurable) {
  RunMonitorParams p;
  p.robot_radius_m = 0.25;
  EXPECT_EQ(flyLine(oneTree(), line(0.3 + 0.3), 20.0, p).outcome, RunOutcome::kSuccess);
  p.robot_radius_m = 0.5;
  EXPECT_EQ(flyLine(oneTree(), line(0.3 + 0.45), 20.0, p).outcome, RunOutcome::kCollision);
}

TEST(RunMonitor, TimesOutAfterThreeTimesTheNominalDurationPlusTenSeconds) {
  const Forest forest = oneTree();
  RunMonitorParams p;
  p.v_max_m_s = 2.0;
  RunMonitor sut = RunMonitor::create(forest, line(5.0), p).value();
  EXPECT_DOUBLE_EQ(sut.timeoutS(), 3.0 * 20.0 / 2.0 + 10.0);
  RunOutcome out = RunOutcome::kInProgress;
  int k = 0;
  for (; out == RunOutcome::kInProgress; ++k) out = sut.add(at(0.1 * k, {0.0, 5.0, 1.0}));  // hovering
  EXPECT_EQ(out, RunOutcome::kTimeout);
  EXPECT_NEAR(0.1 * (k - 1), 40.1, 1e-6);
  EXPECT_DOUBLE_EQ(sut.metrics().outcome_time_s, 40.0);
}

TEST(RunMonitor, ReachingTheGoalLateIsATimeout) {
  const Forest forest({}, 20.0);
  RunMonitor sut = RunMonitor::create(forest, line(5.0), {}).value();
  sut.add(at(0.0, {0.0, 5.0, 1.0}));
  EXPECT_EQ(sut.add(at(100.0, {20.0, 5.0, 1.0})), RunOutcome::kTimeout);
}

TEST(RunMonitor, GoalPassedBetweenSamplesCountsAndMetricsAccumulate) {
  const Forest forest({}, 20.0);
  RunMonitor sut = RunMonitor::create(forest, line(5.0), {}).value();
  sut.add(at(0.0, {0.0, 5.0, 1.0}));
  sut.add(at(9.0, {18.0, 5.0, 1.0}));
  EXPECT_EQ(sut.add(at(11.0, {22.0, 5.3, 1.0})), RunOutcome::kSuccess);  // passes 0.15 m from the goal
  EXPECT_NEAR(sut.metrics().outcome_time_s, 10.0, 0.01);
  sut.add(at(12.0, {22.0, 5.3, 0.2}));  // then lands hard: the outcome stands, the metrics move on
  EXPECT_EQ(sut.metrics().outcome, RunOutcome::kSuccess);
  EXPECT_TRUE(sut.metrics().collided[0]);
  EXPECT_NEAR(sut.metrics().min_ground_clearance_m, 0.2, 1e-12);
  EXPECT_NEAR(sut.metrics().path_length_m, 18.0 + std::hypot(4.0, 0.3) + 0.8, 1e-9);
  EXPECT_NEAR(sut.metrics().elapsed_s, 12.0, 1e-12);
  EXPECT_EQ(sut.metrics().samples, 4);
}

TEST(RunMonitor, GroundIsAnObstacleUnlessDisabled) {
  const Forest forest({}, 20.0);
  Mission low = line(5.0);
  low.start_m.z() = low.goal_m.z() = 0.3;
  EXPECT_EQ(flyLine(forest, low, 20.0).outcome, RunOutcome::kCollision);
  RunMonitorParams p;
  p.ground_is_obstacle = false;
  const RunMetrics r = flyLine(forest, low, 20.0, p);
  EXPECT_EQ(r.outcome, RunOutcome::kSuccess);
  EXPECT_NEAR(r.min_ground_clearance_m, 0.3, 1e-12);
}

TEST(RunMonitor, JudgesAFlownMissionThroughAForest) {
  // The vehicle follows a straight reference at 2 m/s along a clear line of a generated forest.
  ForestParams fp;
  fp.density_per_m2 = 0.01;
  fp.seed = 4;
  const Forest forest = Forest::generate(fp).value();
  MissionParams mp;
  mp.min_clearance_m = 1.0;
  // Find a line with 1 m clearance all along (a planner's job later; here, a scan).
  Mission m;
  bool found = false;
  for (double y = 5.0; y < 45.0 && !found; y += 0.25) {
    mp.y_m = y;
    const Result<Mission> made = makeMission(forest, mp);
    if (!made) continue;
    m = made.value();
    found = true;
    for (double x = m.start_m.x(); x <= m.goal_m.x() && found; x += 0.05) {
      found = forest.clearanceM(Point3(x, y, 1.0)) > 1.0;
    }
  }
  ASSERT_TRUE(found);
  const double v = 2.0, T = m.distanceM() / v;
  const ReferenceTrajectory ref = [&](double t) {
    ReferenceState r;
    const double s = std::clamp(t / T, 0.0, 1.0);
    r.position_m = m.start_m + s * (m.goal_m - m.start_m);
    if (t < T) r.velocity_m_s = (m.goal_m - m.start_m) / T;
    return r;
  };
  Multirotor vehicle = Multirotor::create({}, {}, {}, Multirotor::hoverAt(m.start_m, 0.0)).value();
  RunMonitorParams p;
  p.v_max_m_s = v;
  RunMonitor sut = RunMonitor::create(forest, m, p).value();
  sut.add(vehicle.odometry());
  while (!sut.finished()) {
    vehicle.advanceTo(vehicle.timeS() + 0.01, ref);
    sut.add(vehicle.odometry());
  }
  EXPECT_EQ(sut.metrics().outcome, RunOutcome::kSuccess);
  EXPECT_NEAR(sut.metrics().outcome_time_s, (m.distanceM() - 0.5) / v, 0.5);
  EXPECT_GT(sut.metrics().min_tree_clearance_m, 0.9);
  EXPECT_NEAR(sut.metrics().path_length_m, m.distanceM() - 0.5, 0.2);
}

TEST(RunMonitor, RejectsBadParams) {
  const Forest forest({}, 20.0);
  RunMonitorParams p;
  p.v_max_m_s = 0.0;
  EXPECT_FALSE(RunMonitor::create(forest, line(1.0), p).isOk());
  p = {};
  p.report_radii_m = {-1.0};
  EXPECT_FALSE(RunMonitor::create(forest, line(1.0), p).isOk());
}

}  // namespace
}  // namespace scrollgrid::sim
