#include "scrollgrid/planning/window_fit.h"

#include <algorithm>
#include <array>

#include <Eigen/Cholesky>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {
namespace {

// A little smoothing of the braking fit (s^5): without it the fit of a wiggly path may creep backwards
// at the end.
constexpr double kBrakeJerkWeight = 1e-2;

}  // namespace

std::vector<Vector3> fitFreePoints(const UniformBspline& window, int num_fixed,
                                   const std::function<Vector3(double)>& target, double jerk_weight,
                                   bool rest_at_end) {
  const int k = window.order(), n = window.numControlPoints(), n_free = n - num_fixed;
  SCROLLGRID_CHECK(num_fixed >= k && n_free >= 1, "fitFreePoints: needs order fixed points and a free one");
  const int n_seg = window.numSegments();
  const int j1 = num_fixed - k + 1;  // first segment with a free point
  const double dt = window.dtS();
  // Unknowns: free points 0 .. n_free - n_eq - 1, then one point shared by the last n_eq free points.
  const int n_eq = rest_at_end ? std::min(n_free, k - 1) : 1;
  const int n_unk = n_free - n_eq + 1;
  auto unknownOf = [&](int free_index) { return std::min(free_index, n_free - n_eq); };
  // Selection S (n x n_unk, free part) and the fixed points F (n x 3): points = F + S X.
  Eigen::MatrixXd sel = Eigen::MatrixXd::Zero(n, n_unk);
  Eigen::MatrixXd fixed = Eigen::MatrixXd::Zero(n, 3);
  for (int p = 0; p < n; ++p) {
    if (p < num_fixed) {
      fixed.row(p) = window.controlPoint(p).transpose();
    } else {
      sel(p, unknownOf(p - num_fixed)) = 1.0;
    }
  }
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(n_unk, n_unk);
  Eigen::MatrixXd atb = Eigen::MatrixXd::Zero(n_unk, 3);
  constexpr int kSamples = 10;
  std::array<double, kMaxSplineOrder> w;
  Eigen::RowVectorXd row(n_unk);
  for (int j = j1; j < n_seg; ++j) {
    for (int i = 0; i <= kSamples; ++i) {
      if (i == kSamples && j + 1 < n_seg) continue;  // u = 1 only at the window's end
      const double u = static_cast<double>(i) / kSamples;
      window.basis().weights(u, 0, w.data());
      Eigen::RowVector3d rhs = target(window.segmentStartS(j) + u * dt).transpose();
      row.setZero();
      for (int m = 0; m < k; ++m) {
        rhs -= w[m] * fixed.row(j + m);
        row += w[m] * sel.row(j + m);
      }
      ata += row.transpose() * row;
      atb += row.transpose() * rhs;
    }
  }
  if (jerk_weight > 0.0) {
    const Eigen::MatrixXd q = squaredDerivativeForm(k, dt, n, 3, j1, n_seg);
    ata += jerk_weight * sel.transpose() * q * sel;
    atb -= jerk_weight * sel.transpose() * q * fixed;
  }
  const Eigen::MatrixXd x = ata.ldlt().solve(atb);
  std::vector<Vector3> out(n_free);
  for (int f = 0; f < n_free; ++f) out[f] = x.row(unknownOf(f)).transpose();
  if (!x.allFinite()) {  // cannot happen with the sampling above (every unknown is sampled); be safe
    out.assign(n_free, window.controlPoint(num_fixed - 1));
  }
  return out;
}

std::vector<Vector3> brakingFreePoints(const UniformBspline& window, int num_fixed,
                                       double deceleration_m_s2) {
  SCROLLGRID_CHECK(deceleration_m_s2 > 0.0, "brakingFreePoints: deceleration must be > 0");
  const int j1 = num_fixed - window.order() + 1;
  const double t1 = window.segmentStartS(j1), t_end = window.endTimeS();
  const double speed = window.evaluate(t1, 1).norm();
  // The fixed points carry the motion on to about the last fixed point (convex hull), so a stop sooner
  // than that is not representable: ramp down over at least the time the current speed needs to get
  // there at half speed on average.
  const double to_last_fixed = (window.controlPoint(num_fixed - 1) - window.evaluate(t1)).norm();
  double tb = std::max(speed / deceleration_m_s2, window.dtS());
  if (speed > 1e-6) tb = std::max(tb, 2.0 * to_last_fixed / speed);
  const UniformBspline current = window;
  auto target = [&](double t) {
    const double x = t - t1;
    const double s = x < tb ? x - x * x / (2.0 * tb) : 0.5 * tb;
    return current.evaluate(std::min(t1 + s, t_end));
  };
  return fitFreePoints(window, num_fixed, target, kBrakeJerkWeight, true);
}

std::vector<Vector3> restingFreePoints(const UniformBspline& window, int num_fixed) {
  SCROLLGRID_CHECK(num_fixed >= 1 && num_fixed < window.numControlPoints(),
                   "restingFreePoints: needs a fixed and a free point");
  return std::vector<Vector3>(window.numControlPoints() - num_fixed, window.controlPoint(num_fixed - 1));
}

}  // namespace scrollgrid::planning
