#pragma once
// Uniform B-splines of any order k (degree k - 1) in 3D, see docs/PLANNING.md ("Splines").
//
// Control points P_0 .. P_{N-1}, knot spacing dt. Segment j (0 <= j < N - k + 1) covers
// [t0 + j dt, t0 + (j + 1) dt] and blends P_j .. P_{j+k-1}; with u = (t - t0) / dt - j in [0, 1],
//   p(t) = sum_m B_m(u) P_{j+m},   B_m(u) = sum_i A(i, m) u^i,
// where B_m is the piece k-1-m of the basic B-spline N_k on the knots 0, 1, .., k (Cox-de Boor).
// Time derivatives scale by dt^-r. The integral of a squared derivative over a segment is the exact
// quadratic form dt^(1 - 2r) c^T G_r c per axis, G_r(m, n) = int_0^1 B_m^(r)(u) B_n^(r)(u) du.

#include <algorithm>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::planning {

using Vector3 = Eigen::Vector3d;

inline constexpr int kMaxSplineOrder = 12;

// The polynomial pieces of one order's segment basis, and their Gram matrices. Immutable; one shared
// instance per order (basisOfOrder).
class BsplineBasis {
 public:
  int order() const { return order_; }
  // A_r(i, m): coefficient of u^i in the r-th u-derivative of B_m (r in [0, order)).
  const Eigen::MatrixXd& coefficients(int derivative) const { return coeff_[derivative]; }
  // G_r(m, n) = int_0^1 B_m^(r) B_n^(r) du, r in [0, order).
  const Eigen::MatrixXd& gram(int derivative) const { return gram_[derivative]; }
  // The order weights B_m^(r)(u) (u-derivative, no dt scaling) into out[0 .. order). Zero for r >= order.
  void weights(double u, int derivative, double* out) const;

  explicit BsplineBasis(int order);  // use basisOfOrder

 private:
  int order_;
  std::vector<Eigen::MatrixXd> coeff_;
  std::vector<Eigen::MatrixXd> gram_;
};

// The shared basis of an order in [1, kMaxSplineOrder] (CHECKs the range).
const BsplineBasis& basisOfOrder(int order);

class UniformBspline {
 public:
  // order in [1, kMaxSplineOrder], dt > 0, finite values; any number of control points (no segment when
  // fewer than order).
  static Result<UniformBspline> create(int order, double dt_s, double start_time_s,
                                       std::vector<Vector3> control_points_m);
  UniformBspline() : UniformBspline(6, 0.5, 0.0, {}) {}
  UniformBspline(int order, double dt_s, double start_time_s, std::vector<Vector3> control_points_m);

  int order() const { return order_; }
  double dtS() const { return dt_s_; }
  const BsplineBasis& basis() const { return *basis_; }
  int numControlPoints() const { return static_cast<int>(points_.size()); }
  int numSegments() const { return std::max(0, numControlPoints() - order_ + 1); }
  // The valid time range: start of segment 0 to the end of the last segment.
  double startTimeS() const { return start_time_s_; }
  double endTimeS() const { return start_time_s_ + numSegments() * dt_s_; }
  double segmentStartS(int segment) const { return start_time_s_ + segment * dt_s_; }

  const std::vector<Vector3>& controlPoints() const { return points_; }
  std::vector<Vector3>& controlPoints() { return points_; }
  const Vector3& controlPoint(int i) const { return points_[i]; }

  // The segment containing t (clamped to the valid range) and the local parameter u in [0, 1].
  int segmentAt(double t_s, double* u) const;
  // r-th time derivative at t, clamped to the valid range (CHECKs at least one segment).
  Vector3 evaluate(double t_s, int derivative = 0) const;
  // r-th derivative at local parameter u of a segment.
  Vector3 evaluateSegment(int segment, double u, int derivative = 0) const;

  // Exact integral of |p^(r)(t)|^2 over [t0, t1] (clamped to the valid range), in (unit/s^r)^2 s.
  double integralSquaredDerivative(int derivative, double t0_s, double t1_s) const;
  double integralSquaredDerivative(int derivative) const {
    return integralSquaredDerivative(derivative, startTimeS(), endTimeS());
  }

  // Appends / drops control points; the start time follows the first point (dropFront shifts it by dt).
  void pushBack(const Vector3& p) { points_.push_back(p); }
  void dropFront(int n);

 private:
  int order_;
  double dt_s_;
  double start_time_s_;
  const BsplineBasis* basis_;
  std::vector<Vector3> points_;
};

// The N x N matrix Q with sum over axes of c_axis^T Q c_axis = integral of |p^(r)|^2 over segments
// [first_segment, end_segment) of a spline with num_control_points points (banded, symmetric, PSD).
Eigen::MatrixXd squaredDerivativeForm(int order, double dt_s, int num_control_points, int derivative,
                                      int first_segment, int end_segment);

}  // namespace scrollgrid::planning
