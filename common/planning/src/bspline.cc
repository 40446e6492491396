#include "scrollgrid/planning/bspline.h"

#include <array>
#include <cmath>
#include <memory>
#include <string>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {
namespace {

using Poly = std::vector<double>;  // coefficients of u^0, u^1, ...

// p * (a + b u)
Poly mulLinear(const Poly& p, double a, double b) {
  Poly out(p.size() + 1, 0.0);
  for (std::size_t i = 0; i < p.size(); ++i) {
    out[i] += a * p[i];
    out[i + 1] += b * p[i];
  }
  return out;
}

// Pieces of the basic B-spline N_order on the knots 0 .. order: piece q is N on [q, q + 1] as a
// polynomial in u = t - q. Cox-de Boor: N_r(t) = t / (r-1) N_{r-1}(t) + (r - t) / (r-1) N_{r-1}(t - 1).
std::vector<Poly> basicSplinePieces(int order) {
  std::vector<Poly> pieces{Poly{1.0}};
  for (int r = 2; r <= order; ++r) {
    std::vector<Poly> next(r, Poly(r, 0.0));
    const double inv = 1.0 / (r - 1);
    for (int q = 0; q < r; ++q) {
      if (q <= r - 2) {  // t / (r-1) * piece q of N_{r-1}, t = q + u
        const Poly a = mulLinear(pieces[q], q * inv, inv);
        for (std::size_t i = 0; i < a.size(); ++i) next[q][i] += a[i];
      }
      if (q >= 1) {  // (r - t) / (r-1) * piece q-1 of N_{r-1}
        const Poly b = mulLinear(pieces[q - 1], (r - q) * inv, -inv);
        for (std::size_t i = 0; i < b.size(); ++i) next[q][i] += b[i];
      }
    }
    pieces = std::move(next);
  }
  return pieces;
}

}  // namespace

BsplineBasis::BsplineBasis(int order) : order_(order) {
  SCROLLGRID_CHECK(order >= 1 && order <= kMaxSplineOrder, "B-spline order out of range");
  const int k = order;
  const std::vector<Poly> pieces = basicSplinePieces(k);
  Eigen::MatrixXd a0(k, k);
  for (int m = 0; m < k; ++m) {
    const Poly& piece = pieces[k - 1 - m];
    for (int i = 0; i < k; ++i) a0(i, m) = piece[i];
  }
  coeff_.push_back(a0);
  for (int r = 1; r < k; ++r) {
    const Eigen::MatrixXd& prev = coeff_.back();
    Eigen::MatrixXd ar = Eigen::MatrixXd::Zero(k, k);
    for (int i = 0; i + 1 < k; ++i) ar.row(i) = (i + 1) * prev.row(i + 1);
    coeff_.push_back(ar);
  }
  Eigen::MatrixXd hilbert(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) hilbert(i, j) = 1.0 / (i + j + 1);
  for (int r = 0; r < k; ++r) {
    const Eigen::MatrixXd g = coeff_[r].transpose() * hilbert * coeff_[r];
    gram_.push_back(0.5 * (g + g.transpose()));  // exactly symmetric
  }
}

void BsplineBasis::weights(double u, int derivative, double* out) const {
  const int k = order_;
  if (derivative >= k) {
    for (int m = 0; m < k; ++m) out[m] = 0.0;
    return;
  }
  const Eigen::MatrixXd& a = coeff_[derivative];
  for (int m = 0; m < k; ++m) {
    double v = 0.0;
    for (int i = k - 1 - derivative; i >= 0; --i) v = v * u + a(i, m);  // Horner
    out[m] = v;
  }
}

const BsplineBasis& basisOfOrder(int order) {
  SCROLLGRID_CHECK(order >= 1 && order <= kMaxSplineOrder, "B-spline order out of range");
  // Built once on first use; function-local statics are initialised thread-safely.
  static const std::array<std::unique_ptr<BsplineBasis>, kMaxSplineOrder + 1> kBases = [] {
    std::array<std::unique_ptr<BsplineBasis>, kMaxSplineOrder + 1> b;
    for (int k = 1; k <= kMaxSplineOrder; ++k) b[k] = std::make_unique<BsplineBasis>(k);
    return b;
  }();
  return *kBases[order];
}

Result<UniformBspline> UniformBspline::create(int order, double dt_s, double start_time_s,
                                              std::vector<Vector3> control_points_m) {
  if (order < 1 || order > kMaxSplineOrder) {
    return Status::invalid("B-spline order " + std::to_string(order) + " outside [1, " +
                           std::to_string(kMaxSplineOrder) + "]");
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s))
    return Status::invalid("B-spline dt must be positive and finite");
  if (!std::isfinite(start_time_s)) return Status::invalid("B-spline start time must be finite");
  for (const Vector3& p : control_points_m) {
    if (!p.allFinite()) return Status::invalid("B-spline control point is not finite");
  }
  return UniformBspline(order, dt_s, start_time_s, std::move(control_points_m));
}

UniformBspline::UniformBspline(int order, double dt_s, double start_time_s,
                               std::vector<Vector3> control_points_m)
    : order_(order),
      dt_s_(dt_s),
      start_time_s_(start_time_s),
      basis_(&basisOfOrder(order)),
      points_(std::move(control_points_m)) {
  SCROLLGRID_CHECK(dt_s > 0.0, "B-spline dt must be positive");
}

int UniformBspline::segmentAt(double t_s, double* u) const {
  const int n = numSegments();
  SCROLLGRID_CHECK(n > 0, "B-spline has no segment");
  const double s = (t_s - start_time_s_) / dt_s_;
  if (!(s > 0.0)) {  // also NaN
    *u = 0.0;
    return 0;
  }
  if (s >= n) {
    *u = 1.0;
    return n - 1;
  }
  const int j = static_cast<int>(s);
  *u = s - j;
  return j;
}

Vector3 UniformBspline::evaluateSegment(int segment, double u, int derivative) const {
  std::array<double, kMaxSplineOrder> w;
  basis_->weights(u, derivative, w.data());
  Vector3 p = Vector3::Zero();
  for (int m = 0; m < order_; ++m) p += w[m] * points_[segment + m];
  return p * std::pow(dt_s_, -derivative);
}

Vector3 UniformBspline::evaluate(double t_s, int derivative) const {
  double u = 0.0;
  const int j = segmentAt(t_s, &u);
  return evaluateSegment(j, u, derivative);
}

double UniformBspline::integralSquaredDerivative(int derivative, double t0_s, double t1_s) const {
  const int n = numSegments();
  if (n == 0 || derivative >= order_ || !(t1_s > t0_s)) return 0.0;
  const double lo = std::max(t0_s, startTimeS()), hi = std::min(t1_s, endTimeS());
  if (!(hi > lo)) return 0.0;
  const int k = order_;
  const Eigen::MatrixXd& a = basis_->coefficients(derivative);
  const double scale = std::pow(dt_s_, 1.0 - 2.0 * derivative);
  double total = 0.0;
  const int j0 = std::max(0, static_cast<int>(std::floor((lo - start_time_s_) / dt_s_)));
  const int j1 = std::min(n - 1, static_cast<int>(std::floor((hi - start_time_s_) / dt_s_)));
  std::array<double, 2 * kMaxSplineOrder> ua_pow{}, ub_pow{};
  for (int j = j0; j <= j1; ++j) {
    const double ua = std::clamp((lo - segmentStartS(j)) / dt_s_, 0.0, 1.0);
    const double ub = std::clamp((hi - segmentStartS(j)) / dt_s_, 0.0, 1.0);
    if (!(ub > ua)) continue;
    // Polynomial of the derivative on this segment, per axis: c_i = sum_m A(i, m) P_{j+m}.
    Eigen::Matrix<double, Eigen::Dynamic, 3> c = Eigen::Matrix<double, Eigen::Dynamic, 3>::Zero(k, 3);
    for (int m = 0; m < k; ++m) c += a.col(m) * points_[j + m].transpose();
    double pa = ua, pb = ub;
    for (int e = 0; e < 2 * k - 1; ++e) {  // u^(e+1) at both ends
      ua_pow[e] = pa;
      ub_pow[e] = pb;
      pa *= ua;
      pb *= ub;
    }
    const int deg = k - 1 - derivative;
    for (int i = 0; i <= deg; ++i) {
      for (int l = 0; l <= deg; ++l) {
        const double integral = (ub_pow[i + l] - ua_pow[i + l]) / (i + l + 1);
        total += c.row(i).dot(c.row(l)) * integral;
      }
    }
  }
  return total * scale;
}

void UniformBspline::dropFront(int n) {
  SCROLLGRID_CHECK(n >= 0 && n <= numControlPoints(), "dropFront beyond the control points");
  points_.erase(points_.begin(), points_.begin() + n);
  start_time_s_ += n * dt_s_;
}

Eigen::MatrixXd squaredDerivativeForm(int order, double dt_s, int num_control_points, int derivative,
                                      int first_segment, int end_segment) {
  const BsplineBasis& basis = basisOfOrder(order);
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(num_control_points, num_control_points);
  if (derivative >= order) return q;
  const int n_seg = std::max(0, num_control_points - order + 1);
  first_segment = std::max(first_segment, 0);
  end_segment = std::min(end_segment, n_seg);
  const Eigen::MatrixXd g = basis.gram(derivative) * std::pow(dt_s, 1.0 - 2.0 * derivative);
  for (int j = first_segment; j < end_segment; ++j) q.block(j, j, order, order) += g;
  return q;
}

}  // namespace scrollgrid::planning
