#pragma once
// The simulator service's logic: the forest, the vehicle (rigid body + Lee controller tracking the
// trajectory messages' committed spline), the stereo camera and the ground-truth run monitor. It stands
// in for a real camera and autopilot on the same topics.

#include <cstdint>
#include <memory>
#include <optional>

#include "scrollgrid/messages.pb.h"
#include "scrollgrid/planning/committed_trajectory.h"
#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/run_monitor.h"
#include "scrollgrid/sim/stereo_renderer.h"
#include "scrollgrid/sim/vehicle.h"

namespace scrollgrid::services {

struct SimNodeConfig {
  sim::ForestParams forest;
  sim::MissionParams mission;
  sim::DisparityCameraConfig camera;
  double max_velocity_m_s = 2.0;
  double reference_speed_fraction = 0.75;
  sim::RunMonitorParams monitor;
  Status validate() const;
};

struct SimNodeStats {
  std::uint64_t frames = 0, trajectories = 0, invalid = 0;
  std::string last_error;
};

class SimNode {
 public:
  static Result<SimNode> create(const SimNodeConfig& config);

  const sim::Mission& mission() const { return mission_; }
  const sim::Forest& forest() const { return *forest_; }
  msg::Goal goal(std::int64_t stamp_ns) const;  // start, goal and the reference's speed; leaves at t = 0

  // Advances the vehicle to t_s and judges the outcome; returns it.
  sim::RunOutcome advanceTo(double t_s);
  msg::Odometry odometry();
  msg::Disparity renderDisparity();  // what the camera sees now, inline pixels
  // With camera mode sgbm: the rendered stereo pair instead, for the stereo service to match (inline).
  bool publishesPairs() const { return pairs_ != nullptr; }
  msg::StereoPair renderStereoPair();
  Status onTrajectory(const msg::Trajectory& message);

  const sim::RunMetrics& metrics() const { return monitor_->metrics(); }
  const sim::Odometry& state() const { return vehicle_->odometry(); }
  const SimNodeStats& stats() const { return stats_; }

 private:
  SimNode() = default;

  SimNodeConfig config_;
  std::unique_ptr<sim::Forest> forest_;  // stable address: the camera and the monitor refer to it
  sim::Mission mission_;
  std::unique_ptr<sim::DisparitySource> camera_;
  std::unique_ptr<sim::StereoRenderer> pairs_;  // sgbm mode
  std::unique_ptr<sim::Multirotor> vehicle_;
  std::unique_ptr<sim::RunMonitor> monitor_;
  planning::CommittedTrajectory executed_;
  std::uint64_t odom_seq_ = 0, image_seq_ = 0, last_trajectory_seq_ = 0;
  SimNodeStats stats_;
};

}  // namespace scrollgrid::services
