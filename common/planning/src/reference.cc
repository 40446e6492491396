#include "scrollgrid/planning/reference.h"

#include <algorithm>
#include <cmath>

namespace scrollgrid::planning {

Result<LineReference> LineReference::create(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m,
                                            double speed_m_s, double start_time_s) {
  if (!start_m.allFinite() || !goal_m.allFinite())
    return Status::invalid("reference: start or goal not finite");
  if (!(speed_m_s > 0.0) || !std::isfinite(speed_m_s)) return Status::invalid("reference: speed must be > 0");
  if (!std::isfinite(start_time_s)) return Status::invalid("reference: start time not finite");
  return LineReference(start_m, goal_m, speed_m_s, start_time_s);
}

LineReference::LineReference(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m, double speed_m_s,
                             double start_time_s)
    : start_m_(start_m),
      goal_m_(goal_m),
      speed_m_s_(speed_m_s),
      start_time_s_(start_time_s),
      length_m_((goal_m - start_m).norm()) {
  dir_ = length_m_ > 0.0 ? Eigen::Vector3d((goal_m - start_m) / length_m_) : Eigen::Vector3d::Zero();
}

ReferenceSample LineReference::sample(double t_s) const {
  const double s = speed_m_s_ * (t_s - start_time_s_);
  ReferenceSample out;
  if (s <= 0.0) {
    out.position_m = start_m_;
  } else if (s >= length_m_) {
    out.position_m = goal_m_;
  } else {
    out.position_m = start_m_ + s * dir_;
    out.velocity_m_s = speed_m_s_ * dir_;
  }
  return out;
}

double LineReference::closestTimeS(const Eigen::Vector3d& p_m) const {
  const double s = std::clamp(dir_.dot(p_m - start_m_), 0.0, length_m_);
  return start_time_s_ + s / speed_m_s_;
}

}  // namespace scrollgrid::planning
