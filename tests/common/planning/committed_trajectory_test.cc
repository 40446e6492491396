// The controller's spline (committed_trajectory.h): updates replace the points from their start on, a
// lost update is harmless when a later one overlaps, resets and gaps start new pieces, and the squared
// jerk of what was flown is kept across all of them.

#include "scrollgrid/planning/committed_trajectory.h"

#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "support/analytic_fields.h"
#include "support/planning_harness.h"

namespace scrollgrid::planning {
namespace {

// Points along x with some curvature, point i at x = 0.5 i.
std::vector<Vector3> curve(int n, double bend = 0.1) {
  std::vector<Vector3> p;
  for (int i = 0; i < n; ++i) p.emplace_back(0.5 * i, bend * i * i, 1.0);
  return p;
}

void expectSamePoints(const UniformBspline& a, const UniformBspline& b, const char* what) {
  EXPECT_EQ(a.startTimeS(), b.startTimeS()) << what;
  ASSERT_EQ(a.numControlPoints(), b.numControlPoints()) << what;
  for (int i = 0; i < a.numControlPoints(); ++i)
    EXPECT_LT((a.controlPoint(i) - b.controlPoint(i)).norm(), 1e-12) << what << ", point " << i;
}

TEST(CommittedTrajectory, UpdateReplacesThePointsFromItsStart) {
  CommittedTrajectory sut;
  EXPECT_TRUE(sut.empty());
  sut.update(UniformBspline(6, 0.5, 1.0, curve(8)), true, 1.0);
  ASSERT_FALSE(sut.empty());
  EXPECT_EQ(sut.spline().startTimeS(), 1.0);
  // Starting at point 3 (t = 2.5) with 4 points: points 0-2 stay, 3-6 are the update's, 7 is gone.
  std::vector<Vector3> tail = {Vector3(9, 0, 1), Vector3(9, 1, 1), Vector3(9, 2, 1), Vector3(9, 3, 1)};
  sut.update(UniformBspline(6, 0.5, 2.5, tail), false, 1.5);
  ASSERT_EQ(sut.spline().numControlPoints(), 7);
  EXPECT_EQ(sut.spline().startTimeS(), 1.0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(sut.spline().controlPoint(i), curve(8)[i]) << i;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(sut.spline().controlPoint(3 + i), tail[i]) << i;
  // Right after the last point (index 7 = its size) continues the piece: appended.
  sut.update(UniformBspline(6, 0.5, 4.5, {Vector3(10, 0, 1)}), false, 2.0);
  EXPECT_EQ(sut.spline().numControlPoints(), 8);
  EXPECT_EQ(sut.spline().startTimeS(), 1.0);
  // Within a microsecond of a knot (start times cross the wire in nanoseconds) is on that knot.
  sut.update(UniformBspline(6, 0.5, 4.5 + 1e-9, {Vector3(11, 0, 1)}), false, 2.0);
  EXPECT_EQ(sut.spline().numControlPoints(), 8);
  EXPECT_EQ(sut.spline().controlPoints().back(), Vector3(11, 0, 1));
}

TEST(CommittedTrajectory, UpdatesThatDoNotContinueThePieceStartANewOne) {
  const UniformBspline first(6, 0.5, 1.0, curve(8));
  struct Case {
    const char* what;
    UniformBspline update;
    bool reset;
  };
  const std::vector<Case> cases = {
      {"reset", UniformBspline(6, 0.5, 2.0, curve(6)), true},
      {"before the piece", UniformBspline(6, 0.5, 0.5, curve(6)), false},
      {"a gap after its last point", UniformBspline(6, 0.5, 1.0 + 9 * 0.5, curve(6)), false},
      {"off the knots", UniformBspline(6, 0.5, 2.2, curve(6)), false},
      {"another order", UniformBspline(4, 0.5, 2.0, curve(6)), false},
      {"another dt", UniformBspline(6, 0.25, 2.0, curve(6)), false},
  };
  for (const Case& c : cases) {
    CommittedTrajectory sut;
    sut.update(first, true, 1.0);
    sut.update(c.update, c.reset, 1.5);
    expectSamePoints(sut.spline(), c.update, c.what);
    EXPECT_EQ(sut.spline().order(), c.update.order()) << c.what;
    EXPECT_EQ(sut.spline().dtS(), c.update.dtS()) << c.what;
  }
  // An update without points changes nothing.
  CommittedTrajectory sut;
  sut.update(first, true, 1.0);
  sut.update(UniformBspline(6, 0.5, 2.0, {}), true, 1.5);
  expectSamePoints(sut.spline(), first, "empty update");
}

TEST(CommittedTrajectory, KeepsTheJerkOfWhatWasFlown) {
  CommittedTrajectory sut;
  const UniformBspline first(6, 0.5, 1.0, curve(8, 0.3));
  sut.update(first, true, 1.0);
  const double end = first.endTimeS();
  EXPECT_NEAR(sut.squaredJerkM2S5(end), first.integralSquaredDerivative(3), 1e-9);
  EXPECT_GT(sut.squaredJerkM2S5(end), 0.0);
  // Replacing the future at t = 1.6 keeps what was flown until then, and counts the new points after.
  const double now = 1.6;
  std::vector<Vector3> straight(6, Vector3(0, 0, 1));
  sut.update(UniformBspline(6, 0.5, 2.0, straight), false, now);
  const double expected =
      first.integralSquaredDerivative(3, 1.0, now) + sut.spline().integralSquaredDerivative(3, now, 10.0);
  EXPECT_NEAR(sut.squaredJerkM2S5(10.0), expected, 1e-9 * (1.0 + expected));
  // A reset keeps everything flown so far; a piece that starts later adds nothing before its start.
  const double flown = sut.squaredJerkM2S5(9.0);
  sut.update(UniformBspline(6, 0.5, 10.0, curve(6)), true, 9.0);
  EXPECT_NEAR(sut.squaredJerkM2S5(10.0), flown, 1e-9 * (1.0 + flown));
  sut.forgetBefore(10.0);  // nothing to forget: the piece starts there
  EXPECT_NEAR(sut.squaredJerkM2S5(10.0), flown, 1e-9 * (1.0 + flown));
}

// A long flight forgets what it flew: samples after the cut and the total jerk stay as they were.
TEST(CommittedTrajectory, ForgettingThePastKeepsSamplesAndJerk) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> step(0.0, 0.3);
  CommittedTrajectory full, trimmed;
  Vector3 p(0.0, 0.0, 1.0);
  std::vector<Vector3> all;
  for (int i = 0; i < 6; ++i) all.push_back(p += Vector3(0.5, step(rng), step(rng)));
  full.update(UniformBspline(6, 0.5, 2.0, all), true, 2.0);
  trimmed.update(UniformBspline(6, 0.5, 2.0, all), true, 2.0);
  int trims = 0;
  for (int k = 0; k < 400; ++k) {
    // As a planner's window moves on: its 6 fixed points, the last one new.
    all.push_back(p += Vector3(0.5, step(rng), step(rng)));
    const UniformBspline window(6, 0.5, 2.0 + 0.5 * (k + 1), {all.end() - 6, all.end()});
    const double now = 2.0 + 0.5 * k;
    full.update(window, false, now);
    trimmed.update(window, false, now);
    const int before = trimmed.spline().numControlPoints();
    trimmed.forgetBefore(now - 1.0);
    trims += trimmed.spline().numControlPoints() < before ? 1 : 0;
    for (double t : {now - 1.0, now - 0.3, now, now + 0.7}) {
      const auto a = full.sample(t), b = trimmed.sample(t);
      ASSERT_LT((a.position_m - b.position_m).norm(), 1e-9) << k << " " << t;
      ASSERT_LT((a.velocity_m_s - b.velocity_m_s).norm(), 1e-9);
      ASSERT_LT((a.acceleration_m_s2 - b.acceleration_m_s2).norm(), 1e-8);
    }
    const double j = full.squaredJerkM2S5(now);
    ASSERT_NEAR(trimmed.squaredJerkM2S5(now), j, 1e-9 * (1.0 + j)) << k;
  }
  EXPECT_GE(trims, 5);
  EXPECT_LT(trimmed.spline().numControlPoints(), 64 + 6 + 4);
  EXPECT_EQ(full.spline().numControlPoints(), 406);
  // After the end: the last point at rest.
  const double end = full.spline().endTimeS();
  const CommittedTrajectory::Sample after = full.sample(end + 3.0);
  EXPECT_TRUE(after.position_m.isApprox(full.spline().evaluate(end)));
  EXPECT_EQ(after.velocity_m_s.norm(), 0.0);
}

class LostUpdateTest : public testing::TestWithParam<bool> {};

// A planner's ticks flown with perfect tracking; the same reports with one of them lost give the same
// spline once a later report has arrived (before, it ends one knot earlier), and the same jerk.
TEST_P(LostUpdateTest, ALostTickReportLeavesTheSplineAsWithoutLoss) {
  std::unique_ptr<Planner> planner = test::makePlanner(GetParam());
  test::AnalyticField field(1.0);
  field.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  field.addCylinder(test::Cylinder{Eigen::Vector2d(6.0, 0.2), 0.4});
  const LineReference reference =
      LineReference::create(Vector3(0, 0, 1), Vector3(30, 0, 1), 1.5, 0.0).value();
  CommittedTrajectory all;
  std::vector<std::pair<double, TickReport>> reports;
  VehicleState state{0.0, Vector3(0, 0, 1), Vector3::Zero()};
  for (int n = 0; n < 16; ++n) {
    const double t = 0.5 * n;
    if (n > 0) {
      const CommittedTrajectory::Sample s = all.sample(t);
      state = VehicleState{t, s.position_m, s.velocity_m_s};
    }
    Result<TickReport> r = planner->tick(state, field, reference);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    ASSERT_EQ(r.value().reset, n == 0) << n;
    all.commit(r.value(), t);
    reports.emplace_back(t, r.value());
  }
  for (const int lost : {1, 5, 14}) {
    CommittedTrajectory sut;
    for (int n = 0; n < static_cast<int>(reports.size()); ++n) {
      if (n != lost) sut.commit(reports[n].second, reports[n].first);
    }
    expectSamePoints(sut.spline(), all.spline(), "one report lost");
    const double end = all.spline().endTimeS();
    EXPECT_NEAR(sut.squaredJerkM2S5(end), all.squaredJerkM2S5(end), 1e-9 * (1.0 + all.squaredJerkM2S5(end)))
        << lost;
  }
}

INSTANTIATE_TEST_SUITE_P(Planners, LostUpdateTest, testing::Values(false, true),
                         [](const testing::TestParamInfo<bool>& i) { return i.param ? "guided" : "ewok"; });

// After a reset the controller's new piece covers the tick's time: it starts there, on the state.
TEST(CommittedTrajectory, AResetPieceStartsAtTheTick) {
  std::unique_ptr<Planner> planner = test::makePlanner(false);
  test::AnalyticField field(1.0);
  field.addHalfSpace(test::HalfSpace{Vector3::Zero(), Vector3::UnitZ()});
  const LineReference reference =
      LineReference::create(Vector3(0, 0, 1), Vector3(30, 0, 1), 1.5, 0.0).value();
  const VehicleState state{3.0, Vector3(1, 0, 1), Vector3(1.2, 0.3, 0.0)};
  Result<TickReport> r = planner->tick(state, field, reference);
  ASSERT_TRUE(r.isOk()) << r.status().message();
  ASSERT_TRUE(r.value().reset);
  const UniformBspline update = controllerUpdate(r.value());
  EXPECT_EQ(update.startTimeS(), 3.0);
  EXPECT_LT((update.evaluate(3.0) - state.position_m).norm(), 1e-9);
  EXPECT_LT((update.evaluate(3.0, 1) - state.velocity_m_s).norm(), 1e-9);
  CommittedTrajectory sut;
  sut.commit(r.value(), 3.0);
  EXPECT_LT((sut.sample(3.0).velocity_m_s - state.velocity_m_s).norm(), 1e-9);
}

}  // namespace
}  // namespace scrollgrid::planning
