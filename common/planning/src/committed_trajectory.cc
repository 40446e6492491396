#include "scrollgrid/planning/committed_trajectory.h"

#include <algorithm>
#include <cmath>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {

void CommittedTrajectory::commit(const TickReport& report, double now_s) {
  commit(report.window.order(), report.window.dtS(), report.reset, report.reset_start_time_s,
         report.committed_m, now_s);
}

void CommittedTrajectory::commit(int order, double dt_s, bool reset, double reset_start_time_s,
                                 const std::vector<Vector3>& points, double now_s) {
  if (points.empty()) return;
  if (!spline_ || reset) {
    closed_jerk_ += pieceJerk(now_s);
    spline_ = UniformBspline(order, dt_s, reset_start_time_s, points);
    return;
  }
  for (const Vector3& p : points) spline_->pushBack(p);
}

const UniformBspline& CommittedTrajectory::spline() const {
  SCROLLGRID_CHECK(!empty(), "CommittedTrajectory: nothing committed");
  return *spline_;
}

CommittedTrajectory::Sample CommittedTrajectory::sample(double t_s) const {
  const UniformBspline& s = spline();
  Sample out;
  out.position_m = s.evaluate(t_s);
  if (t_s <= s.endTimeS()) {
    out.velocity_m_s = s.evaluate(t_s, 1);
    out.acceleration_m_s2 = s.evaluate(t_s, 2);
  }
  return out;
}

double CommittedTrajectory::pieceJerk(double t_s) const {
  if (empty() || t_s <= spline_->startTimeS()) return 0.0;
  return spline_->integralSquaredDerivative(3, spline_->startTimeS(), std::min(t_s, spline_->endTimeS()));
}

void CommittedTrajectory::forgetBefore(double t_s) {
  constexpr int kBatch = 64;
  if (empty()) return;
  const UniformBspline& s = *spline_;
  const int old =
      std::min(s.numSegments() - 1, static_cast<int>(std::floor((t_s - s.startTimeS()) / s.dtS())));
  if (old < kBatch) return;
  const double new_start_s = s.segmentStartS(old);
  closed_jerk_ += s.integralSquaredDerivative(3, s.startTimeS(), new_start_s);
  std::vector<Vector3> kept(s.controlPoints().begin() + old, s.controlPoints().end());
  spline_ = UniformBspline(s.order(), s.dtS(), new_start_s, std::move(kept));
}

double CommittedTrajectory::squaredJerkM2S5(double t_s) const { return closed_jerk_ + pieceJerk(t_s); }

}  // namespace scrollgrid::planning
