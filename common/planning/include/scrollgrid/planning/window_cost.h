#pragma once
// ewok's objective over one receding-horizon window of a uniform B-spline (REFERENCE.md, "Planner";
// docs/PLANNING.md, "Cost terms"). The window holds num_points control points: num_fixed fixed ones (the
// executed past) followed by the free ones, the optimisation variables, laid out point-major
// x = (f0.x, f0.y, f0.z, f1.x, ...).
//
//   smoothness  sum_{r=2,3,4} w_r integral |p^(r)(t)|^2 dt             (exact quadratic form)
//   endpoint    w_p |p(t_e) - g_p|^2 + w_v |p'(t_e) - g_v|^2             (t_e: end of the window)
//   collision   w_c sum_samples 0.5 (d - tau)^2 / tau  where d <= tau   (d: distance field at p(t_s))
//   limits      w_l sum_samples sum_{r=1,2} exp(|p^(r)|^2 - L_r^2) - 1 where |p^(r)| > L_r
//
// The sampled terms use samples_per_segment samples at u = i / samples_per_segment of every costed
// segment; the smoothness integral covers the same segments.

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/bspline.h"
#include "scrollgrid/planning/distance_field.h"
#include "scrollgrid/planning/reference.h"

namespace scrollgrid::planning {

// Which segments of the window the cost terms cover.
enum class CostSpan : std::uint8_t {
  // ewok's index arithmetic: from segment num_fixed - 2 (order / 2 - 1) on. For order 6 and 6 fixed
  // points this skips segment 1, the first segment with a free point (its weight there is <= 1/120).
  kEwok,
  // Every segment with at least one free point: from segment num_fixed - order + 1 on.
  kAllFree,
};

struct CostParams {
  double acceleration_weight = 0.1;  // on integral |p''|^2, s^-3 m^2
  double jerk_weight = 0.1;          // on integral |p'''|^2
  double snap_weight = 0.1;          // on integral |p''''|^2
  double endpoint_position_weight = 100.0;
  double endpoint_velocity_weight = 10.0;
  double collision_weight = 1e5;
  double collision_threshold_m = 0.5;  // tau_d; 0.4 m in ewok's large forest
  int samples_per_segment = 10;
  double limit_weight = 1.0;
  double max_velocity_m_s = 2.0;       // ewok's default; 0 disables the term
  double max_acceleration_m_s2 = 5.0;  // 0 disables the term
  CostSpan span = CostSpan::kEwok;

  Status validate() const;
};

struct CostBreakdown {
  double smoothness = 0.0;
  double endpoint = 0.0;
  double collision = 0.0;
  double limits = 0.0;
  double total() const { return smoothness + endpoint + collision + limits; }
};

// Not thread-safe (scratch buffers); one per planner.
class WindowCost {
 public:
  static Result<WindowCost> create(int order, double dt_s, int num_points, int num_fixed,
                                   const CostParams& params);

  int order() const { return order_; }
  double dtS() const { return dt_s_; }
  int numPoints() const { return num_points_; }
  int numFixed() const { return num_fixed_; }
  int numFree() const { return num_points_ - num_fixed_; }
  int numVariables() const { return 3 * numFree(); }
  int numSegments() const { return num_points_ - order_ + 1; }
  int firstCostedSegment() const { return first_segment_; }
  const CostParams& params() const { return params_; }

  void setFixedPoints(std::span<const Vector3> fixed_m);  // numFixed() points
  void setEndpointTarget(const ReferenceSample& target) { target_ = target; }
  const ReferenceSample& endpointTarget() const { return target_; }
  void setField(const DistanceField* field) { field_ = field; }  // null: no collision term
  void setMaxVelocity(double max_velocity_m_s) { params_.max_velocity_m_s = max_velocity_m_s; }

  // Each weighted term at free points x (numVariables()); when grad is not null, its gradient is ADDED.
  double smoothness(const double* x, double* grad) const;
  double endpoint(const double* x, double* grad) const;
  double collision(const double* x, double* grad) const;
  double softLimits(const double* x, double* grad) const;
  // The sum; grad (if not null) is overwritten with the total gradient.
  double total(const double* x, double* grad, CostBreakdown* terms = nullptr) const;

  // The window's control points for free points x.
  std::vector<Vector3> windowPoints(const double* x) const;
  static void packFree(std::span<const Vector3> free_m, double* x);

 private:
  WindowCost(int order, double dt_s, int num_points, int num_fixed, const CostParams& params);
  void loadPoints(const double* x) const;
  void addPointGradient(int point, double scale, const Vector3& dir, double* grad) const;

  int order_, num_points_, num_fixed_, first_segment_;
  double dt_s_;
  CostParams params_;
  Eigen::MatrixXd smooth_q_;  // num_points x num_points, weights included
  // Per sample index i in a segment: order basis weights of position, velocity (1/s), acceleration (1/s^2).
  std::vector<double> w_pos_, w_vel_, w_acc_;
  std::vector<double> end_pos_, end_vel_;  // at u = 1 of the last segment
  std::vector<Vector3> fixed_;
  ReferenceSample target_;
  const DistanceField* field_ = nullptr;

  mutable Eigen::Matrix<double, Eigen::Dynamic, 3> pts_;  // window points, scratch
  mutable std::vector<Eigen::Vector3d> samples_, sample_grads_;
  mutable std::vector<double> sample_dist_;
};

}  // namespace scrollgrid::planning
