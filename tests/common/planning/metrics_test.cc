// Trajectory metrics against closed forms and brute force; the line reference.

#include "scrollgrid/planning/metrics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "scrollgrid/planning/reference.h"
#include "support/analytic_fields.h"
#include "support/random.h"

namespace scrollgrid::planning {
namespace {

TEST(Metrics, UniformMotionHasNoJerkAndItsLengthIsSpeedTimesTime) {
  std::vector<Vector3> pts;
  for (int i = 0; i < 13; ++i) pts.push_back(Vector3(0.75 * i, 0.0, 1.0));  // 1.5 m/s at dt 0.5
  const UniformBspline s(6, 0.5, 0.0, pts);
  const TrajectoryMetrics m = computeMetrics(s, 0.3, 3.3, nullptr);
  EXPECT_NEAR(m.duration_s, 3.0, 1e-12);
  EXPECT_NEAR(m.squared_jerk_integral_m2_s5, 0.0, 1e-18);
  EXPECT_NEAR(m.path_length_m, 4.5, 1e-9);
  EXPECT_TRUE(std::isnan(m.min_clearance_m));
}

TEST(Metrics, JerkIntegralIsAnalyticAndMatchesFineQuadrature) {
  auto rng = test::seededRng(400);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector3> pts;
  for (int i = 0; i < 20; ++i) pts.push_back(Vector3(0.8 * i + u(rng), u(rng), 1.0 + 0.3 * u(rng)));
  const UniformBspline s(6, 0.5, 0.0, pts);
  const TrajectoryMetrics m = computeMetrics(s, 0.7, 6.2, nullptr);
  // Midpoint rule with 1 ms steps on |p'''|^2 (smooth inside segments; the jerk is continuous for order 6).
  double num = 0.0;
  const int n = 5500;
  for (int k = 0; k < n; ++k) num += s.evaluate(0.7 + (k + 0.5) * 0.001, 3).squaredNorm() * 0.001;
  EXPECT_NEAR(m.squared_jerk_integral_m2_s5, num, 1e-5 * num);
  // Path length against a fine polyline.
  double len = 0.0;
  Vector3 prev = s.evaluate(0.7);
  for (int k = 1; k <= 55000; ++k) {
    const Vector3 p = s.evaluate(0.7 + k * 1e-4);
    len += (p - prev).norm();
    prev = p;
  }
  EXPECT_NEAR(m.path_length_m, len, 1e-6 * len);
}

TEST(Metrics, MinClearanceFindsTheClosestApproach) {
  test::AnalyticField f(std::numeric_limits<double>::infinity(), true);
  f.addCylinder(test::Cylinder{Eigen::Vector2d(3.0, 1.0), 0.4});
  std::vector<Vector3> pts;
  for (int i = 0; i < 13; ++i) pts.push_back(Vector3(0.75 * i, 0.0, 1.0));
  const UniformBspline s(6, 0.5, 0.0, pts);
  double at = 0.0;
  const double clearance = minClearanceM(s, f, s.startTimeS(), s.endTimeS(), 0.001, &at);
  EXPECT_NEAR(clearance, 0.6, 1e-5);
  EXPECT_NEAR(s.evaluate(at).x(), 3.0, 2e-3);
}

TEST(LineReference, MovesAtConstantSpeedAndStopsAtTheGoal) {
  const LineReference ref = LineReference::create(Vector3(0, 0, 1), Vector3(3, 4, 1), 2.0, 10.0).value();
  EXPECT_DOUBLE_EQ(ref.lengthM(), 5.0);
  EXPECT_DOUBLE_EQ(ref.arrivalTimeS(), 12.5);
  EXPECT_LT((ref.sample(9.0).position_m - Vector3(0, 0, 1)).norm(), 1e-15);
  EXPECT_LT(ref.sample(9.0).velocity_m_s.norm(), 1e-15);
  EXPECT_LT((ref.sample(11.0).position_m - Vector3(1.2, 1.6, 1)).norm(), 1e-12);
  EXPECT_LT((ref.sample(11.0).velocity_m_s - Vector3(1.2, 1.6, 0)).norm(), 1e-12);
  EXPECT_LT((ref.sample(20.0).position_m - Vector3(3, 4, 1)).norm(), 1e-15);
  EXPECT_LT(ref.sample(20.0).velocity_m_s.norm(), 1e-15);
  EXPECT_NEAR(ref.closestTimeS(Vector3(1.2, 1.6, 5.0)), 11.0, 1e-12);
  EXPECT_NEAR(ref.closestTimeS(Vector3(-5, 0, 0)), 10.0, 1e-12);
  EXPECT_FALSE(LineReference::create(Vector3(0, 0, 0), Vector3(1, 0, 0), 0.0, 0.0).isOk());
  EXPECT_FALSE(LineReference::create(Vector3(0, 0, std::nan("")), Vector3(1, 0, 0), 1.0, 0.0).isOk());
}

}  // namespace
}  // namespace scrollgrid::planning
