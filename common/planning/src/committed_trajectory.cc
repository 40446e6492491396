#include "scrollgrid/planning/committed_trajectory.h"

#include <algorithm>
#include <cmath>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {

UniformBspline controllerUpdate(const TickReport& report) {
  const UniformBspline& flown = report.flown;
  if (!report.reset) return flown;
  const long before = std::lround((flown.startTimeS() - report.reset_start_time_s) / flown.dtS());
  if (before <= 0 || before > static_cast<long>(report.committed_m.size())) return flown;
  std::vector<Vector3> points(report.committed_m.begin(), report.committed_m.begin() + before);
  points.insert(points.end(), flown.controlPoints().begin(), flown.controlPoints().end());
  return UniformBspline(flown.order(), flown.dtS(), report.reset_start_time_s, std::move(points));
}

void CommittedTrajectory::commit(const TickReport& report, double now_s) {
  update(controllerUpdate(report), report.reset, now_s);
}

void CommittedTrajectory::update(const UniformBspline& update, bool reset, double now_s) {
  if (update.numControlPoints() == 0) return;
  closeJerkUntil(now_s);
  // Where the update's first point lies on the current piece; knots within a thousandth of dt match
  // (start times cross the wire in nanoseconds).
  bool continues =
      spline_.has_value() && !reset && update.order() == spline_->order() && update.dtS() == spline_->dtS();
  long index = 0;
  if (continues) {
    const double knots = (update.startTimeS() - spline_->startTimeS()) / spline_->dtS();
    index = std::lround(knots);
    continues = std::abs(knots - static_cast<double>(index)) < 1e-3 && index >= 0 &&
                index <= spline_->numControlPoints();
  }
  if (!continues) {
    spline_ = update;
    return;
  }
  std::vector<Vector3>& points = spline_->controlPoints();
  points.resize(static_cast<std::size_t>(index));
  points.insert(points.end(), update.controlPoints().begin(), update.controlPoints().end());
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

double CommittedTrajectory::uncountedJerk(double t_s) const {
  if (empty() || !(t_s > counted_s_)) return 0.0;
  return spline_->integralSquaredDerivative(3, counted_s_, t_s);
}

void CommittedTrajectory::closeJerkUntil(double t_s) {
  if (!(t_s > counted_s_)) return;
  closed_jerk_ += uncountedJerk(t_s);
  counted_s_ = t_s;
}

void CommittedTrajectory::forgetBefore(double t_s) {
  constexpr int kBatch = 64;
  if (empty()) return;
  const UniformBspline& s = *spline_;
  const int old =
      std::min(s.numSegments() - 1, static_cast<int>(std::floor((t_s - s.startTimeS()) / s.dtS())));
  if (old < kBatch) return;
  const double new_start_s = s.segmentStartS(old);
  closeJerkUntil(new_start_s);
  std::vector<Vector3> kept(s.controlPoints().begin() + old, s.controlPoints().end());
  spline_ = UniformBspline(s.order(), s.dtS(), new_start_s, std::move(kept));
}

double CommittedTrajectory::squaredJerkM2S5(double t_s) const { return closed_jerk_ + uncountedJerk(t_s); }

}  // namespace scrollgrid::planning
