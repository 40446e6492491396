// Closed-loop flights in synthetic distance fields (open space, along a wall, through forest patches over
// many seeds): the flown trajectory keeps the clearance, reaches the goal, and never collides (the
// fallback brakes instead).

#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/planning/ewok_planner.h"
#include "scrollgrid/planning/guided_planner.h"
#include "support/analytic_fields.h"
#include "support/planning_harness.h"

namespace scrollgrid::planning {
namespace {

using test::deterministicGuided;
using test::makePlanner;

test::AnalyticField groundOnly() {
  test::AnalyticField f(1.0);
  f.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  return f;
}

// A 30 m x 16 m patch of forest between start (0, 0, 1) and goal (30, 0, 1), both kept clear.
test::AnalyticField forestScene(std::uint64_t seed, double density) {
  test::ForestPatchParams p;
  p.x0_m = 2.0;
  p.x1_m = 28.0;
  p.y0_m = -8.0;
  p.y1_m = 8.0;
  p.density_per_m2 = density;
  p.keep_clear_m = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(30.0, 0.0)};
  p.seed = seed;
  return test::makeForestPatch(p);
}

class FlightTest : public testing::TestWithParam<bool> {};

TEST_P(FlightTest, OpenSpaceReachesTheGoalSmoothlyWithoutFallback) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const test::FlightResult r = test::fly(*sut, groundOnly(), test::FlightParams{});
  EXPECT_TRUE(r.success());
  EXPECT_EQ(r.total_fallbacks(), 0);
  EXPECT_EQ(r.resets, 1);  // the first tick only
  // On the straight line; a sanity bound on the analytic jerk integral (start, cruise at 1.5 m/s, stop).
  for (double t = 0.0; t < r.flight_time_s; t += 0.1) EXPECT_LT(std::abs(r.executed.evaluate(t).y()), 1e-6);
  EXPECT_GT(r.metrics.squared_jerk_integral_m2_s5, 0.0);
  EXPECT_LT(r.metrics.squared_jerk_integral_m2_s5, 50.0);
  EXPECT_NEAR(r.metrics.path_length_m, 29.5, 0.6);
}

TEST_P(FlightTest, AlongAWallKeepsTheClearance) {
  // A wall parallel to the path whose face is 0.3 m from the reference line: the planner must keep away.
  test::AnalyticField wall(1.0);
  wall.addBox(test::Box{Vector3(5.0, 0.3, -1.0), Vector3(25.0, 2.0, 5.0)});
  wall.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const test::FlightResult r = test::fly(*sut, wall, test::FlightParams{});
  EXPECT_TRUE(r.success());
  EXPECT_GE(r.min_true_clearance_m, 0.4) << "the soft threshold is 0.5 m";
}

TEST_P(FlightTest, NeverCollidesInForests) {
  // Over many seeded forests the flights either succeed or stop in front of trees: no collision.
  const bool guided = GetParam();
  int success = 0, stuck = 0, collided = 0, fallbacks = 0;
  const int kSeeds = 30;
  double min_clear = 1e9;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    std::unique_ptr<Planner> sut = makePlanner(guided);
    const test::FlightResult r = test::fly(*sut, forestScene(seed, 0.1), test::FlightParams{});
    success += r.success();
    stuck += r.stuck;
    collided += r.collided;
    fallbacks += r.total_fallbacks();
    min_clear = std::min(min_clear, r.min_true_clearance_m);
    EXPECT_FALSE(r.collided) << "seed " << seed << " clearance " << r.min_true_clearance_m;
  }
  std::printf(
      "[ %s ] forests 0.1/m^2: %d/%d success, %d stuck, %d collided, %d fallback ticks, min clearance %.3f "
      "m\n",
      guided ? "guided" : "ewok", success, kSeeds, stuck, collided, fallbacks, min_clear);
  EXPECT_EQ(collided, 0);
  // Neither hovering nor resetting passes: the flights are expected to arrive (ewok 27, guided 30 of 30).
  EXPECT_GE(success, guided ? kSeeds - 2 : kSeeds - 5);
}

TEST_P(FlightTest, NeverCollidesWithTheUniform64MapExtent) {
  // The planner sees the forest only within +-4.8 m of the vehicle (a 64^3 grid of 0.15 m cells), so
  // trees appear late; at 1.5 m/s the stopping distance stays inside that range.
  const bool guided = GetParam();
  int success = 0;
  const int kSeeds = 20;
  for (int seed = 201; seed < 201 + kSeeds; ++seed) {
    std::unique_ptr<Planner> sut = makePlanner(guided);
    test::FlightParams params;
    params.map_half_extent_m = Eigen::Vector3d::Constant(4.8);
    const test::FlightResult r = test::fly(*sut, forestScene(seed, 0.1), params);
    success += r.success();
    EXPECT_FALSE(r.collided) << "seed " << seed << " clearance " << r.min_true_clearance_m;
  }
  std::printf("[ %s ] forests 0.1/m^2, map +-4.8 m: %d/%d success\n", guided ? "guided" : "ewok", success,
              kSeeds);
  EXPECT_GE(success, guided ? kSeeds - 1 : kSeeds / 2);
}

INSTANTIATE_TEST_SUITE_P(BothPlanners, FlightTest, testing::Values(false, true),
                         [](const testing::TestParamInfo<bool>& info) {
                           return info.param ? "guided" : "ewok";
                         });

// A study, not a check (run with --gtest_also_run_disabled_tests): success, collisions and smoothness of
// both planners over reference speed and the planner's map extent (+-4.8 m: uniform 64^3 of 0.15 m;
// +-19.2 m: the multiresolution grids), 20 forests of 0.1 trees/m^2 each. v_max = max(2, 1.34 speed).
TEST(FlightStudy, DISABLED_SpeedAndMapExtent) {
  std::printf(
      "planner speed_m_s map_half_m success collided stuck fallback_ticks mean_J_m2_s5 mean_tick_ms\n");
  for (const double speed : {1.0, 1.5, 2.0, 3.0}) {
    for (const double half : {4.8, 19.2}) {
      for (const bool guided : {false, true}) {
        int success = 0, collided = 0, stuck = 0, fallbacks = 0, ticks = 0;
        double sum_j = 0.0, sum_t = 0.0;
        for (int seed = 301; seed < 321; ++seed) {
          PlannerOptions opt = guided ? GuidedOptions::defaultPlanner() : PlannerOptions::ewok();
          opt.cost.max_velocity_m_s = std::max(2.0, 1.34 * speed);
          std::unique_ptr<Planner> sut;
          if (guided) {
            GuidedOptions g = deterministicGuided();
            g.planner = opt;
            sut = std::make_unique<GuidedPlanner>(GuidedPlanner::create(g).value());
          } else {
            sut = std::make_unique<EwokPlanner>(EwokPlanner::create(opt).value());
          }
          test::FlightParams params;
          params.speed_m_s = speed;
          params.map_half_extent_m = Eigen::Vector3d::Constant(half);
          const test::FlightResult r = test::fly(*sut, forestScene(seed, 0.1), params);
          success += r.success();
          collided += r.collided;
          stuck += r.stuck;
          fallbacks += r.total_fallbacks();
          if (r.success()) sum_j += r.metrics.squared_jerk_integral_m2_s5;
          for (const double t : r.tick_times_s) sum_t += t;
          ticks += r.ticks;
        }
        std::printf("%s %.1f %.1f %d/20 %d %d %d %.1f %.2f\n", guided ? "guided" : "ewok", speed, half,
                    success, collided, stuck, fallbacks, success > 0 ? sum_j / success : 0.0,
                    1e3 * sum_t / std::max(1, ticks));
      }
    }
  }
}

TEST(FlightComparison, GuidedPlannerSucceedsMoreOftenInDenseForests) {
  int ewok = 0, guided = 0;
  const int kSeeds = 30;
  for (int seed = 101; seed < 101 + kSeeds; ++seed) {
    const test::AnalyticField scene = forestScene(seed, 0.2);
    std::unique_ptr<Planner> a = makePlanner(false), b = makePlanner(true);
    const test::FlightResult ra = test::fly(*a, scene, test::FlightParams{});
    const test::FlightResult rb = test::fly(*b, scene, test::FlightParams{});
    EXPECT_FALSE(ra.collided) << "ewok, seed " << seed;
    EXPECT_FALSE(rb.collided) << "guided, seed " << seed;
    ewok += ra.success();
    guided += rb.success();
  }
  std::printf("[ dense 0.2/m^2 ] ewok %d/%d, guided %d/%d\n", ewok, kSeeds, guided, kSeeds);
  EXPECT_GT(guided, ewok);
  EXPECT_GE(guided, kSeeds * 8 / 10);
}

}  // namespace
}  // namespace scrollgrid::planning
