// ewok's cost terms: each gradient against central finite differences, each value against a direct
// evaluation on the spline (oracle), in a forest patch and at a wall.

#include "scrollgrid/planning/window_cost.h"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/analytic_fields.h"
#include "support/random.h"

namespace scrollgrid::planning {
namespace {

constexpr int kOrder = 6, kPoints = 13, kFixed = 6;
constexpr double kDt = 0.5;

using Term = std::function<double(const WindowCost&, const double*, double*)>;

struct NamedTerm {
  std::string name;
  Term fn;
};

std::vector<NamedTerm> allTerms() {
  return {
      {"smoothness", [](const WindowCost& c, const double* x, double* g) { return c.smoothness(x, g); }},
      {"endpoint", [](const WindowCost& c, const double* x, double* g) { return c.endpoint(x, g); }},
      {"collision", [](const WindowCost& c, const double* x, double* g) { return c.collision(x, g); }},
      {"soft_limits", [](const WindowCost& c, const double* x, double* g) { return c.softLimits(x, g); }},
      {"total", [](const WindowCost& c, const double* x, double* g) { return c.total(x, g); }},
  };
}

// A window flying along +x at `speed` through the forest patch, jittered.
std::vector<Vector3> randomWindow(std::mt19937_64& rng, double speed, double jitter) {
  std::uniform_real_distribution<double> u(-jitter, jitter), y0(-3.0, 3.0), x0(2.0, 20.0);
  const Vector3 start(x0(rng), y0(rng), 1.0);
  std::vector<Vector3> pts(kPoints);
  for (int i = 0; i < kPoints; ++i)
    pts[i] = start + Vector3(speed * kDt * i, 0.0, 0.0) + Vector3(u(rng), u(rng), 0.3 * u(rng));
  return pts;
}

WindowCost makeCost(const CostParams& params, const std::vector<Vector3>& pts, const DistanceField* field) {
  WindowCost c = WindowCost::create(kOrder, kDt, kPoints, kFixed, params).value();
  c.setFixedPoints(std::span<const Vector3>(pts.data(), kFixed));
  ReferenceSample target;
  target.position_m = pts.back() + Vector3(1.0, 0.5, -0.2);
  target.velocity_m_s = Vector3(1.5, 0.0, 0.0);
  c.setEndpointTarget(target);
  c.setField(field);
  return c;
}

std::vector<double> freeOf(const std::vector<Vector3>& pts) {
  std::vector<double> x(3 * (kPoints - kFixed));
  WindowCost::packFree(std::span<const Vector3>(pts.data() + kFixed, kPoints - kFixed), x.data());
  return x;
}

// Central differences, relative tolerance on the gradient's norm. The distance to a union of obstacles
// has kinks on their medial axes (where two obstacles are equally near); the step is small (1e-7 m, whose
// round-off error is far below the tolerance) so that a sample straddling one is improbable.
void expectGradientMatches(const WindowCost& cost, const NamedTerm& term, std::vector<double> x,
                           double rel_tol, const std::string& where) {
  std::vector<double> g(x.size(), 0.0);
  const double value = term.fn(cost, x.data(), g.data());
  ASSERT_TRUE(std::isfinite(value)) << where;
  double gnorm = 0.0;
  for (const double v : g) gnorm += v * v;
  gnorm = std::sqrt(gnorm);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double h = 1e-7;
    const double xi = x[i];
    x[i] = xi + h;
    const double fp = term.fn(cost, x.data(), nullptr);
    x[i] = xi - h;
    const double fm = term.fn(cost, x.data(), nullptr);
    x[i] = xi;
    const double fd = (fp - fm) / (2 * h);
    EXPECT_NEAR(g[i], fd, rel_tol * (1.0 + gnorm))
        << term.name << " variable " << i << " (" << where << "), value " << value;
  }
}

test::AnalyticField forest() {
  test::ForestPatchParams p;
  p.x0_m = 0.0;
  p.x1_m = 30.0;
  p.y0_m = -6.0;
  p.y1_m = 6.0;
  p.density_per_m2 = 0.25;  // dense, so that most windows have samples within the threshold
  p.seed = 11;
  return test::makeForestPatch(p);
}

TEST(WindowCost, EveryTermGradientMatchesFiniteDifferencesInAForest) {
  const test::AnalyticField field = forest();
  auto rng = test::seededRng(100);
  int with_collision = 0, with_limits = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const double speed = trial % 2 == 0 ? 1.5 : 3.5;  // 3.5 m/s exceeds the 2 m/s limit
    const std::vector<Vector3> pts = randomWindow(rng, speed, 0.6);
    const WindowCost cost = makeCost(CostParams{}, pts, &field);
    const std::vector<double> x = freeOf(pts);
    with_collision += cost.collision(x.data(), nullptr) > 0.0;
    with_limits += cost.softLimits(x.data(), nullptr) > 0.0;
    for (const NamedTerm& t : allTerms())
      expectGradientMatches(cost, t, x, 1e-6, "trial " + std::to_string(trial));
  }
  EXPECT_GT(with_collision, 10) << "too few windows exercise the collision term";
  EXPECT_GT(with_limits, 10) << "too few windows exercise the soft limits";
}

TEST(WindowCost, GradientsMatchForEverySpanAndOrder) {
  const test::AnalyticField field = forest();
  auto rng = test::seededRng(101);
  for (const CostSpan span : {CostSpan::kEwok, CostSpan::kAllFree}) {
    for (const int order : {4, 6, 8}) {
      CostParams params;
      params.span = span;
      const int fixed = order, n = order + 7;
      std::uniform_real_distribution<double> u(-0.5, 0.5);
      std::vector<Vector3> pts(n);
      for (int i = 0; i < n; ++i) pts[i] = Vector3(4.0 + 1.2 * i + u(rng), u(rng), 1.0 + 0.2 * u(rng));
      WindowCost cost = WindowCost::create(order, kDt, n, fixed, params).value();
      cost.setFixedPoints(std::span<const Vector3>(pts.data(), fixed));
      cost.setEndpointTarget(ReferenceSample{pts.back(), Vector3(2.0, 0.0, 0.0)});
      cost.setField(&field);
      std::vector<double> x(3 * (n - fixed));
      WindowCost::packFree(std::span<const Vector3>(pts.data() + fixed, n - fixed), x.data());
      for (const NamedTerm& t : allTerms())
        expectGradientMatches(cost, t, x, 1e-6, "order " + std::to_string(order));
    }
  }
}

TEST(WindowCost, CollisionGradientMatchesAtAWall) {
  // The wall's face x = 6 is flat: samples in front of it see one primitive.
  const test::AnalyticField field = test::makeWall(6.0, 1.0, -10.0, 10.0, 5.0);
  auto rng = test::seededRng(102);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vector3> pts(kPoints);
    for (int i = 0; i < kPoints; ++i) pts[i] = Vector3(5.0 + 0.08 * i + u(rng), u(rng), 1.5 + u(rng));
    const WindowCost cost = makeCost(CostParams{}, pts, &field);
    const std::vector<double> x = freeOf(pts);
    ASSERT_GT(cost.collision(x.data(), nullptr), 0.0);
    expectGradientMatches(cost, allTerms()[2], x, 1e-6, "wall trial " + std::to_string(trial));
  }
}

// Oracle: every term evaluated directly on the spline of the window.
TEST(WindowCost, ValuesMatchADirectEvaluationOnTheSpline) {
  const test::AnalyticField field = forest();
  auto rng = test::seededRng(103);
  for (const CostSpan span : {CostSpan::kEwok, CostSpan::kAllFree}) {
    CostParams params;
    params.span = span;
    for (int trial = 0; trial < 10; ++trial) {
      const std::vector<Vector3> pts = randomWindow(rng, 3.5, 0.5);
      const WindowCost sut = makeCost(params, pts, &field);
      const std::vector<double> x = freeOf(pts);
      const UniformBspline spline(kOrder, kDt, 0.0, pts);
      const int first = span == CostSpan::kEwok ? 2 : 1;
      ASSERT_EQ(sut.firstCostedSegment(), first);
      const double t0 = spline.segmentStartS(first), t1 = spline.endTimeS();
      const double smooth =
          0.1 * (spline.integralSquaredDerivative(2, t0, t1) + spline.integralSquaredDerivative(3, t0, t1) +
                 spline.integralSquaredDerivative(4, t0, t1));
      EXPECT_NEAR(sut.smoothness(x.data(), nullptr), smooth, 1e-9 * smooth);
      const ReferenceSample& g = sut.endpointTarget();
      const double endpoint = 100.0 * (spline.evaluate(t1) - g.position_m).squaredNorm() +
                              10.0 * (spline.evaluate(t1, 1) - g.velocity_m_s).squaredNorm();
      EXPECT_NEAR(sut.endpoint(x.data(), nullptr), endpoint, 1e-9 * endpoint);
      double collision = 0.0, limits = 0.0;
      for (int j = first; j < spline.numSegments(); ++j) {
        for (int i = 0; i < 10; ++i) {
          const double t = spline.segmentStartS(j) + i * kDt / 10;
          const double d = field.distanceAt(spline.evaluateSegment(j, i / 10.0), nullptr);
          if (d <= 0.5) collision += 0.5 * (d - 0.5) * (d - 0.5) / 0.5;
          const double v2 = spline.evaluate(t, 1).squaredNorm(), a2 = spline.evaluate(t, 2).squaredNorm();
          if (v2 > 4.0) limits += std::exp(v2 - 4.0) - 1.0;
          if (a2 > 25.0) limits += std::exp(a2 - 25.0) - 1.0;
        }
      }
      EXPECT_NEAR(sut.collision(x.data(), nullptr), 1e5 * collision, 1e-9 * (1.0 + 1e5 * collision));
      EXPECT_NEAR(sut.softLimits(x.data(), nullptr), limits, 1e-6 * (1.0 + limits));
      CostBreakdown terms;
      const double total = sut.total(x.data(), nullptr, &terms);
      EXPECT_NEAR(total, terms.total(), 1e-12 * (1.0 + total));
    }
  }
}

TEST(WindowCost, DisabledTermsAreZero) {
  CostParams params;
  params.collision_weight = 0.0;
  params.max_velocity_m_s = 0.0;
  params.max_acceleration_m_s2 = 0.0;
  const test::AnalyticField field = forest();
  auto rng = test::seededRng(104);
  const std::vector<Vector3> pts = randomWindow(rng, 4.0, 0.5);
  const WindowCost sut = makeCost(params, pts, &field);
  const std::vector<double> x = freeOf(pts);
  EXPECT_EQ(sut.collision(x.data(), nullptr), 0.0);
  EXPECT_EQ(sut.softLimits(x.data(), nullptr), 0.0);
  const WindowCost no_field = makeCost(CostParams{}, pts, nullptr);
  EXPECT_EQ(no_field.collision(x.data(), nullptr), 0.0);
}

TEST(WindowCost, SoftLimitStaysFiniteForWildPoints) {
  const test::AnalyticField field = forest();
  std::vector<Vector3> pts(kPoints, Vector3(1.0, 0.0, 1.0));
  pts.back() = Vector3(500.0, 0.0, 1.0);  // about 2000 m/s
  const WindowCost sut = makeCost(CostParams{}, pts, &field);
  const std::vector<double> x = freeOf(pts);
  std::vector<double> g(x.size());
  const double v = sut.total(x.data(), g.data());
  EXPECT_TRUE(std::isfinite(v));
  for (const double gi : g) EXPECT_TRUE(std::isfinite(gi));
}

TEST(WindowCost, CreateRejectsBadParameters) {
  CostParams p;
  p.collision_threshold_m = 0.0;
  EXPECT_FALSE(WindowCost::create(6, 0.5, 13, 6, p).isOk());
  p = CostParams{};
  p.samples_per_segment = 0;
  EXPECT_FALSE(WindowCost::create(6, 0.5, 13, 6, p).isOk());
  EXPECT_FALSE(WindowCost::create(6, 0.5, 13, 5, CostParams{}).isOk());  // fixed < order
  EXPECT_FALSE(WindowCost::create(6, 0.5, 6, 6, CostParams{}).isOk());   // no free point
  EXPECT_FALSE(WindowCost::create(6, -0.5, 13, 6, CostParams{}).isOk());
  EXPECT_TRUE(WindowCost::create(6, 0.5, 13, 6, CostParams{}).isOk());
}

}  // namespace
}  // namespace scrollgrid::planning
