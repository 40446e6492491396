#include "scrollgrid/planning/window_cost.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {
namespace {

// exp(e) - 1 and its derivative, continued linearly above kMaxExponent so that a wild trial point of
// the optimiser yields a large finite value instead of inf (ewok overflows there).
constexpr double kMaxExponent = 60.0;

void softExp(double e, double* value, double* derivative) {
  if (e <= kMaxExponent) {
    const double x = std::exp(e);
    *value = x - 1.0;
    *derivative = x;
  } else {
    const double x = std::exp(kMaxExponent);
    *value = x * (1.0 + (e - kMaxExponent)) - 1.0;
    *derivative = x;
  }
}

bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

Status CostParams::validate() const {
  if (!finiteNonNegative(acceleration_weight)) return Status::invalid("acceleration_weight must be >= 0");
  if (!finiteNonNegative(jerk_weight)) return Status::invalid("jerk_weight must be >= 0");
  if (!finiteNonNegative(snap_weight)) return Status::invalid("snap_weight must be >= 0");
  if (!finiteNonNegative(endpoint_position_weight))
    return Status::invalid("endpoint_position_weight must be >= 0");
  if (!finiteNonNegative(endpoint_velocity_weight))
    return Status::invalid("endpoint_velocity_weight must be >= 0");
  if (!finiteNonNegative(collision_weight)) return Status::invalid("collision_weight must be >= 0");
  if (!(collision_threshold_m > 0.0) || !std::isfinite(collision_threshold_m))
    return Status::invalid("collision_threshold_m must be > 0");
  if (samples_per_segment < 1 || samples_per_segment > 1000)
    return Status::invalid("samples_per_segment must be in [1, 1000]");
  if (!finiteNonNegative(limit_weight)) return Status::invalid("limit_weight must be >= 0");
  if (!finiteNonNegative(max_velocity_m_s)) return Status::invalid("max_velocity_m_s must be >= 0");
  if (!finiteNonNegative(max_acceleration_m_s2)) return Status::invalid("max_acceleration_m_s2 must be >= 0");
  return Status::ok();
}

Result<WindowCost> WindowCost::create(int order, double dt_s, int num_points, int num_fixed,
                                      const CostParams& params) {
  if (Status s = params.validate(); !s) return s;
  if (order < 2 || order > kMaxSplineOrder) return Status::invalid("window order must be in [2, 12]");
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return Status::invalid("window dt must be > 0");
  if (num_fixed < order) return Status::invalid("window needs at least order fixed points");
  if (num_points <= num_fixed) return Status::invalid("window needs at least one free point");
  return WindowCost(order, dt_s, num_points, num_fixed, params);
}

WindowCost::WindowCost(int order, double dt_s, int num_points, int num_fixed, const CostParams& params)
    : order_(order), num_points_(num_points), num_fixed_(num_fixed), dt_s_(dt_s), params_(params) {
  first_segment_ = params.span == CostSpan::kEwok ? num_fixed - 2 * (order / 2 - 1) : num_fixed - order + 1;
  first_segment_ = std::clamp(first_segment_, 0, numSegments() - 1);
  const int n_seg = numSegments();
  smooth_q_ = Eigen::MatrixXd::Zero(num_points, num_points);
  const double w[3] = {params.acceleration_weight, params.jerk_weight, params.snap_weight};
  for (int r = 2; r <= 4; ++r) {
    if (w[r - 2] == 0.0) continue;
    smooth_q_ += w[r - 2] * squaredDerivativeForm(order, dt_s, num_points, r, first_segment_, n_seg);
  }
  const BsplineBasis& basis = basisOfOrder(order);
  const int s = params.samples_per_segment;
  w_pos_.resize(static_cast<std::size_t>(s) * order);
  w_vel_.resize(w_pos_.size());
  w_acc_.resize(w_pos_.size());
  for (int i = 0; i < s; ++i) {
    const double u = static_cast<double>(i) / s;
    basis.weights(u, 0, &w_pos_[static_cast<std::size_t>(i) * order]);
    basis.weights(u, 1, &w_vel_[static_cast<std::size_t>(i) * order]);
    basis.weights(u, 2, &w_acc_[static_cast<std::size_t>(i) * order]);
  }
  for (double& v : w_vel_) v /= dt_s;
  for (double& v : w_acc_) v /= dt_s * dt_s;
  end_pos_.resize(order);
  end_vel_.resize(order);
  basis.weights(1.0, 0, end_pos_.data());
  basis.weights(1.0, 1, end_vel_.data());
  for (double& v : end_vel_) v /= dt_s;
  fixed_.assign(num_fixed, Vector3::Zero());
  pts_.resize(num_points, 3);
  const std::size_t n_samples = static_cast<std::size_t>(n_seg - first_segment_) * s;
  samples_.resize(n_samples);
  sample_grads_.resize(n_samples);
  sample_dist_.resize(n_samples);
}

void WindowCost::setFixedPoints(std::span<const Vector3> fixed_m) {
  SCROLLGRID_CHECK(static_cast<int>(fixed_m.size()) == num_fixed_, "setFixedPoints: wrong number of points");
  fixed_.assign(fixed_m.begin(), fixed_m.end());
}

void WindowCost::packFree(std::span<const Vector3> free_m, double* x) {
  for (std::size_t i = 0; i < free_m.size(); ++i)
    for (int a = 0; a < 3; ++a) x[3 * i + a] = free_m[i][a];
}

std::vector<Vector3> WindowCost::windowPoints(const double* x) const {
  std::vector<Vector3> out(fixed_);
  for (int i = 0; i < numFree(); ++i) out.emplace_back(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  return out;
}

void WindowCost::loadPoints(const double* x) const {
  for (int i = 0; i < num_fixed_; ++i) pts_.row(i) = fixed_[i].transpose();
  for (int i = 0; i < numFree(); ++i) pts_.row(num_fixed_ + i) << x[3 * i], x[3 * i + 1], x[3 * i + 2];
}

void WindowCost::addPointGradient(int point, double scale, const Vector3& dir, double* grad) const {
  const int f = point - num_fixed_;
  if (f < 0) return;
  grad[3 * f] += scale * dir.x();
  grad[3 * f + 1] += scale * dir.y();
  grad[3 * f + 2] += scale * dir.z();
}

double WindowCost::smoothness(const double* x, double* grad) const {
  loadPoints(x);
  // Q annihilates constants (derivatives of order >= 1), so shift the points next to the origin first:
  // the same value and gradient with far less cancellation at large coordinates.
  const Eigen::RowVector3d origin = pts_.row(0);
  pts_.rowwise() -= origin;
  const Eigen::Matrix<double, Eigen::Dynamic, 3> qp = smooth_q_ * pts_;
  const double value = (pts_.array() * qp.array()).sum();
  if (grad != nullptr) {
    for (int i = 0; i < numFree(); ++i)
      for (int a = 0; a < 3; ++a) grad[3 * i + a] += 2.0 * qp(num_fixed_ + i, a);
  }
  return value;
}

double WindowCost::endpoint(const double* x, double* grad) const {
  loadPoints(x);
  const int first = numSegments() - 1;  // the last segment, evaluated at u = 1
  Vector3 p = Vector3::Zero(), v = Vector3::Zero();
  for (int m = 0; m < order_; ++m) {
    const Vector3 c = pts_.row(first + m).transpose();
    p += end_pos_[m] * c;
    v += end_vel_[m] * c;
  }
  const Vector3 ep = p - target_.position_m, ev = v - target_.velocity_m_s;
  const double wp = params_.endpoint_position_weight, wv = params_.endpoint_velocity_weight;
  if (grad != nullptr) {
    for (int m = 0; m < order_; ++m) {
      addPointGradient(first + m, 2.0 * wp * end_pos_[m], ep, grad);
      addPointGradient(first + m, 2.0 * wv * end_vel_[m], ev, grad);
    }
  }
  return wp * ep.squaredNorm() + wv * ev.squaredNorm();
}

double WindowCost::collision(const double* x, double* grad) const {
  if (field_ == nullptr || params_.collision_weight == 0.0) return 0.0;
  loadPoints(x);
  const int s = params_.samples_per_segment, n_seg = numSegments();
  std::size_t k = 0;
  for (int j = first_segment_; j < n_seg; ++j) {
    for (int i = 0; i < s; ++i, ++k) {
      const double* w = &w_pos_[static_cast<std::size_t>(i) * order_];
      Vector3 p = Vector3::Zero();
      for (int m = 0; m < order_; ++m) p += w[m] * pts_.row(j + m).transpose();
      samples_[k] = p;
    }
  }
  field_->distancesAt(
      samples_, sample_dist_,
      grad != nullptr ? std::span<Eigen::Vector3d>(sample_grads_) : std::span<Eigen::Vector3d>());
  const double tau = params_.collision_threshold_m, wc = params_.collision_weight;
  double total = 0.0;
  k = 0;
  for (int j = first_segment_; j < n_seg; ++j) {
    for (int i = 0; i < s; ++i, ++k) {
      const double d = sample_dist_[k];
      if (d > tau) continue;
      const double diff = d - tau;
      total += 0.5 * diff * diff / tau;
      if (grad != nullptr) {
        const double* w = &w_pos_[static_cast<std::size_t>(i) * order_];
        const double scale = wc * diff / tau;
        for (int m = 0; m < order_; ++m) addPointGradient(j + m, scale * w[m], sample_grads_[k], grad);
      }
    }
  }
  return wc * total;
}

double WindowCost::softLimits(const double* x, double* grad) const {
  const double limits[2] = {params_.max_velocity_m_s, params_.max_acceleration_m_s2};
  if (params_.limit_weight == 0.0 || (limits[0] == 0.0 && limits[1] == 0.0)) return 0.0;
  loadPoints(x);
  const int s = params_.samples_per_segment, n_seg = numSegments();
  const double wl = params_.limit_weight;
  double total = 0.0;
  for (int r = 0; r < 2; ++r) {
    if (limits[r] == 0.0) continue;
    const double lim2 = limits[r] * limits[r];
    const std::vector<double>& table = r == 0 ? w_vel_ : w_acc_;
    for (int j = first_segment_; j < n_seg; ++j) {
      for (int i = 0; i < s; ++i) {
        const double* w = &table[static_cast<std::size_t>(i) * order_];
        Vector3 q = Vector3::Zero();
        for (int m = 0; m < order_; ++m) q += w[m] * pts_.row(j + m).transpose();
        const double n2 = q.squaredNorm();
        if (n2 <= lim2) continue;
        double value = 0.0, dvalue = 0.0;
        softExp(n2 - lim2, &value, &dvalue);
        total += value;
        if (grad != nullptr) {
          for (int m = 0; m < order_; ++m) addPointGradient(j + m, wl * 2.0 * dvalue * w[m], q, grad);
        }
      }
    }
  }
  return wl * total;
}

double WindowCost::total(const double* x, double* grad, CostBreakdown* terms) const {
  if (grad != nullptr) std::fill(grad, grad + numVariables(), 0.0);
  CostBreakdown c;
  c.smoothness = smoothness(x, grad);
  c.endpoint = endpoint(x, grad);
  c.collision = collision(x, grad);
  c.limits = softLimits(x, grad);
  if (terms != nullptr) *terms = c;
  return c.total();
}

}  // namespace scrollgrid::planning
