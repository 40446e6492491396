#include "scrollgrid/planning/metrics.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace scrollgrid::planning {
namespace {

// 8-point Gauss-Legendre on [-1, 1].
constexpr std::array<double, 8> kGaussX = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                           -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                           0.7966664774136267,  0.9602898564975363};
constexpr std::array<double, 8> kGaussW = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                           0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                           0.2223810344533745, 0.1012285362903763};
constexpr int kSubIntervals = 4;

}  // namespace

double pathLengthM(const UniformBspline& spline, double t0_s, double t1_s) {
  if (spline.numSegments() == 0) return 0.0;
  const double lo = std::max(t0_s, spline.startTimeS()), hi = std::min(t1_s, spline.endTimeS());
  if (!(hi > lo)) return 0.0;
  const double h = spline.dtS() / kSubIntervals;
  double total = 0.0;
  const int n = static_cast<int>(std::ceil((hi - lo) / h - 1e-12));
  for (int k = 0; k < n; ++k) {
    const double a = lo + k * h, b = std::min(hi, a + h);
    const double mid = 0.5 * (a + b), half = 0.5 * (b - a);
    for (int g = 0; g < 8; ++g)
      total += kGaussW[g] * half * spline.evaluate(mid + half * kGaussX[g], 1).norm();
  }
  return total;
}

double minClearanceM(const UniformBspline& spline, const DistanceField& field, double t0_s, double t1_s,
                     double step_s, double* at_time_s) {
  double best = std::numeric_limits<double>::infinity(), best_t = t0_s;
  if (spline.numSegments() == 0 || !(t1_s >= t0_s) || !(step_s > 0.0)) {
    if (at_time_s != nullptr) *at_time_s = best_t;
    return best;
  }
  const int n = static_cast<int>(std::ceil((t1_s - t0_s) / step_s));
  std::vector<Eigen::Vector3d> pts(static_cast<std::size_t>(n) + 1);
  std::vector<double> d(pts.size());
  for (int k = 0; k <= n; ++k) pts[k] = spline.evaluate(std::min(t1_s, t0_s + k * step_s));
  field.distancesAt(pts, d, {});
  for (int k = 0; k <= n; ++k) {
    if (d[k] < best) {
      best = d[k];
      best_t = std::min(t1_s, t0_s + k * step_s);
    }
  }
  if (at_time_s != nullptr) *at_time_s = best_t;
  return best;
}

TrajectoryMetrics computeMetrics(const UniformBspline& spline, double t0_s, double t1_s,
                                 const DistanceField* field, double clearance_step_s) {
  TrajectoryMetrics m;
  if (spline.numSegments() == 0) return m;
  const double lo = std::max(t0_s, spline.startTimeS()), hi = std::min(t1_s, spline.endTimeS());
  if (!(hi > lo)) return m;
  m.duration_s = hi - lo;
  m.squared_jerk_integral_m2_s5 = spline.integralSquaredDerivative(3, lo, hi);
  m.path_length_m = pathLengthM(spline, lo, hi);
  if (field != nullptr) {
    m.min_clearance_m = minClearanceM(spline, *field, lo, hi, clearance_step_s, &m.min_clearance_time_s);
  } else {
    m.min_clearance_m = std::numeric_limits<double>::quiet_NaN();
  }
  return m;
}

}  // namespace scrollgrid::planning
