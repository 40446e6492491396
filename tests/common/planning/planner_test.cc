// The receding-horizon interface: windows, commits, warm start, late and early ticks, bad input, and the
// fallback (stale field, failed optimisation, collision, invalid state), for both planners.

#include "scrollgrid/planning/planner.h"

#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "scrollgrid/planning/ewok_planner.h"
#include "scrollgrid/planning/guided_planner.h"
#include "scrollgrid/planning/window_fit.h"
#include "support/analytic_fields.h"
#include "support/planning_harness.h"
#include "support/random.h"

namespace scrollgrid::planning {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using test::deterministicGuided;
using test::makePlanner;

LineReference lineAlongX(double length_m = 30.0, double speed = 1.5) {
  return LineReference::create(Vector3(0, 0, 1), Vector3(length_m, 0, 1), speed, 0.0).value();
}

test::AnalyticField emptyWorld() {
  test::AnalyticField f(1.0);
  f.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  return f;
}

// A field whose every query is NaN: the optimiser's cost becomes NaN.
class NanField final : public DistanceField {
 public:
  double distanceAt(const Eigen::Vector3d&, Eigen::Vector3d* g) const override {
    if (g != nullptr) g->setConstant(kNaN);
    return kNaN;
  }
  double truncationM() const override { return 1.0; }
  double stampS() const override { return 0.0; }
};

class PlannerTest : public testing::TestWithParam<bool> {};

TEST_P(PlannerTest, FirstTickStartsAtRestAndCommitsOnePoint) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  const VehicleState s{0.0, Vector3(0, 0, 1), Vector3::Zero()};
  Result<TickReport> r = sut->tick(s, field, ref);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  const TickReport& rep = r.value();
  EXPECT_TRUE(rep.reset);
  EXPECT_EQ(rep.fallback, FallbackReason::kNone);
  ASSERT_EQ(rep.committed_m.size(), 7u);  // the 6 fixed points of the new window, then the commit
  for (int i = 0; i < 6; ++i) EXPECT_LT((rep.committed_m[i] - s.position_m).norm(), 1e-12);
  EXPECT_EQ(rep.window.numControlPoints(), 13);
  EXPECT_DOUBLE_EQ(rep.window.startTimeS(), 0.5);  // shifted by the commit
  // The committed point is now the window's last fixed point, and the plan heads to the goal.
  EXPECT_LT((rep.window.controlPoint(5) - rep.committed_m.back()).norm(), 1e-15);
  EXPECT_GT(rep.window.controlPoints().back().x(), 1.0);
  EXPECT_GT(rep.evaluations, 0);
}

TEST_P(PlannerTest, ExecutedPointsStayFixedAndALastPointCopyIsAppended) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  std::vector<Vector3> executed;
  for (int n = 0; n < 12; ++n) {
    const double t = 0.5 * n;
    VehicleState s{t, Vector3(0, 0, 1), Vector3::Zero()};
    if (n > 0) {
      const UniformBspline flown(6, 0.5, 0.0, executed);
      s.position_m = flown.evaluate(t);
      s.velocity_m_s = flown.evaluate(t, 1);
    }
    field.setStampS(t);
    const UniformBspline before = sut->initialised() ? sut->window() : UniformBspline();
    Result<TickReport> r = sut->tick(s, field, ref);
    ASSERT_TRUE(r.isOk());
    const TickReport& rep = r.value();
    executed.insert(executed.end(), rep.committed_m.begin(), rep.committed_m.end());
    // The window's fixed points are the last 6 executed points.
    for (int i = 0; i < 6; ++i) {
      EXPECT_LT((rep.window.controlPoint(i) - executed[executed.size() - 6 + i]).norm(), 1e-15)
          << "tick " << n;
    }
    if (n > 0) {
      ASSERT_EQ(rep.committed_m.size(), 1u);
      // Before optimising, the warm start was the old plan shifted with its last point repeated: the old
      // fixed points 1..5 are still the first five.
      for (int i = 0; i < 5; ++i)
        EXPECT_LT((rep.window.controlPoint(i) - before.controlPoint(i + 1)).norm(), 1e-15);
      EXPECT_NEAR(rep.window.startTimeS(), before.startTimeS() + 0.5, 1e-12);
    }
    // Segment 0 of the window (being flown until the next tick) uses fixed points only.
    EXPECT_LE(rep.window.startTimeS(), t + 0.5 + 1e-9);
  }
}

TEST_P(PlannerTest, LateTickCommitsThePlannedPointsAndEarlyTickCommitsNone) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  ASSERT_TRUE(sut->tick(VehicleState{0.0, Vector3(0, 0, 1), Vector3::Zero()}, field, ref).isOk());
  const UniformBspline planned = sut->window();  // starts at 0.5
  // Three ticks missed: at t = 2.0 the vehicle is in the segment starting at 2.0.
  field.setStampS(2.0);
  Result<TickReport> late =
      sut->tick(VehicleState{2.0, planned.evaluate(2.0), planned.evaluate(2.0, 1)}, field, ref);
  ASSERT_TRUE(late.isOk());
  ASSERT_EQ(late.value().committed_m.size(), 4u);  // 3 planned points as they were, then the new one
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((late.value().committed_m[i] - planned.controlPoint(6 + i)).norm(), 1e-15);
  EXPECT_NEAR(sut->window().startTimeS(), 2.5, 1e-12);
  // A tick more than dt/2 early replans without committing.
  Result<TickReport> early =
      sut->tick(VehicleState{2.0, planned.evaluate(2.0), planned.evaluate(2.0, 1)}, field, ref);
  ASSERT_TRUE(early.isOk());
  EXPECT_TRUE(early.value().committed_m.empty());
  EXPECT_NEAR(sut->window().startTimeS(), 2.5, 1e-12);
}

TEST_P(PlannerTest, RejectsBadTimeAndUnusableFirstState) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  EXPECT_FALSE(sut->tick(VehicleState{kNaN, Vector3(0, 0, 1), Vector3::Zero()}, field, ref).isOk());
  EXPECT_FALSE(sut->tick(VehicleState{0.0, Vector3(kNaN, 0, 1), Vector3::Zero()}, field, ref).isOk());
  EXPECT_FALSE(sut->initialised());
  ASSERT_TRUE(sut->tick(VehicleState{1.0, Vector3(0, 0, 1), Vector3::Zero()}, field, ref).isOk());
  const UniformBspline window = sut->window();
  EXPECT_FALSE(
      sut->tick(VehicleState{0.5, Vector3(0, 0, 1), Vector3::Zero()}, field, ref).isOk());  // backwards
  EXPECT_EQ(sut->window().controlPoints(), window.controlPoints());                         // unchanged
}

TEST_P(PlannerTest, ResetsWhenTheVehicleIsFarFromThePlan) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  ASSERT_TRUE(sut->tick(VehicleState{0.0, Vector3(0, 0, 1), Vector3::Zero()}, field, ref).isOk());
  field.setStampS(0.5);
  const Vector3 elsewhere(0.0, 3.0, 1.0);
  Result<TickReport> r = sut->tick(VehicleState{0.5, elsewhere, Vector3::Zero()}, field, ref);
  ASSERT_TRUE(r.isOk());
  EXPECT_TRUE(r.value().reset);
  ASSERT_EQ(r.value().committed_m.size(), 7u);
  EXPECT_LT((r.value().committed_m.front() - elsewhere).norm(), 1e-12);
}

// --- fallback ---

// Ticks every 0.5 s from rest at (0, 0, 1), the vehicle flying exactly what was committed; field's
// stamp follows the clock. Calls report(n, tick) after each tick; returns what was committed.
std::vector<Vector3> flyTicks(
    Planner& sut, test::AnalyticField& field, const LineReference& ref, int ticks,
    const std::function<void(int, const VehicleState&, const TickReport&)>& report) {
  std::vector<Vector3> executed;
  VehicleState s{0.0, Vector3(0, 0, 1), Vector3::Zero()};
  for (int n = 0; n < ticks; ++n) {
    s.time_s = 0.5 * n;
    if (n > 0) {
      const UniformBspline flown(6, 0.5, 0.0, executed);
      s.position_m = flown.evaluate(s.time_s);
      s.velocity_m_s = flown.evaluate(s.time_s, 1);
    }
    field.setStampS(s.time_s);
    const TickReport rep = sut.tick(s, field, ref).value();
    report(n, s, rep);
    executed.insert(executed.end(), rep.committed_m.begin(), rep.committed_m.end());
  }
  return executed;
}

// Flies some ticks in the open, then runs one more tick with the given field and state (and before it,
// before_last on the planner).
TickReport tickAfterCruise(Planner& sut, const DistanceField& last_field, bool nan_state = false,
                           const std::function<void(Planner&)>& before_last = {}) {
  test::AnalyticField field = emptyWorld();
  const LineReference ref = lineAlongX();
  const std::vector<Vector3> executed =
      flyTicks(sut, field, ref, 8, [](int n, const VehicleState&, const TickReport& rep) {
        EXPECT_EQ(rep.fallback, FallbackReason::kNone) << "tick " << n;
      });
  VehicleState s;
  const UniformBspline flown(6, 0.5, 0.0, executed);
  s.time_s = 4.0;
  s.position_m = flown.evaluate(4.0);
  s.velocity_m_s = flown.evaluate(4.0, 1);
  if (nan_state) s.velocity_m_s.x() = kNaN;
  if (before_last) before_last(sut);
  Result<TickReport> r = sut.tick(s, last_field, ref);
  EXPECT_TRUE(r.isOk());
  return r.value();
}

void expectBrakesToRest(const TickReport& rep) {
  // At rest at the window's end: the last five control points coincide.
  const auto& pts = rep.window.controlPoints();
  for (std::size_t i = pts.size() - 5; i < pts.size(); ++i) EXPECT_LT((pts[i] - pts.back()).norm(), 1e-12);
  EXPECT_LT(rep.window.evaluate(rep.window.endTimeS(), 1).norm(), 1e-9);
  EXPECT_TRUE(rep.braking());
}

TEST_P(PlannerTest, StaleFieldBrakes) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField old_field = emptyWorld();
  old_field.setStampS(2.0);  // 2 s old at t = 4 s
  const TickReport rep = tickAfterCruise(*sut, old_field);
  EXPECT_EQ(rep.fallback, FallbackReason::kStaleField);
  expectBrakesToRest(rep);
  EXPECT_EQ(rep.candidates, 0);
}

TEST_P(PlannerTest, FieldFromTheFutureOrWithoutStampIsStale) {
  test::AnalyticField future = emptyWorld();
  future.setStampS(10.0);
  std::unique_ptr<Planner> a = makePlanner(GetParam());
  EXPECT_EQ(tickAfterCruise(*a, future).fallback, FallbackReason::kStaleField);
  test::AnalyticField inner = emptyWorld();
  class Unstamped final : public DistanceField {
   public:
    explicit Unstamped(const DistanceField& f) : f_(f) {}
    double distanceAt(const Eigen::Vector3d& p, Eigen::Vector3d* g) const override {
      return f_.distanceAt(p, g);
    }
    double truncationM() const override { return f_.truncationM(); }
    const DistanceField& f_;
  } unstamped(inner);
  std::unique_ptr<Planner> b = makePlanner(GetParam());
  EXPECT_EQ(tickAfterCruise(*b, unstamped).fallback, FallbackReason::kStaleField);
}

TEST_P(PlannerTest, FailedOptimisationBrakes) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const NanField nan_field;
  class AtFour final : public DistanceField {  // NaN distances, fresh stamp at t = 4
   public:
    double distanceAt(const Eigen::Vector3d& p, Eigen::Vector3d* g) const override {
      return f.distanceAt(p, g);
    }
    double truncationM() const override { return 1.0; }
    double stampS() const override { return 4.0; }
    NanField f;
  } field;
  const TickReport rep = tickAfterCruise(*sut, field);
  EXPECT_EQ(rep.fallback, FallbackReason::kOptimizerFailed);
  expectBrakesToRest(rep);
}

TEST_P(PlannerTest, InvalidStateBrakes) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  field.setStampS(4.0);
  const TickReport rep = tickAfterCruise(*sut, field, /*nan_state=*/true);
  EXPECT_EQ(rep.fallback, FallbackReason::kInvalidState);
  expectBrakesToRest(rep);
}

// A reference running at ten times v_max: the limits are soft cost terms, so the optimised plans
// overshoot them. With the check (limit_tolerance 1.5) such plans are refused and the vehicle brakes;
// every plan kept stays within 1.5 v_max.
TEST_P(PlannerTest, PlanFarBeyondTheDynamicLimitsIsRefused) {
  const LineReference fast = LineReference::create(Vector3(0, 0, 1), Vector3(1000, 0, 1), 20.0, 0.0).value();
  struct Flown {
    double peak_kept_m_s = 0.0;
    int refused = 0;
  };
  auto fly = [&](double tolerance) {
    std::unique_ptr<Planner> sut = makePlanner(GetParam());
    EXPECT_TRUE(dynamic_cast<RecedingHorizonPlanner&>(*sut).setLimitTolerance(tolerance).isOk());
    test::AnalyticField field = emptyWorld();
    Flown f;
    flyTicks(*sut, field, fast, 16, [&](int, const VehicleState&, const TickReport& rep) {
      if (rep.fallback == FallbackReason::kDynamicLimits) {
        ++f.refused;
        EXPECT_GT(rep.planned_peak_speed_m_s, 1.5 * 2.0);
      } else {
        EXPECT_EQ(rep.fallback, FallbackReason::kNone);
        f.peak_kept_m_s = std::max(f.peak_kept_m_s, rep.planned_peak_speed_m_s);
      }
    });
    return f;
  };
  const Flown unchecked = fly(0.0);
  EXPECT_EQ(unchecked.refused, 0);
  EXPECT_GT(unchecked.peak_kept_m_s, 1.5 * 2.0);  // the scenario does overshoot
  const Flown checked = fly(1.5);
  EXPECT_GT(checked.refused, 0);
  EXPECT_LE(checked.peak_kept_m_s, 1.5 * 2.0);
  std::unique_ptr<Planner> p = makePlanner(GetParam());
  EXPECT_FALSE(dynamic_cast<RecedingHorizonPlanner&>(*p).setLimitTolerance(0.5).isOk());
}

// A vehicle at rest 4.5 m behind the clock's target (the reference left 6 s ago at 0.75 m/s; v_max 1
// m/s), as after a detour or a stop: plans that catch up overshoot 1.25 v_max. Refusing them and braking
// lets the target run further ahead, so every later plan overshoots more and the vehicle never moves
// (seen in forest flights at 1 m/s). Retried towards the progress target, it flies to the goal, and
// every plan kept stays within the tolerance.
TEST_P(PlannerTest, VehicleFarBehindTheClocksTargetStillFlies) {
  std::unique_ptr<Planner> sut;
  if (GetParam()) {
    GuidedOptions o = deterministicGuided();
    o.planner.cost.max_velocity_m_s = 1.0;
    sut = std::make_unique<GuidedPlanner>(GuidedPlanner::create(o).value());
  } else {
    PlannerOptions o = PlannerOptions::ewok();
    o.cost.max_velocity_m_s = 1.0;
    sut = std::make_unique<EwokPlanner>(EwokPlanner::create(o).value());
  }
  test::FlightParams params;
  params.speed_m_s = 0.75;
  params.reference_start_s = -6.0;
  params.goal_m = Vector3(20, 0, 1);
  params.keep_reports = true;
  const test::FlightResult f = test::fly(*sut, emptyWorld(), params);
  EXPECT_TRUE(f.success()) << "stuck " << f.stuck << ", fallbacks " << f.total_fallbacks();
  int refused = 0, retried = 0;
  for (const TickReport& rep : f.reports) {
    refused += rep.fallback == FallbackReason::kDynamicLimits ? 1 : 0;
    retried += rep.retried_for_limits ? 1 : 0;
    if (rep.fallback == FallbackReason::kNone) {
      EXPECT_LE(rep.planned_peak_speed_m_s, 1.25 * 1.0 + 1e-9);
    }
  }
  EXPECT_LE(refused, 2);
  if (!GetParam()) {
    EXPECT_GT(retried, 0);  // ewok's clock target; the guided planner's is the progress one
  }
}

// The ceiling is one more obstacle: below it the field is the distance to it where that is nearer than
// the inner field's and than the truncation, with the gradient pointing down; elsewhere the inner field.
TEST(CeilingField, AddsTheCeilingAsAnObstacle) {
  test::AnalyticField inner = emptyWorld();  // ground at z = 0, truncation 1 m
  inner.setStampS(3.0);
  const CeilingField f(inner, 2.0);
  Vector3 g;
  EXPECT_NEAR(f.distanceAt(Vector3(0, 0, 1.6), &g), 0.4, 1e-12);  // the ceiling is nearer than the ground
  EXPECT_EQ(g, Vector3(0, 0, -1));
  EXPECT_NEAR(f.distanceAt(Vector3(0, 0, 0.3), &g), 0.3, 1e-12);  // the ground is nearer
  EXPECT_EQ(g, Vector3(0, 0, 1));
  EXPECT_NEAR(f.distanceAt(Vector3(0, 0, 2.5), &g), 0.0, 1e-12);  // above it: inside the obstacle
  EXPECT_EQ(f.distanceAt(Vector3(0, 0, 1.0), nullptr), 1.0);      // both 1 m away: saturated
  EXPECT_EQ(f.stampS(), 3.0);
  EXPECT_EQ(f.truncationM(), 1.0);
  // The batch form gives the same.
  const std::vector<Vector3> pts = {Vector3(0, 0, 1.6), Vector3(0, 0, 0.3), Vector3(5, 5, 1.9)};
  std::vector<double> d(3);
  std::vector<Vector3> gs(3);
  f.distancesAt(pts, d, gs);
  for (int i = 0; i < 3; ++i) {
    Vector3 gi;
    EXPECT_EQ(d[i], f.distanceAt(pts[i], &gi));
    EXPECT_EQ(gs[i], gi);
  }
  PlannerOptions o = PlannerOptions::ewok();
  o.ceiling_above_target_m = -1.0;
  EXPECT_FALSE(o.validate().isOk());
}

// A wall 1.1 m high and 40 m wide across the line: without a ceiling the planner climbs over it; with
// one 0.6 m above the reference (at 1.6 m), every point it flies stays below the ceiling by the
// clearance margin (it cannot pass, and brakes in front of the wall).
TEST(CeilingField, KeepsTheFlightBelowTheCeiling) {
  auto peakHeight = [](double ceiling) {
    GuidedOptions o = deterministicGuided();
    o.planner.ceiling_above_target_m = ceiling;
    GuidedPlanner p = GuidedPlanner::create(o).value();
    test::AnalyticField world = emptyWorld();
    world.addBox(test::Box{Vector3(6, -20, 0), Vector3(6.5, 20, 1.1)});
    test::FlightParams params;
    params.goal_m = Vector3(14, 0, 1);
    params.timeout_s = 30.0;
    const test::FlightResult f = test::fly(p, world, params);
    EXPECT_FALSE(f.collided) << "ceiling " << ceiling;
    double top = 0.0;
    for (double t = f.executed.startTimeS(); t < f.executed.endTimeS(); t += 0.05) {
      top = std::max(top, f.executed.evaluate(t).z());
    }
    return top;
  };
  EXPECT_GT(peakHeight(0.0), 1.4);
  EXPECT_LT(peakHeight(0.6), 1.6 - 0.35 + 0.02);
}

// A vehicle hovering inside the clearance margin (0.25 m from a wall behind it, the margin 0.35 m) is not
// stuck braking forever: a plan that moves away, never closer than where it starts, is an escape.
TEST_P(PlannerTest, VehicleInsideTheMarginEscapes) {
  test::AnalyticField wall = test::makeWall(-20.25, 20.0, -30.0, 30.0, 20.0);
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  ASSERT_LT(wall.distanceAt(Vector3(0, 0, 1), nullptr), 0.3);
  int clear_ticks = 0;
  Vector3 last_position = Vector3::Zero();
  flyTicks(*sut, wall, lineAlongX(), 8, [&](int n, const VehicleState& s, const TickReport& rep) {
    clear_ticks += rep.fallback == FallbackReason::kNone ? 1 : 0;
    EXPECT_GE(rep.planned_min_clearance_m, 0.25 - 0.03) << "tick " << n;  // never closer than the start
    last_position = s.position_m;
  });
  EXPECT_GE(clear_ticks, 5);
  EXPECT_GT(last_position.x(), 1.0);  // it left the margin
  EXPECT_GT(wall.distanceAt(last_position, nullptr), 0.35);
}

// Where a cruise in the open (tickAfterCruise) is at t = 4 s.
double cruiseXAt4(bool guided) {
  std::unique_ptr<Planner> p = makePlanner(guided);
  test::AnalyticField open = emptyWorld();
  open.setStampS(4.0);
  return tickAfterCruise(*p, open).window.evaluate(4.0).x();
}

// A block across the path 3.5 m ahead, 20 m thick and 60 m wide.
test::AnalyticField blockAhead(double x_now) { return test::makeWall(x_now + 3.5, 20.0, -30.0, 30.0, 20.0); }

// Before the last tick, the optimisation is capped at one evaluation (a time cap hit at once): the plan is
// the warm start, which runs into the block.
void capAtOneEvaluation(Planner& p, bool brake_on_collision) {
  auto& sut = dynamic_cast<RecedingHorizonPlanner&>(p);
  OptimizerOptions opt = sut.options().optimizer;
  opt.max_evaluations = 1;
  ASSERT_TRUE(sut.setOptimizerOptions(opt).isOk());
  sut.setBrakeOnCollision(brake_on_collision);
}

TEST_P(PlannerTest, PlanIntoAnObstacleBrakes) {
  const double x_now = cruiseXAt4(GetParam());
  test::AnalyticField block = blockAhead(x_now);
  block.setStampS(4.0);
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const TickReport rep = tickAfterCruise(*sut, block, false, [](Planner& p) { capAtOneEvaluation(p, true); });
  EXPECT_EQ(rep.optimizer_outcome, OptimizerOutcome::kEvaluationCap);
  if (GetParam()) {
    // The guided planner's corridor candidate (A* to the free space in front of the block, fitted) is
    // clear without any optimisation, so it plans a stop instead of braking.
    EXPECT_EQ(rep.fallback, FallbackReason::kNone);
  } else {
    EXPECT_EQ(rep.fallback, FallbackReason::kCollision);
    expectBrakesToRest(rep);
  }
  // Either way the kept plan stops before the block, with the robot radius to spare.
  EXPECT_GE(rep.planned_min_clearance_m, 0.35);
  EXPECT_LT(rep.window.evaluate(rep.window.endTimeS()).x(), x_now + 3.5 - 0.35);
}

TEST(EwokPlannerTest, CollisionIsCommittedWhenBrakingIsOff) {
  const double x_now = cruiseXAt4(false);
  test::AnalyticField block = blockAhead(x_now);
  block.setStampS(4.0);
  std::unique_ptr<Planner> sut = makePlanner(false);
  const TickReport rep =
      tickAfterCruise(*sut, block, false, [](Planner& p) { capAtOneEvaluation(p, false); });
  EXPECT_EQ(rep.fallback, FallbackReason::kNone);
  EXPECT_TRUE(rep.collision_ignored);
  EXPECT_LT(rep.planned_min_clearance_m, 0.35);
}

TEST_P(PlannerTest, OptimisedPlanStopsBeforeAnObstacleAheadWithoutFallback) {
  // Uncapped, both planners bring the plan to a halt in front of the block by themselves.
  const double x_now = cruiseXAt4(GetParam());
  test::AnalyticField block = blockAhead(x_now);
  block.setStampS(4.0);
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  const TickReport rep = tickAfterCruise(*sut, block);
  EXPECT_EQ(rep.fallback, FallbackReason::kNone);
  EXPECT_GE(rep.planned_min_clearance_m, 0.35);
}

TEST_P(PlannerTest, TimeCapStopsTheOptimisation) {
  std::unique_ptr<Planner> sut = makePlanner(GetParam());
  test::AnalyticField field = emptyWorld();
  field.setStampS(4.0);
  const TickReport rep = tickAfterCruise(*sut, field, false, [](Planner& p) {
    auto& r = dynamic_cast<RecedingHorizonPlanner&>(p);
    OptimizerOptions opt = r.options().optimizer;
    opt.max_time_s = 1e-9;
    ASSERT_TRUE(r.setOptimizerOptions(opt).isOk());
  });
  EXPECT_EQ(rep.optimizer_outcome, OptimizerOutcome::kTimeCap);
  EXPECT_LE(rep.evaluations, 2 * rep.candidates);
}

INSTANTIATE_TEST_SUITE_P(BothPlanners, PlannerTest, testing::Values(false, true),
                         [](const testing::TestParamInfo<bool>& info) {
                           return info.param ? "guided" : "ewok";
                         });

// --- the braking manoeuvre itself ---

TEST(BrakingFreePoints, StopsAlongTheCurrentPathFromTheSameState) {
  auto rng = test::seededRng(300);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    const double speed = 1.0 + 0.2 * trial;  // 1 .. 4.8 m/s
    std::vector<Vector3> pts;
    for (int i = 0; i < 13; ++i)
      pts.push_back(Vector3(speed * 0.5 * i, 0.4 * std::sin(0.4 * i) + u(rng), 1.0));
    const UniformBspline window(6, 0.5, 0.0, pts);
    const std::vector<Vector3> free = brakingFreePoints(window, 6, 3.0);
    std::vector<Vector3> braked = pts;
    std::copy(free.begin(), free.end(), braked.begin() + 6);
    const UniformBspline sut(6, 0.5, 0.0, braked);
    const double t1 = window.segmentStartS(1);
    // Same position and velocity where the manoeuvre starts (fixed points only).
    EXPECT_LT((sut.evaluate(t1) - window.evaluate(t1)).norm(), 1e-12);
    EXPECT_LT((sut.evaluate(t1, 1) - window.evaluate(t1, 1)).norm(), 1e-9);
    // At rest at the end, and close to the old path all along.
    EXPECT_LT(sut.evaluate(sut.endTimeS(), 1).norm(), 1e-9);
    // The speed never exceeds its start by more than the fixed acceleration at t1 allows over one
    // segment, and it is down to a quarter of it 1 s after T_b.
    const double v1 = sut.evaluate(t1, 1).norm();
    const double a1 = sut.evaluate(t1, 2).norm();
    const double tb = std::max({v1 / 3.0, 0.5, 2.0 * (pts[5] - sut.evaluate(t1)).norm() / v1});
    double max_off = 0.0, max_speed = 0.0;
    for (double t = t1; t <= sut.endTimeS(); t += 0.01) {
      const Vector3 p = sut.evaluate(t);
      double nearest = 1e9;
      for (double s = 0.0; s <= window.endTimeS(); s += 0.005)
        nearest = std::min(nearest, (window.evaluate(s) - p).norm());
      max_off = std::max(max_off, nearest);
      max_speed = std::max(max_speed, sut.evaluate(t, 1).norm());
      EXPECT_GT(sut.evaluate(t, 1).dot(window.evaluate(t1, 1)), -0.05 * v1 * v1)
          << "backwards at t " << t << ", speed " << speed;
    }
    EXPECT_LT(max_off, 0.15) << "speed " << speed;
    EXPECT_LE(max_speed, v1 + 0.5 * a1 * 0.5 + 0.02)
        << "speed " << speed << ": the manoeuvre must not speed up";
    EXPECT_LT(sut.evaluate(t1 + tb + 1.0, 1).norm(), 0.25 * v1) << "speed " << speed;
  }
}

TEST(BrakingFreePoints, KeepsAStoppedVehicleStopped) {
  const std::vector<Vector3> pts(13, Vector3(1.0, 2.0, 3.0));
  const UniformBspline window(6, 0.5, 0.0, pts);
  for (const Vector3& p : brakingFreePoints(window, 6, 3.0)) EXPECT_LT((p - pts[0]).norm(), 1e-9);
}

}  // namespace
}  // namespace scrollgrid::planning
