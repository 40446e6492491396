#pragma once
// The global reference the local planner follows: a time-parametrised path g(t). The thesis gives a
// straight line through the forest (LineReference); ewok's examples use a polynomial.

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::planning {

struct ReferenceSample {
  Eigen::Vector3d position_m{0.0, 0.0, 0.0};
  Eigen::Vector3d velocity_m_s{0.0, 0.0, 0.0};
};

class GlobalReference {
 public:
  virtual ~GlobalReference() = default;
  // g(t) and g'(t), t on the planner's clock.
  virtual ReferenceSample sample(double t_s) const = 0;
  // The time whose reference position is nearest to p (progress along the reference).
  virtual double closestTimeS(const Eigen::Vector3d& p_m) const = 0;
  virtual Eigen::Vector3d goalM() const = 0;
  // Nominal speed along the reference, m/s.
  virtual double speedMS() const = 0;
};

// From start to goal at constant speed, leaving start at start_time_s (before it: at start, at rest)
// and staying at goal once there.
class LineReference final : public GlobalReference {
 public:
  static Result<LineReference> create(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m,
                                      double speed_m_s, double start_time_s);

  ReferenceSample sample(double t_s) const override;
  double closestTimeS(const Eigen::Vector3d& p_m) const override;
  Eigen::Vector3d goalM() const override { return goal_m_; }
  double speedMS() const override { return speed_m_s_; }

  const Eigen::Vector3d& startM() const { return start_m_; }
  double startTimeS() const { return start_time_s_; }
  double lengthM() const { return length_m_; }
  // Time at which the reference reaches the goal.
  double arrivalTimeS() const { return start_time_s_ + length_m_ / speed_m_s_; }

 private:
  LineReference(const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m, double speed_m_s,
                double start_time_s);
  Eigen::Vector3d start_m_, goal_m_, dir_;
  double speed_m_s_, start_time_s_, length_m_;
};

}  // namespace scrollgrid::planning
