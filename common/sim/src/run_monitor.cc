#include "scrollgrid/sim/run_monitor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace scrollgrid::sim {

Status RunMonitorParams::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0))
    why << "robot_radius_m must be >= 0";
  else if (!(std::isfinite(goal_tolerance_m) && goal_tolerance_m > 0.0))
    why << "goal_tolerance_m must be positive";
  else if (!(std::isfinite(v_max_m_s) && v_max_m_s > 0.0))
    why << "v_max_m_s must be positive";
  else if (!(std::isfinite(timeout_factor) && timeout_factor > 0.0 && std::isfinite(timeout_slack_s) &&
             timeout_slack_s >= 0.0))
    why << "timeout_factor must be positive and timeout_slack_s >= 0";
  else if (!(std::isfinite(clearance_tolerance_m) && clearance_tolerance_m > 0.0))
    why << "clearance_tolerance_m must be positive";
  for (double r : report_radii_m) {
    if (!(std::isfinite(r) && r >= 0.0)) why << "report radii must be >= 0";
  }
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("run monitor params: " + s);
}

std::string_view toString(RunOutcome outcome) {
  switch (outcome) {
    case RunOutcome::kInProgress:
      return "in_progress";
    case RunOutcome::kSuccess:
      return "success";
    case RunOutcome::kCollision:
      return "collision";
    case RunOutcome::kTimeout:
      return "timeout";
  }
  return "?";
}

Result<RunMonitor> RunMonitor::create(const Forest& forest, const Mission& mission,
                                      const RunMonitorParams& params) {
  if (Status s = params.validate(); !s) return s;
  if (!(mission.start_m.allFinite() && mission.goal_m.allFinite()))
    return Status::invalid("run monitor: start and goal must be finite");
  return RunMonitor(forest, mission, params);
}

RunMonitor::RunMonitor(const Forest& forest, const Mission& mission, const RunMonitorParams& params)
    : forest_(&forest), mission_(mission), params_(params) {
  timeout_s_ = params.timeout_factor * mission.distanceM() / params.v_max_m_s + params.timeout_slack_s;
  metrics_.collided.assign(params.report_radii_m.size(), false);
  const double inf = std::numeric_limits<double>::infinity();
  metrics_.min_clearance_m = metrics_.min_tree_clearance_m = metrics_.min_ground_clearance_m = inf;
  metrics_.min_goal_distance_m = inf;
}

double RunMonitor::clearanceM(const Point3& p) const {
  const double trees = forest_->clearanceM(p);
  return params_.ground_is_obstacle ? std::min(trees, p.z()) : trees;
}

double RunMonitor::segmentMin(const Point3& a, double ca, const Point3& b, double cb, double* s_min) const {
  double best = std::min(ca, cb);
  *s_min = ca <= cb ? 0.0 : 1.0;
  // Precision matters only near the radii we decide on; farther, the ends' minimum is reported.
  double decide = params_.robot_radius_m;
  for (double r : params_.report_radii_m) decide = std::max(decide, r);
  refine(a, ca, 0.0, b, cb, 1.0, decide + 1.0, &best, s_min, 0);
  return best;
}

void RunMonitor::refine(const Point3& a, double ca, double sa, const Point3& b, double cb, double sb,
                        double cap_m, double* best, double* s_best, int depth) const {
  // clearanceM is 1-Lipschitz, so along the segment it is at least (ca + cb - length) / 2: branch and bound.
  const double lower = 0.5 * (ca + cb - (b - a).norm());
  if (depth >= 40 || lower >= *best - params_.clearance_tolerance_m || lower > cap_m) return;
  const Point3 m = 0.5 * (a + b);
  const double cm = clearanceM(m), sm = 0.5 * (sa + sb);
  if (cm < *best) *best = cm, *s_best = sm;
  if (ca <= cb) {
    refine(a, ca, sa, m, cm, sm, cap_m, best, s_best, depth + 1);
    refine(m, cm, sm, b, cb, sb, cap_m, best, s_best, depth + 1);
  } else {
    refine(m, cm, sm, b, cb, sb, cap_m, best, s_best, depth + 1);
    refine(a, ca, sa, m, cm, sm, cap_m, best, s_best, depth + 1);
  }
}

RunOutcome RunMonitor::add(const Odometry& odom) {
  const Point3& p = odom.position_m;
  SCROLLGRID_CHECK(p.allFinite() && std::isfinite(odom.time_s), "odometry must be finite");
  const double c = clearanceM(p);
  double seg_min = c, s_at = 1.0;
  Point3 a = p;
  double t_a = odom.time_s;
  if (have_last_) {
    SCROLLGRID_CHECK(odom.time_s >= last_.time_s, "odometry time must not decrease");
    a = last_.position_m;
    t_a = last_.time_s;
    seg_min = segmentMin(a, last_clearance_, p, c, &s_at);
    metrics_.path_length_m += (p - a).norm();
  } else {
    t_first_ = odom.time_s;
  }
  ++metrics_.samples;
  metrics_.elapsed_s = odom.time_s - t_first_;
  metrics_.min_tree_clearance_m = std::min(metrics_.min_tree_clearance_m, forest_->clearanceM(p));
  if (have_last_) {
    // The tree clearance along the segment, for the report (the ground's minimum is at an end).
    const Point3 q = a + s_at * (p - a);
    metrics_.min_tree_clearance_m = std::min(metrics_.min_tree_clearance_m, forest_->clearanceM(q));
  }
  metrics_.min_ground_clearance_m = std::min(metrics_.min_ground_clearance_m, p.z());
  metrics_.min_clearance_m = std::min(metrics_.min_clearance_m, seg_min);
  for (std::size_t i = 0; i < params_.report_radii_m.size(); ++i) {
    if (metrics_.min_clearance_m < params_.report_radii_m[i]) metrics_.collided[i] = true;
  }
  // Closest approach to the goal on the segment.
  const Point3 ab = p - a;
  const double u =
      ab.squaredNorm() > 0.0 ? std::clamp((mission_.goal_m - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 1.0;
  const double goal_dist = (a + u * ab - mission_.goal_m).norm();
  metrics_.min_goal_distance_m = std::min(metrics_.min_goal_distance_m, goal_dist);

  if (metrics_.outcome == RunOutcome::kInProgress) {
    const double t_collision = t_a + s_at * (odom.time_s - t_a);
    const double t_goal = t_a + u * (odom.time_s - t_a);
    const bool collided = seg_min < params_.robot_radius_m;
    const bool reached = goal_dist <= params_.goal_tolerance_m;
    // Whichever happened first on this segment decides (a collision at the same instant wins).
    if (collided && (!reached || t_collision <= t_goal)) {
      metrics_.outcome = t_collision - t_first_ > timeout_s_ ? RunOutcome::kTimeout : RunOutcome::kCollision;
      metrics_.outcome_time_s = std::min(t_collision - t_first_, std::max(timeout_s_, 0.0));
      if (metrics_.outcome == RunOutcome::kCollision) metrics_.collision_point_m = a + s_at * (p - a);
    } else if (reached) {
      metrics_.outcome = t_goal - t_first_ > timeout_s_ ? RunOutcome::kTimeout : RunOutcome::kSuccess;
      metrics_.outcome_time_s = std::min(t_goal - t_first_, timeout_s_);
    } else if (odom.time_s - t_first_ > timeout_s_) {
      metrics_.outcome = RunOutcome::kTimeout;
      metrics_.outcome_time_s = timeout_s_;
    }
  }
  have_last_ = true;
  last_ = odom;
  last_clearance_ = c;
  return metrics_.outcome;
}

}  // namespace scrollgrid::sim
