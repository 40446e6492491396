#include "sim_node.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "scrollgrid/flight/flight.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/world.h"

namespace scrollgrid::services {
namespace {

messages::OdometryData odometryData(const sim::Odometry& o) {
  return {o.time_s, o.position_m, o.orientation, o.velocity_m_s, o.angular_velocity_rad_s};
}

messages::StereoPairData pairData(sim::StereoPair&& p) {
  messages::StereoPairData d;
  d.width_px = p.camera.width_px;
  d.height_px = p.camera.height_px;
  d.focal_px = p.camera.focal_px;
  d.cx_px = p.camera.cx_px;
  d.cy_px = p.camera.cy_px;
  d.baseline_m = p.baseline_m;
  d.world_T_left = p.world_T_left;
  d.left_u8 = std::move(p.left.pixels);
  d.right_u8 = std::move(p.right.pixels);
  return d;
}

}  // namespace

Status SimNodeConfig::validate() const {
  if (Status s = mission.validate(); !s) return s;
  if (Status s = camera.validate(); !s) return s;
  if (!(max_velocity_m_s > 0.0) || max_velocity_m_s > 20.0)
    return Status::invalid("sim: max velocity in (0, 20] m/s");
  if (!(reference_speed_fraction > 0.0) || reference_speed_fraction > 1.0) {
    return Status::invalid("sim: reference speed fraction in (0, 1]");
  }
  if (forests < 1 || forests > 100000) return Status::invalid("sim: forests in [1, 100000]");
  if (!(flight_time_s >= 0.0) || !std::isfinite(flight_time_s))
    return Status::invalid("sim: flight_time_s must be >= 0 (0: no limit)");
  return Status::ok();
}

Result<SimNode> SimNode::create(const SimNodeConfig& config) {
  if (Status s = config.validate(); !s) return s;
  SimNode n;
  n.config_ = config;
  n.config_.monitor.v_max_m_s = config.max_velocity_m_s;
  if (Status s = n.enterForest(std::nullopt, 0.0); !s) return s;
  Result<sim::Multirotor> vehicle =
      sim::Multirotor::create(sim::MultirotorParams{}, sim::LeeGains{}, sim::VehicleSimParams{},
                              sim::Multirotor::hoverAt(n.mission_.start_m, n.mission_.headingRad()));
  if (!vehicle) return vehicle.status();
  n.vehicle_ = std::make_unique<sim::Multirotor>(std::move(vehicle).value());
  n.yaw_ = flight::VelocityYaw(n.mission_.headingRad());
  return n;
}

Status SimNode::enterForest(std::optional<Eigen::Vector2d> start_xy_m, double now_s) {
  sim::ForestParams fp = config_.forest;
  fp.seed += runs_.size();
  Result<sim::Forest> generated =
      config_.world.empty() ? sim::Forest::generate(fp) : sim::loadWorld(config_.world);
  if (!generated) return generated.status();
  sim::MissionParams mp = config_.mission;
  mp.seed += runs_.size();
  Result<sim::Mission> mission = sim::makeMission(generated.value(), mp);
  if (!mission) return mission.status();
  // Shifted so that the mission starts at start_xy_m: the start's clearance comes with it.
  const Eigen::Vector2d shift =
      start_xy_m ? Eigen::Vector2d(*start_xy_m - mission.value().start_m.head<2>()) : Eigen::Vector2d::Zero();
  auto forest = std::make_unique<sim::Forest>(generated.value().shifted(shift));
  sim::Mission m = mission.value();
  m.start_m.head<2>() += shift;
  m.goal_m.head<2>() += shift;
  // The camera and the monitor refer to the forest: all three are replaced together.
  std::unique_ptr<sim::StereoRenderer> pairs;
  std::unique_ptr<sim::DisparitySource> camera;
  if (config_.camera.mode == sim::DisparityMode::kSgbm) {
    sim::StereoRenderParams r = config_.camera.render;
    r.width_px = config_.camera.sgbm_width_px;
    r.seed = config_.camera.seed + runs_.size();
    Result<sim::StereoRenderer> p = sim::StereoRenderer::create(*forest, r);
    if (!p) return p.status();
    pairs = std::make_unique<sim::StereoRenderer>(std::move(p).value());
  } else {
    sim::DisparityCameraConfig c = config_.camera;
    c.seed += runs_.size();
    Result<std::unique_ptr<sim::DisparitySource>> source = sim::makeDisparitySource(*forest, c);
    if (!source) return source.status();
    camera = std::move(source).value();
  }
  Result<sim::RunMonitor> monitor = sim::RunMonitor::create(*forest, m, config_.monitor);
  if (!monitor) return monitor.status();
  monitor_ = std::make_unique<sim::RunMonitor>(std::move(monitor).value());
  pairs_ = std::move(pairs);
  camera_ = std::move(camera);
  forest_ = std::move(forest);
  mission_ = m;
  forest_start_s_ = now_s;
  return Status::ok();
}

msg::Goal SimNode::goal(std::int64_t stamp_ns) const {
  msg::Goal g;
  messages::fillHeader(g.mutable_header(), stamp_ns, goalSeq(), "world", "sim");
  messages::toProto(messages::GoalData{mission_.start_m, mission_.goal_m,
                                       config_.reference_speed_fraction * config_.max_velocity_m_s,
                                       config_.max_velocity_m_s, forest_start_s_},
                    &g);
  return g;
}

sim::RunOutcome SimNode::overallOutcome() const {
  for (const ForestRun& r : runs_) {
    if (r.metrics.outcome != sim::RunOutcome::kSuccess && r.metrics.outcome != sim::RunOutcome::kInProgress)
      return r.metrics.outcome;
  }
  const bool any_decided = std::any_of(runs_.begin(), runs_.end(), [](const ForestRun& r) {
    return r.metrics.outcome != sim::RunOutcome::kInProgress;
  });
  return any_decided ? sim::RunOutcome::kSuccess : sim::RunOutcome::kTimeout;
}

sim::RunOutcome SimNode::advanceTo(double t_s) {
  if (ended_) return overallOutcome();
  const double yaw = mission_.headingRad();
  vehicle_->advanceTo(t_s, [&](double t) {
    if (!config_.yaw_along_velocity) return flight::controllerReference(executed_, mission_.start_m, yaw, t);
    sim::ReferenceState ref = flight::controllerReference(executed_, mission_.start_m, yaw_.yawRad(), t);
    yaw_.steer(&ref, t);
    return ref;
  });
  executed_.forgetBefore(t_s - 1.0);  // bounded over long runs
  const sim::RunOutcome outcome = monitor_->add(vehicle_->odometry());
  const bool out_of_time = config_.flight_time_s > 0.0 && t_s >= config_.flight_time_s;
  if (outcome == sim::RunOutcome::kInProgress && !out_of_time) return outcome;
  runs_.push_back({config_.forest.seed + runs_.size(), forest_start_s_, mission_, monitor_->metrics()});
  if (out_of_time || static_cast<int>(runs_.size()) >= config_.forests) {
    ended_ = true;
    return overallOutcome();
  }
  // The next forest starts where the vehicle is.
  if (Status s = enterForest(vehicle_->odometry().position_m.head<2>(), t_s); !s) {
    stats_.last_error = "sim: cannot make the next forest: " + s.message();
    ended_ = true;
    return overallOutcome();
  }
  return sim::RunOutcome::kInProgress;
}

msg::Odometry SimNode::odometry() {
  msg::Odometry m;
  const sim::Odometry& o = vehicle_->odometry();
  messages::fillHeader(m.mutable_header(), messages::toNs(o.time_s), ++odom_seq_, "world", "sim");
  messages::toProto(odometryData(o), &m);
  return m;
}

msg::StereoPair SimNode::renderStereoPair() {
  SCROLLGRID_CHECK(pairs_ != nullptr, "renderStereoPair: the camera mode is not sgbm");
  const sim::Odometry& o = vehicle_->odometry();
  sim::StereoPair pair = pairs_->render(sim::cameraPoseFromBody(o.worldTBody()));
  msg::StereoPair m;
  messages::fillHeader(m.mutable_header(), messages::toNs(o.time_s), ++image_seq_, "camera", "sim");
  messages::toProto(pairData(std::move(pair)), &m);
  ++stats_.frames;
  return m;
}

msg::Disparity SimNode::renderDisparity() {
  SCROLLGRID_CHECK(camera_ != nullptr, "renderDisparity: the camera mode is sgbm (stereo pairs)");
  const sim::Odometry& o = vehicle_->odometry();
  const sim::DisparityImage image = camera_->render(sim::cameraPoseFromBody(o.worldTBody()));
  msg::Disparity m;
  messages::fillHeader(m.mutable_header(), messages::toNs(o.time_s), ++image_seq_, "camera", "sim");
  messages::toProto(messages::DisparityData{image.disparity_px, image.camera, image.world_T_camera}, &m);
  ++stats_.frames;
  return m;
}

Status SimNode::onTrajectory(const msg::Trajectory& message) {
  Result<messages::TrajectoryUpdate> t = messages::fromProto(message);
  if (!t) {
    ++stats_.invalid;
    stats_.last_error = t.status().message();
    return t.status();
  }
  const messages::TrajectoryUpdate& u = t.value();
  // A plan reflects images the simulator took: not newer than now (one frame of slack), and its spline
  // cannot start far in the future.
  const std::int64_t now_ns = messages::toNs(vehicle_->timeS());
  if (message.header().stamp_ns() > now_ns + messages::toNs(0.1) ||
      u.start_time_s > vehicle_->timeS() + 10.0) {
    ++stats_.invalid;
    stats_.last_error = "sim: trajectory stamped in the future";
    return Status::invalid(stats_.last_error);
  }
  const std::uint64_t seq = message.header().seq();
  // A new planner process starts its sequence again at 1: accept a reset from anyone, else in order.
  if (!u.reset && seq <= last_trajectory_seq_) {
    ++stats_.invalid;
    stats_.last_error = "sim: trajectory sequence not increasing";
    return Status::invalid(stats_.last_error);
  }
  last_trajectory_seq_ = seq;
  // Each message is the whole spline flown from its start on: it replaces what the controller holds from
  // there, so that a lost message changes nothing once a later one overlaps (or starts a new spline when
  // none does, as after a reset or when the first messages were lost).
  executed_.update(planning::UniformBspline(u.order, u.dt_s, u.start_time_s, u.control_points_m), u.reset,
                   vehicle_->timeS());
  if (u.look_at_m) yaw_.setLookAt(*u.look_at_m);
  ++stats_.trajectories;
  return Status::ok();
}

}  // namespace scrollgrid::services
