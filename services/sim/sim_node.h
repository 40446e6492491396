#pragma once
// The simulator service's logic: the forest, the vehicle (rigid body + Lee controller tracking the
// spline the trajectory messages make, planning::CommittedTrajectory), the stereo camera and the ground-truth
// run monitor. It stands in for a real camera and autopilot on the same topics.
//
// Successive forests (long runs in one clock): when a forest's outcome is decided and more are due, the
// next one (seed + 1, ...) is placed so that its start is where the vehicle is, the world becomes that
// forest alone (the last one lies behind the camera) and a new goal is published; the vehicle flies on.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scrollgrid/flight/flight.h"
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
  std::string world;  // a world file (.world, .sdf, .bt) flown instead of the generated forests
  sim::MissionParams mission;
  sim::DisparityCameraConfig camera;
  double max_velocity_m_s = 2.0;
  double reference_speed_fraction = 0.75;
  sim::RunMonitorParams monitor;
  int forests = 1;             // flown one after the other, seeds forest.seed, forest.seed + 1, ...
  double flight_time_s = 0.0;  // > 0: the run ends after this much flight time, whatever the forests
  // The controller's yaw follows the spline's direction of motion (flight::VelocityYaw, as
  // FlightConfig::yaw_along_velocity), so that the camera looks where the vehicle flies; off: the
  // mission's heading.
  bool yaw_along_velocity = false;
  Status validate() const;
};

// One forest of the run, once decided (or cut by flight_time_s: kInProgress).
struct ForestRun {
  std::uint64_t seed = 0;
  double start_s = 0.0;  // flight time when the vehicle entered it
  sim::Mission mission;
  sim::RunMetrics metrics;
};

struct SimNodeStats {
  std::uint64_t frames = 0, trajectories = 0, invalid = 0;
  std::string last_error;
};

class SimNode {
 public:
  static Result<SimNode> create(const SimNodeConfig& config);

  const sim::Mission& mission() const { return mission_; }  // of the current forest
  const sim::Forest& forest() const { return *forest_; }
  // Start, goal and the reference's speed in the current forest; the reference leaves when the vehicle
  // entered it. Its sequence number is the forest's (1, 2, ...).
  msg::Goal goal(std::int64_t stamp_ns) const;
  std::uint64_t goalSeq() const { return runs_.size() + 1; }

  // Advances the vehicle to t_s and judges the run: in progress until the last forest is decided (or
  // flight_time_s has passed), then success if every forest decided was, else the first failure.
  sim::RunOutcome advanceTo(double t_s);
  // Forests decided so far (the current one is added when the run ends).
  const std::vector<ForestRun>& forestRuns() const { return runs_; }
  msg::Odometry odometry();
  msg::Disparity renderDisparity();  // what the camera sees now, inline pixels
  // With camera mode sgbm: the rendered stereo pair instead, for the stereo service to match (inline).
  bool publishesPairs() const { return pairs_ != nullptr; }
  msg::StereoPair renderStereoPair();
  // Replaces the controller's spline from the message's start time on (CommittedTrajectory::update): a
  // lost message changes nothing once a later one overlaps. Invalid ones, those stamped in the future and
  // those out of sequence (but a reset: a restarted planner) are refused and counted.
  Status onTrajectory(const msg::Trajectory& message);

  const sim::RunMetrics& metrics() const { return monitor_->metrics(); }  // of the current forest
  const sim::Odometry& state() const { return vehicle_->odometry(); }
  // The controller's spline, as the trajectory messages made it.
  const planning::CommittedTrajectory& trajectory() const { return executed_; }
  const SimNodeStats& stats() const { return stats_; }

 private:
  SimNode() = default;
  // Generates forest number runs_.size() and makes it the world, its start at (x, y) of start_xy_m (or
  // its own start when unset), with a camera and a monitor on it.
  Status enterForest(std::optional<Eigen::Vector2d> start_xy_m, double now_s);
  sim::RunOutcome overallOutcome() const;

  SimNodeConfig config_;
  std::unique_ptr<sim::Forest> forest_;  // stable address: the camera and the monitor refer to it
  sim::Mission mission_;
  std::unique_ptr<sim::DisparitySource> camera_;
  std::unique_ptr<sim::StereoRenderer> pairs_;  // sgbm mode
  std::unique_ptr<sim::Multirotor> vehicle_;
  std::unique_ptr<sim::RunMonitor> monitor_;
  std::vector<ForestRun> runs_;
  double forest_start_s_ = 0.0;
  bool ended_ = false;
  planning::CommittedTrajectory executed_;
  flight::VelocityYaw yaw_{0.0};  // yaw_along_velocity
  std::uint64_t odom_seq_ = 0, image_seq_ = 0, last_trajectory_seq_ = 0;
  SimNodeStats stats_;
};

}  // namespace scrollgrid::services
