#pragma once
// The controller's side of the receding horizon: the spline of every control point the planner has
// committed (TickReport::committed_m), as ewok's B-spline controller appends them. A planner reset starts
// a new piece at the re-initialised window; the squared jerk of the pieces flown before is kept.

#include <optional>

#include "scrollgrid/planning/bspline.h"
#include "scrollgrid/planning/planner.h"

namespace scrollgrid::planning {

class CommittedTrajectory {
 public:
  bool empty() const { return !spline_.has_value() || spline_->numSegments() == 0; }
  // Appends the report's committed points (a new piece when it reset); now_s closes the old piece.
  void commit(const TickReport& report, double now_s);
  // The same from its parts (a trajectory message): a reset starts a spline of that order and knot
  // spacing at reset_start_time_s.
  void commit(int order, double dt_s, bool reset, double reset_start_time_s,
              const std::vector<Vector3>& points, double now_s);
  // The current piece (CHECKs !empty()).
  const UniformBspline& spline() const;

  struct Sample {
    Vector3 position_m{0.0, 0.0, 0.0};
    Vector3 velocity_m_s{0.0, 0.0, 0.0};
    Vector3 acceleration_m_s2{0.0, 0.0, 0.0};
  };
  // Position, velocity and acceleration at t (CHECKs !empty()); before the piece its first point, after
  // it its last point at rest.
  Sample sample(double t_s) const;
  // Integral of |p'''|^2 over everything flown up to t_s (eq. 5.3).
  double squaredJerkM2S5(double t_s) const;
  // Drops the segments that end before t_s (their jerk is kept), so that a long flight holds a bounded
  // spline; sampling before t_s is then undefined. Works in batches of 64 segments.
  void forgetBefore(double t_s);

 private:
  double pieceJerk(double t_s) const;

  std::optional<UniformBspline> spline_;
  double closed_jerk_ = 0.0;
};

}  // namespace scrollgrid::planning
