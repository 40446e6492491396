#pragma once
// Ground-truth judge of one flight: consumes odometry samples and decides collision, success or timeout
// (REFERENCE.md: collision if the true clearance falls below the robot radius, success if the goal is reached
// within 0.5 m with no collision before 3 * distance / v_max + 10 s), with the run's metrics.
// Clearance is checked along the straight segment between consecutive samples, not only at the samples,
// so a fast pass between two samples is not missed.

#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/vehicle.h"

namespace scrollgrid::sim {

struct RunMonitorParams {
  double robot_radius_m = 0.35;                         // collision radius of the outcome
  std::vector<double> report_radii_m{0.25, 0.35, 0.5};  // collision flags reported besides
  double goal_tolerance_m = 0.5;
  double v_max_m_s = 2.0;       // of the run; sets the timeout
  double timeout_factor = 3.0;  // timeout = factor * distance / v_max + slack
  double timeout_slack_s = 10.0;
  // The ground (z = 0) counts as an obstacle: a vehicle below the robot radius has hit it. The thesis's
  // definition names trees only; the ground clearance is reported separately either way.
  bool ground_is_obstacle = true;
  double clearance_tolerance_m = 0.001;  // accuracy of the minimum clearance along segments
  Status validate() const;
};

enum class RunOutcome { kInProgress, kSuccess, kCollision, kTimeout };
std::string_view toString(RunOutcome outcome);

struct RunMetrics {
  RunOutcome outcome = RunOutcome::kInProgress;
  double outcome_time_s = 0.0;  // when the outcome was decided, from the first sample
  double elapsed_s = 0.0;       // first to last sample
  double path_length_m = 0.0;
  double min_clearance_m = 0.0;  // to trees and (if an obstacle) the ground, along the path (within
                                 // clearance_tolerance_m where below the largest radius + 1 m)
  double min_tree_clearance_m = 0.0;
  double min_ground_clearance_m = 0.0;  // lowest altitude
  double min_goal_distance_m = 0.0;
  std::vector<bool> collided;  // per report_radii_m: min_clearance_m < radius at any time
  // After a collision: the point of least clearance on the first segment that came below robot_radius_m.
  Point3 collision_point_m{0.0, 0.0, 0.0};
  int samples = 0;
};

class RunMonitor {
 public:
  // The forest must outlive the monitor.
  static Result<RunMonitor> create(const Forest& forest, const Mission& mission,
                                   const RunMonitorParams& params);

  // Adds a sample (times must not decrease); returns the outcome, which is final once not kInProgress.
  // Metrics keep accumulating after the outcome is decided.
  RunOutcome add(const Odometry& odom);
  bool finished() const { return metrics_.outcome != RunOutcome::kInProgress; }
  const RunMetrics& metrics() const { return metrics_; }
  double timeoutS() const { return timeout_s_; }
  // Clearance at p as the monitor sees it: trees and, if enabled, the ground.
  double clearanceM(const Point3& p) const;

 private:
  RunMonitor(const Forest& forest, const Mission& mission, const RunMonitorParams& params);
  // Minimum of clearanceM over the segment a-b (ends' clearances ca, cb), within the tolerance where it is
  // below the largest radius + 1 m, and the parameter s in [0, 1] where it is attained.
  double segmentMin(const Point3& a, double ca, const Point3& b, double cb, double* s_min) const;
  void refine(const Point3& a, double ca, double sa, const Point3& b, double cb, double sb, double cap_m,
              double* best, double* s_best, int depth) const;

  const Forest* forest_;
  Mission mission_;
  RunMonitorParams params_;
  double timeout_s_ = 0.0;
  RunMetrics metrics_;
  bool have_last_ = false;
  Odometry last_;
  double last_clearance_ = 0.0;
  double t_first_ = 0.0;
};

}  // namespace scrollgrid::sim
