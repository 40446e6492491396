#pragma once
// The controller's side of the receding horizon: the spline it flies. Every planner tick hands it what to
// fly from then on (TickReport::flown), a spline whose start time places its control points on the
// controller's: they replace the controller's points from there on. A lost update is therefore harmless as
// long as a later one overlaps the points already held. An update that does not continue the current
// piece (a planner reset, another order or knot spacing, a gap) starts a new piece; the squared jerk of
// what was flown before is kept.

#include <limits>
#include <optional>

#include "scrollgrid/planning/bspline.h"
#include "scrollgrid/planning/planner.h"

namespace scrollgrid::planning {

// What a tick hands the controller: report.flown, which starts one knot after the tick's segment (the
// tick's commit moved the window on). After a reset the controller starts a new piece, which must cover
// the tick's time as well: the re-initialised window's points before flown's (the head of committed_m,
// from reset_start_time_s) are put in front.
UniformBspline controllerUpdate(const TickReport& report);

class CommittedTrajectory {
 public:
  bool empty() const { return !spline_.has_value() || spline_->numSegments() == 0; }
  // Replaces the points from update's start time on by update's; now_s is when it takes effect (the jerk
  // flown until then is kept). Its first point's index on the current piece is
  // round((start - piece start) / dt); a new piece starts instead when reset is set, when there is no
  // piece, when the order or dt differ, when update starts before the piece, off its knots, or after its
  // last point (a gap: the updates in between were lost). An update without points is ignored.
  void update(const UniformBspline& update, bool reset, double now_s);
  // A planner tick's update: update(controllerUpdate(report), report.reset, now_s).
  void commit(const TickReport& report, double now_s);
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
  // Integral of |p'''|^2 over everything flown up to t_s (eq. 5.3): each piece's points as they were
  // while they were flown.
  double squaredJerkM2S5(double t_s) const;
  // Drops the segments that end before t_s (their jerk is kept), so that a long flight holds a bounded
  // spline; sampling before t_s is then undefined. Works in batches of 64 segments.
  void forgetBefore(double t_s);

 private:
  // Jerk of the current piece over [counted_s_, t_s].
  double uncountedJerk(double t_s) const;
  // Adds the current piece's jerk up to t_s to closed_jerk_ (before its points change).
  void closeJerkUntil(double t_s);

  std::optional<UniformBspline> spline_;
  double closed_jerk_ = 0.0;  // flown before counted_s_
  double counted_s_ = -std::numeric_limits<double>::infinity();
};

}  // namespace scrollgrid::planning
