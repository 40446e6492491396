// The safe stop (PlannerOptions::safe_stop, the planner "safe"): what the vehicle is committed to always
// ends at rest in seen-free space with the margin, on constructed scenes (a tree appearing inside the
// braking distance, a wall across the line, a crown above the line, a dead end, unknown space ahead), and
// the clearance judgement's edge cases (escapes, NaN).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/planning/guided_planner.h"
#include "scrollgrid/planning/planner.h"
#include "support/analytic_fields.h"
#include "support/planning_harness.h"

namespace scrollgrid::planning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

GuidedPlanner makeSafe() {
  GuidedOptions o = GuidedOptions::safe();
  o.time_budget_s = 1.0;  // deterministic: the evaluation caps decide
  return GuidedPlanner::create(o).value();
}

// A field that has seen nothing beyond x = unseen_from_x_m (and is otherwise the analytic one).
class PartlySeenField final : public DistanceField {
 public:
  PartlySeenField(const test::AnalyticField& inner, double unseen_from_x_m)
      : inner_(&inner), unseen_from_x_m_(unseen_from_x_m) {}
  double distanceAt(const Eigen::Vector3d& p, Eigen::Vector3d* g) const override {
    return inner_->distanceAt(p, g);
  }
  // The unseen half-space is never exempt here (free_anyway is ignored: stricter than the planner asks).
  double seenFreeDistanceM(const Eigen::Vector3d& p, double radius_m, const FreeAnyway&) const override {
    const double d = std::min(inner_->distanceAt(p, nullptr), unseen_from_x_m_ - p.x());
    return std::clamp(d, 0.0, radius_m);
  }
  double truncationM() const override { return inner_->truncationM(); }
  double stampS() const override { return stamp_s_; }
  void setStampS(double s) { stamp_s_ = s; }

 private:
  const test::AnalyticField* inner_;
  double unseen_from_x_m_;
  double stamp_s_ = 0.0;
};

// Exposes the clearance judgement and the stop check, with the faithful planner's options by default.
class JudgeProbe final : public RecedingHorizonPlanner {
 public:
  explicit JudgeProbe(const PlannerOptions& options = PlannerOptions::ewok())
      : RecedingHorizonPlanner(options) {}
  using RecedingHorizonPlanner::checkStop;
  using RecedingHorizonPlanner::judgedClearanceM;
  std::string_view name() const override { return "probe"; }
  std::unique_ptr<Planner> clone() const override { return std::make_unique<JudgeProbe>(*this); }

 private:
  SolveOutput solve(const SolveInput&) override { return {}; }
};

// The escape from inside the margin is judged from where the vehicle is: a stop starting ahead of it
// (a candidate's spline starts at its next point) next to an obstacle is not excused by that start.
TEST(SafeStop, TheEscapeRuleStartsWhereTheVehicleIs) {
  const JudgeProbe probe(GuidedOptions::safe().planner);
  test::AnalyticField posts(1.0);
  posts.addBox(test::Box{Vector3(0.8, 0.30, -1.0), Vector3(5.0, 1.0, 4.0)});  // 0.30 m beside the line
  const int order = probe.options().order;
  // At rest at (2, 0, 1), 0.30 m from the box, from t = 1 s on.
  const UniformBspline at_rest(order, 0.5, 1.0, std::vector<Vector3>(order + 2, Vector3(2.0, 0.0, 1.0)));
  const VehicleState clear_of_it{0.0, Vector3(0.0, 0.0, 1.0), Vector3::Zero()};  // 0.85 m from the box
  EXPECT_FALSE(probe.checkStop(at_rest, clear_of_it, posts).clear);
  // A vehicle that is inside the margin itself may stay there.
  const VehicleState inside{1.0, Vector3(2.0, 0.0, 1.0), Vector3::Zero()};
  EXPECT_TRUE(probe.checkStop(at_rest, inside, posts).clear);
}

std::vector<double> ramp(double from, double to, int n) {
  std::vector<double> d(n);
  for (int i = 0; i < n; ++i) d[i] = from + (to - from) * i / (n - 1);
  return d;
}

TEST(Judge, AnEscapeLeavesTheMarginSoonAndStaysOut) {
  const JudgeProbe probe;
  const double m = probe.options().min_clearance_m;
  std::vector<double> escape = ramp(0.25, 0.6, 41);  // out after ~12 samples
  escape.resize(161, 0.6);
  EXPECT_DOUBLE_EQ(probe.judgedClearanceM(escape), m);
}

TEST(Judge, APlanStartingInsideAnObstacleIsNoEscape) {
  const JudgeProbe probe;
  std::vector<double> d = ramp(0.0, 0.6, 41);
  d.resize(161, 0.6);
  EXPECT_DOUBLE_EQ(probe.judgedClearanceM(d), 0.0);
}

TEST(Judge, APlanHuggingAnObstacleIsNoEscape) {
  const JudgeProbe probe;
  std::vector<double> d(161, 0.3);  // along a tree the whole window, clear only at the end
  d.back() = 0.4;
  EXPECT_DOUBLE_EQ(probe.judgedClearanceM(d), 0.3);
}

TEST(Judge, ANaNDistanceFails) {
  const JudgeProbe probe;
  std::vector<double> d(161, 0.8);
  d[50] = kNaN;
  EXPECT_FALSE(probe.judgedClearanceM(d) >= probe.options().min_clearance_m);
}

// Flies with perfect tracking of what is committed (report.flown), a tick every dt; checks after every
// tick that the committed stop is clear.
struct SafeRun {
  bool reached = false, collided = false;
  double min_true_clearance_m = std::numeric_limits<double>::infinity();
  double max_x_m = -std::numeric_limits<double>::infinity();  // of every committed spline
  int unclear_stops = 0;                                      // ticks whose committed stop was not clear
  int ticks = 0;
};

template <typename Field>
SafeRun flySafe(const test::AnalyticField& truth, Field& field, const Vector3& goal, double speed,
                double duration_s) {
  GuidedPlanner sut = makeSafe();
  const LineReference ref = LineReference::create(Vector3(0, 0, 1), goal, speed, 0.0).value();
  SafeRun run;
  UniformBspline flown;
  VehicleState s{0.0, Vector3(0, 0, 1), Vector3::Zero()};
  for (double t = 0.0; t <= duration_s; t += 0.5) {
    if (flown.numSegments() > 0) {
      // Perfect tracking in between: check the true clearance along the way.
      for (double u = t - 0.5; u <= t; u += 0.02) {
        const Vector3 p = flown.evaluate(u);
        run.min_true_clearance_m = std::min(run.min_true_clearance_m, truth.distanceAt(p, nullptr));
      }
      s = VehicleState{t, flown.evaluate(t), flown.evaluate(t, 1)};
    }
    field.setStampS(t);
    Result<TickReport> r = sut.tick(s, field, ref);
    if (!r) ADD_FAILURE() << r.status().message();
    if (!r) return run;
    ++run.ticks;
    flown = r.value().flown;
    run.unclear_stops += r.value().stop_clear ? 0 : 1;
    EXPECT_NEAR(flown.evaluate(flown.endTimeS(), 1).norm(), 0.0, 1e-9) << "the committed spline ends at rest";
    for (double u = flown.startTimeS(); u <= flown.endTimeS(); u += 0.05)
      run.max_x_m = std::max(run.max_x_m, flown.evaluate(u).x());
    if ((s.position_m - goal).norm() < 0.5) {
      run.reached = true;
      break;
    }
  }
  run.collided = run.min_true_clearance_m < 0.35;
  return run;
}

test::AnalyticField withGround(test::AnalyticField f) {
  f.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  return f;
}

TEST(SafeStop, UnknownSpaceAheadIsNeverEntered) {
  const test::AnalyticField open = withGround(test::AnalyticField(1.0));
  PartlySeenField field(open, 6.0);
  const SafeRun run = flySafe(open, field, Vector3(20, 0, 1), 1.5, 20.0);
  EXPECT_FALSE(run.reached);
  EXPECT_LT(run.max_x_m, 6.0) << "a committed stop reached into unknown space";
  EXPECT_GT(run.max_x_m, 4.0) << "the vehicle should fly up to the unknown";
  EXPECT_EQ(run.unclear_stops, 0);
}

TEST(SafeStop, ATreeAppearingInsideTheBrakingDistanceIsStoppedFor) {
  // Nothing is seen beyond 7 m until t = 3 s; then a wall appears at x = 7.5 m, closer than the stop of
  // a plan that went on at speed, but beyond the stop committed before.
  const test::AnalyticField open = withGround(test::AnalyticField(1.0));
  test::AnalyticField wall = withGround(test::makeWall(7.5, 20.0, -30.0, 30.0, 20.0));
  PartlySeenField before(open, 7.0), after(wall, 7.0);
  GuidedPlanner sut = makeSafe();
  const LineReference ref = LineReference::create(Vector3(0, 0, 1), Vector3(30, 0, 1), 2.0, 0.0).value();
  UniformBspline flown;
  VehicleState s{0.0, Vector3(0, 0, 1), Vector3::Zero()};
  double min_true = 1e9, max_x = -1e9;
  int unclear = 0;
  for (double t = 0.0; t <= 15.0; t += 0.5) {
    if (flown.numSegments() > 0) {
      for (double u = t - 0.5; u <= t; u += 0.02)
        min_true = std::min(min_true, wall.distanceAt(flown.evaluate(u), nullptr));
      s = VehicleState{t, flown.evaluate(t), flown.evaluate(t, 1)};
    }
    PartlySeenField& field = t < 3.0 ? before : after;
    field.setStampS(t);
    Result<TickReport> r = sut.tick(s, field, ref);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    flown = r.value().flown;
    unclear += r.value().stop_clear ? 0 : 1;
    for (double u = flown.startTimeS(); u <= flown.endTimeS(); u += 0.05)
      max_x = std::max(max_x, flown.evaluate(u).x());
  }
  EXPECT_GE(min_true, sut.options().stop_margin_m) << "the stop keeps the margin from the wall";
  EXPECT_LT(max_x, 7.0);
  EXPECT_EQ(unclear, 0);
  EXPECT_LT(s.position_m.x(), 7.0) << "in front of the wall";
}

// A late tick commits the points of the stop the controller was flying, not the plan's.
TEST(SafeStop, ALateTickCommitsTheStopsPoints) {
  GuidedPlanner sut = makeSafe();
  test::AnalyticField field = withGround(test::AnalyticField(1.0));
  const LineReference ref = LineReference::create(Vector3(0, 0, 1), Vector3(30, 0, 1), 1.5, 0.0).value();
  Result<TickReport> first = sut.tick(VehicleState{0.0, Vector3(0, 0, 1), Vector3::Zero()}, field, ref);
  ASSERT_TRUE(first.isOk());
  const UniformBspline flown = first.value().flown;
  field.setStampS(2.0);
  Result<TickReport> late =
      sut.tick(VehicleState{2.0, flown.evaluate(2.0), flown.evaluate(2.0, 1)}, field, ref);
  ASSERT_TRUE(late.isOk());
  ASSERT_EQ(late.value().committed_m.size(), 4u);
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((late.value().committed_m[i] - flown.controlPoint(6 + i)).norm(), 1e-15);
}

// A tick whose plan is refused commits nothing; a later tick before the vehicle reaches that point's
// segment, on a map that has seen more, commits its plan instead of the stop.
TEST(SafeStop, ARefusedCommitIsRetriedByTheNextTick) {
  GuidedPlanner sut = makeSafe();
  const test::AnalyticField open = withGround(test::AnalyticField(1.0));
  PartlySeenField seen(open, 100.0), blind(open, 0.3);
  const LineReference ref = LineReference::create(Vector3(0, 0, 1), Vector3(30, 0, 1), 1.5, 0.0).value();
  Result<TickReport> first = sut.tick(VehicleState{0.0, Vector3(0, 0, 1), Vector3::Zero()}, seen, ref);
  ASSERT_TRUE(first.isOk());
  ASSERT_EQ(first.value().fallback, FallbackReason::kNone);
  const UniformBspline flown = first.value().flown;
  const auto stateAt = [&](double t) { return VehicleState{t, flown.evaluate(t), flown.evaluate(t, 1)}; };

  blind.setStampS(0.3);
  Result<TickReport> refused = sut.tick(stateAt(0.3), blind, ref);
  ASSERT_TRUE(refused.isOk());
  EXPECT_EQ(refused.value().fallback, FallbackReason::kUnsafeStop);
  EXPECT_TRUE(refused.value().committed_m.empty());
  ASSERT_EQ(refused.value().flown.numControlPoints(), flown.numControlPoints());
  EXPECT_DOUBLE_EQ(refused.value().flown.startTimeS(), flown.startTimeS());
  for (int i = 0; i < flown.numControlPoints(); ++i)
    EXPECT_EQ(refused.value().flown.controlPoint(i), flown.controlPoint(i)) << "what is flown is unchanged";

  seen.setStampS(0.4);
  Result<TickReport> retried = sut.tick(stateAt(0.4), seen, ref);
  ASSERT_TRUE(retried.isOk());
  EXPECT_EQ(retried.value().fallback, FallbackReason::kNone);
  ASSERT_EQ(retried.value().committed_m.size(), 1u);
  EXPECT_GT((retried.value().committed_m[0] - flown.controlPoint(6)).norm(), 1e-3)
      << "the plan's point is committed, not the stop's";
}

TEST(SafeStop, AWallAcrossTheLineIsFlownAround) {
  // 8 m wide, 4 m high: around one side.
  const test::AnalyticField wall = withGround(test::makeWall(8.0, 1.0, -4.0, 4.0, 4.0));
  test::AnalyticField field = wall;
  const SafeRun run = flySafe(wall, field, Vector3(18, 0, 1), 1.5, 60.0);
  EXPECT_TRUE(run.reached);
  EXPECT_FALSE(run.collided) << run.min_true_clearance_m;
  EXPECT_EQ(run.unclear_stops, 0);
}

TEST(SafeStop, ACrownAboveTheLineIsFlownAround) {
  // A wide crown from 1.3 m up across the line (the line is at 1 m): too low to pass under with the margin.
  test::AnalyticField crown = withGround(test::AnalyticField(1.0));
  crown.addBox(test::Box{Vector3(8.0, -2.0, 1.3), Vector3(10.0, 2.0, 4.0)});
  test::AnalyticField field = crown;
  const SafeRun run = flySafe(crown, field, Vector3(18, 0, 1), 1.5, 60.0);
  EXPECT_TRUE(run.reached);
  EXPECT_FALSE(run.collided) << run.min_true_clearance_m;
  EXPECT_EQ(run.unclear_stops, 0);
}

// A route round the outside of the U is found.
TEST(SafeStop, ADeadEndIsLeftAndFlownAround) {
  // A U open towards the start: its back wall at x = 9 m, sides at y = +-1.5 m from x = 4 m.
  test::AnalyticField u = withGround(test::makeWall(9.0, 1.0, -2.5, 2.5, 4.0));
  u.addBox(test::Box{Vector3(4.0, 1.5, -1.0), Vector3(10.0, 2.5, 4.0)});
  u.addBox(test::Box{Vector3(4.0, -2.5, -1.0), Vector3(10.0, -1.5, 4.0)});
  test::AnalyticField field = u;
  const SafeRun run = flySafe(u, field, Vector3(18, 0, 1), 1.5, 40.0);
  EXPECT_TRUE(run.reached);
  EXPECT_FALSE(run.collided) << run.min_true_clearance_m;
  EXPECT_EQ(run.unclear_stops, 0);
}

TEST(SafeStop, NeverCollidesInForests) {
  int success = 0, unclear = 0;
  const int kSeeds = 30;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    test::ForestPatchParams p;
    p.x0_m = 2.0;
    p.x1_m = 28.0;
    p.y0_m = -8.0;
    p.y1_m = 8.0;
    p.density_per_m2 = 0.1;
    p.keep_clear_m = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(30.0, 0.0)};
    p.seed = static_cast<std::uint64_t>(seed);
    const test::AnalyticField forest = test::makeForestPatch(p);
    test::AnalyticField field = forest;
    const SafeRun run = flySafe(forest, field, Vector3(30, 0, 1), 1.5, 60.0);
    EXPECT_FALSE(run.collided) << "seed " << seed << " clearance " << run.min_true_clearance_m;
    success += run.reached && !run.collided;
    unclear += run.unclear_stops;
  }
  std::printf("[ safe ] forests 0.1/m^2: %d/%d reached\n", success, kSeeds);
  EXPECT_EQ(unclear, 0);
  EXPECT_GE(success, kSeeds - 3);
}

}  // namespace
}  // namespace scrollgrid::planning
