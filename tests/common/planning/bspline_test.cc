// Uniform B-splines: basis against a naive Cox-de Boor recursion, derivatives against finite
// differences, continuity at knots, quadratic forms against numerical integration.

#include "scrollgrid/planning/bspline.h"

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "support/random.h"

namespace scrollgrid::planning {
namespace {

// Oracle: the Cox-de Boor recursion on the integer knots 0, 1, 2, ... (order k: N_{i,k} supported on
// [i, i + k]).
double coxDeBoor(int i, int k, double t) {
  if (k == 1) return (t >= i && t < i + 1) ? 1.0 : 0.0;
  return (t - i) / (k - 1) * coxDeBoor(i, k - 1, t) + (i + k - t) / (k - 1) * coxDeBoor(i + 1, k - 1, t);
}

std::vector<Vector3> randomPoints(int n, std::mt19937_64& rng, double scale = 2.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  std::vector<Vector3> pts(n);
  for (Vector3& p : pts) p = Vector3(u(rng), u(rng), u(rng));
  return pts;
}

// Composite 8-point Gauss-Legendre: exact for polynomials of degree <= 15 on each piece, so exact (up to
// rounding) for |p^(r)|^2 of order <= 8 when the pieces do not straddle a knot.
double numericIntegral(const UniformBspline& s, int r, double t0, double t1, int pieces_per_segment = 7) {
  static const double x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                              -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                              0.7966664774136267,  0.9602898564975363};
  static const double w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873, 0.3626837833783620,
                              0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  const int n = std::max(1, static_cast<int>(std::ceil((t1 - t0) / s.dtS() - 1e-9))) * pieces_per_segment;
  const double h = (t1 - t0) / n;
  double total = 0.0;
  for (int i = 0; i < n; ++i) {
    const double mid = t0 + (i + 0.5) * h;
    for (int g = 0; g < 8; ++g) total += w[g] * 0.5 * h * s.evaluate(mid + 0.5 * h * x[g], r).squaredNorm();
  }
  return total;
}

TEST(BsplineBasis, PartitionOfUnityForEveryOrder) {
  for (int k = 1; k <= kMaxSplineOrder; ++k) {
    const BsplineBasis& sut = basisOfOrder(k);
    for (double u = 0.0; u <= 1.0; u += 0.0625) {
      std::vector<double> w(k);
      sut.weights(u, 0, w.data());
      double sum = 0.0;
      for (const double v : w) {
        EXPECT_GE(v, -1e-12) << "order " << k << " u " << u;
        sum += v;
      }
      EXPECT_NEAR(sum, 1.0, 1e-12) << "order " << k << " u " << u;
      // Derivatives of a partition of unity sum to zero.
      for (int r = 1; r < k; ++r) {
        sut.weights(u, r, w.data());
        double d = 0.0;
        for (const double v : w) d += v;
        EXPECT_NEAR(d, 0.0, 1e-9) << "order " << k << " derivative " << r;
      }
    }
  }
}

TEST(BsplineBasis, Order6KnotWeightsAreTheKnownOnes) {
  std::vector<double> w(6);
  basisOfOrder(6).weights(0.0, 0, w.data());
  const double expected[6] = {1.0 / 120, 26.0 / 120, 66.0 / 120, 26.0 / 120, 1.0 / 120, 0.0};
  for (int m = 0; m < 6; ++m) EXPECT_NEAR(w[m], expected[m], 1e-15) << "m " << m;
}

TEST(UniformBspline, MatchesCoxDeBoorRecursion) {
  auto rng = test::seededRng(1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 1; k <= 9; ++k) {
    const int n = k + 5;
    const std::vector<Vector3> pts = randomPoints(n, rng);
    const double dt = 0.37, t_start = -1.3;
    const UniformBspline sut(k, dt, t_start, pts);
    ASSERT_EQ(sut.numSegments(), n - k + 1);
    for (int trial = 0; trial < 50; ++trial) {
      const double t = t_start + unit(rng) * sut.numSegments() * dt * 0.999999;
      const double tau = (k - 1) + (t - t_start) / dt;  // knot parameter of the naive spline
      Vector3 expected = Vector3::Zero();
      for (int i = 0; i < n; ++i) expected += coxDeBoor(i, k, tau) * pts[i];
      EXPECT_LT((sut.evaluate(t) - expected).norm(), 1e-12) << "order " << k << " t " << t;
    }
  }
}

TEST(UniformBspline, DerivativesMatchFiniteDifferences) {
  auto rng = test::seededRng(2);
  std::uniform_real_distribution<double> unit(0.05, 0.95);
  for (int k = 3; k <= 8; ++k) {
    const UniformBspline sut(k, 0.5, 2.0, randomPoints(k + 4, rng));
    for (int trial = 0; trial < 40; ++trial) {
      const int seg = trial % sut.numSegments();
      const double t = sut.segmentStartS(seg) + unit(rng) * sut.dtS();
      const double h = 1e-5;
      for (int r = 1; r < std::min(k, 4); ++r) {
        const Vector3 fd = (sut.evaluate(t + h, r - 1) - sut.evaluate(t - h, r - 1)) / (2 * h);
        const Vector3 an = sut.evaluate(t, r);
        EXPECT_LT((fd - an).norm(), 1e-6 * (1.0 + an.norm()))
            << "order " << k << " derivative " << r << " t " << t;
      }
    }
  }
}

TEST(UniformBspline, DerivativesUpToOrderMinusTwoAreContinuousAtKnots) {
  auto rng = test::seededRng(3);
  for (int k = 2; k <= kMaxSplineOrder; ++k) {
    const UniformBspline sut(k, 0.5, 0.0, randomPoints(k + 3, rng));
    for (int j = 0; j + 1 < sut.numSegments(); ++j) {
      for (int r = 0; r <= k - 2; ++r) {
        const Vector3 left = sut.evaluateSegment(j, 1.0, r), right = sut.evaluateSegment(j + 1, 0.0, r);
        EXPECT_LT((left - right).norm(), 1e-9 * (1.0 + left.norm()))
            << "order " << k << " knot " << j << " r " << r;
      }
      if (k >= 2) {  // the (k-1)-th derivative jumps in general
        const Vector3 left = sut.evaluateSegment(j, 1.0, k - 1),
                      right = sut.evaluateSegment(j + 1, 0.0, k - 1);
        EXPECT_GT((left - right).norm(), 1e-9) << "order " << k << " knot " << j;
      }
    }
  }
}

TEST(UniformBspline, CollinearEquallySpacedPointsGiveUniformMotion) {
  for (int k = 2; k <= 8; ++k) {
    std::vector<Vector3> pts;
    const Vector3 a(1.0, -2.0, 0.5), b(0.3, 0.1, -0.2);
    for (int i = 0; i < k + 3; ++i) pts.push_back(a + b * i);
    const UniformBspline sut(k, 0.25, 1.0, pts);
    // p(t0) = a + b (k - 2) / 2, velocity b / dt, no acceleration.
    EXPECT_LT((sut.evaluate(1.0) - (a + b * 0.5 * (k - 2))).norm(), 1e-12) << "order " << k;
    EXPECT_LT((sut.evaluate(1.3, 1) - b / 0.25).norm(), 1e-9) << "order " << k;
    if (k >= 3) {
      EXPECT_LT(sut.evaluate(1.3, 2).norm(), 1e-8) << "order " << k;
      EXPECT_NEAR(sut.integralSquaredDerivative(2), 0.0, 1e-12);
    }
    EXPECT_NEAR(sut.integralSquaredDerivative(1), (b / 0.25).squaredNorm() * sut.numSegments() * 0.25, 1e-9);
  }
}

TEST(UniformBspline, IntegralOfSquaredDerivativeMatchesNumericalIntegration) {
  auto rng = test::seededRng(4);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 2; k <= 8; ++k) {
    const UniformBspline sut(k, 0.4, -0.7, randomPoints(k + 5, rng));
    for (int r = 0; r < k; ++r) {
      const double whole = sut.integralSquaredDerivative(r);
      const double numeric = numericIntegral(sut, r, sut.startTimeS(), sut.endTimeS());
      EXPECT_NEAR(whole, numeric, 1e-9 * (1.0 + numeric)) << "order " << k << " derivative " << r;
      // Partial ranges, crossing knots.
      for (int trial = 0; trial < 5; ++trial) {
        double t0 = sut.startTimeS() + unit(rng) * (sut.endTimeS() - sut.startTimeS());
        double t1 = sut.startTimeS() + unit(rng) * (sut.endTimeS() - sut.startTimeS());
        if (t1 < t0) std::swap(t0, t1);
        if (t1 - t0 < 1e-3) continue;
        const double part = sut.integralSquaredDerivative(r, t0, t1);
        // Numerical integration piecewise between knots, so that every piece is one polynomial.
        double num = 0.0;
        double a = t0;
        while (a < t1) {
          const int seg = static_cast<int>(std::floor((a - sut.startTimeS()) / sut.dtS() + 1e-12));
          const double b = std::min(t1, sut.segmentStartS(seg + 1));
          num += numericIntegral(sut, r, a, b, 3);
          a = b;
        }
        EXPECT_NEAR(part, num, 1e-9 * (1.0 + num))
            << "order " << k << " r " << r << " [" << t0 << ", " << t1 << "]";
      }
    }
  }
}

TEST(SquaredDerivativeForm, EqualsTheIntegralOverTheSameSegments) {
  auto rng = test::seededRng(5);
  for (int k = 3; k <= 8; ++k) {
    const int n = k + 6;
    const std::vector<Vector3> pts = randomPoints(n, rng);
    const double dt = 0.5;
    const UniformBspline spline(k, dt, 0.0, pts);
    for (int r = 1; r <= std::min(4, k - 1); ++r) {
      const int first = 2, end = spline.numSegments() - 1;
      const Eigen::MatrixXd sut = squaredDerivativeForm(k, dt, n, r, first, end);
      EXPECT_LE((sut - sut.transpose()).norm(), 1e-14 * sut.norm());
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(sut);
      EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * eig.eigenvalues().maxCoeff()) << "not PSD";
      double quad = 0.0;
      for (int a = 0; a < 3; ++a) {
        Eigen::VectorXd c(n);
        for (int i = 0; i < n; ++i) c[i] = pts[i][a];
        quad += c.dot(sut * c);
      }
      const double integral =
          spline.integralSquaredDerivative(r, spline.segmentStartS(first), spline.segmentStartS(end));
      EXPECT_NEAR(quad, integral, 1e-9 * (1.0 + integral)) << "order " << k << " r " << r;
      EXPECT_NEAR(quad, numericIntegral(spline, r, spline.segmentStartS(first), spline.segmentStartS(end)),
                  1e-9 * (1.0 + integral));
    }
  }
}

TEST(UniformBspline, CreateRejectsBadInput) {
  EXPECT_FALSE(UniformBspline::create(0, 0.5, 0.0, {}).isOk());
  EXPECT_FALSE(UniformBspline::create(kMaxSplineOrder + 1, 0.5, 0.0, {}).isOk());
  EXPECT_FALSE(UniformBspline::create(6, 0.0, 0.0, {}).isOk());
  EXPECT_FALSE(UniformBspline::create(6, std::nan(""), 0.0, {}).isOk());
  EXPECT_FALSE(UniformBspline::create(6, 0.5, 0.0, {Vector3(0, std::nan(""), 0)}).isOk());
  EXPECT_TRUE(UniformBspline::create(6, 0.5, 0.0, std::vector<Vector3>(13, Vector3::Zero())).isOk());
}

TEST(UniformBspline, EvaluationClampsToTheValidRange) {
  auto rng = test::seededRng(6);
  const UniformBspline sut(6, 0.5, 1.0, randomPoints(13, rng));
  EXPECT_LT((sut.evaluate(-100.0) - sut.evaluate(sut.startTimeS())).norm(), 1e-15);
  EXPECT_LT((sut.evaluate(100.0) - sut.evaluate(sut.endTimeS())).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(sut.endTimeS(), 1.0 + 8 * 0.5);
}

TEST(UniformBspline, DropFrontKeepsTheCurve) {
  auto rng = test::seededRng(7);
  UniformBspline sut(6, 0.5, 0.0, randomPoints(13, rng));
  const Vector3 before = sut.evaluate(1.7, 1);
  sut.dropFront(2);
  EXPECT_DOUBLE_EQ(sut.startTimeS(), 1.0);
  EXPECT_LT((sut.evaluate(1.7, 1) - before).norm(), 1e-12);
}

}  // namespace
}  // namespace scrollgrid::planning
