#include "sim_node.h"

#include "scrollgrid/flight/flight.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/sim/camera.h"

namespace scrollgrid::services {

Status SimNodeConfig::validate() const {
  if (Status s = mission.validate(); !s) return s;
  if (Status s = camera.validate(); !s) return s;
  if (!(max_velocity_m_s > 0.0) || max_velocity_m_s > 20.0)
    return Status::invalid("sim: max velocity in (0, 20] m/s");
  if (!(reference_speed_fraction > 0.0) || reference_speed_fraction > 1.0) {
    return Status::invalid("sim: reference speed fraction in (0, 1]");
  }
  return Status::ok();
}

Result<SimNode> SimNode::create(const SimNodeConfig& config) {
  if (Status s = config.validate(); !s) return s;
  SimNode n;
  n.config_ = config;
  Result<sim::Forest> forest = sim::Forest::generate(config.forest);
  if (!forest) return forest.status();
  n.forest_ = std::make_unique<sim::Forest>(std::move(forest).value());
  Result<sim::Mission> mission = sim::makeMission(*n.forest_, config.mission);
  if (!mission) return mission.status();
  n.mission_ = mission.value();
  if (config.camera.mode == sim::DisparityMode::kSgbm) {
    sim::StereoRenderParams r = config.camera.render;
    r.width_px = config.camera.sgbm_width_px;
    r.seed = config.camera.seed;
    Result<sim::StereoRenderer> pairs = sim::StereoRenderer::create(*n.forest_, r);
    if (!pairs) return pairs.status();
    n.pairs_ = std::make_unique<sim::StereoRenderer>(std::move(pairs).value());
  } else {
    Result<std::unique_ptr<sim::DisparitySource>> camera =
        sim::makeDisparitySource(*n.forest_, config.camera);
    if (!camera) return camera.status();
    n.camera_ = std::move(camera).value();
  }
  Result<sim::Multirotor> vehicle =
      sim::Multirotor::create(sim::MultirotorParams{}, sim::LeeGains{}, sim::VehicleSimParams{},
                              sim::Multirotor::hoverAt(n.mission_.start_m, n.mission_.headingRad()));
  if (!vehicle) return vehicle.status();
  n.vehicle_ = std::make_unique<sim::Multirotor>(std::move(vehicle).value());
  sim::RunMonitorParams mp = config.monitor;
  mp.v_max_m_s = config.max_velocity_m_s;
  Result<sim::RunMonitor> monitor = sim::RunMonitor::create(*n.forest_, n.mission_, mp);
  if (!monitor) return monitor.status();
  n.monitor_ = std::make_unique<sim::RunMonitor>(std::move(monitor).value());
  return n;
}

msg::Goal SimNode::goal(std::int64_t stamp_ns) const {
  msg::Goal g;
  messages::fillHeader(g.mutable_header(), stamp_ns, 1, "world", "sim");
  messages::toProto(messages::GoalData{mission_.start_m, mission_.goal_m,
                                       config_.reference_speed_fraction * config_.max_velocity_m_s,
                                       config_.max_velocity_m_s, 0.0},
                    &g);
  return g;
}

sim::RunOutcome SimNode::advanceTo(double t_s) {
  const double yaw = mission_.headingRad();
  vehicle_->advanceTo(
      t_s, [&](double t) { return flight::controllerReference(executed_, mission_.start_m, yaw, t); });
  return monitor_->add(vehicle_->odometry());
}

msg::Odometry SimNode::odometry() {
  msg::Odometry m;
  const sim::Odometry& o = vehicle_->odometry();
  messages::fillHeader(m.mutable_header(), messages::toNs(o.time_s), ++odom_seq_, "world", "sim");
  messages::toProto(o, &m);
  return m;
}

msg::StereoPair SimNode::renderStereoPair() {
  SCROLLGRID_CHECK(pairs_ != nullptr, "renderStereoPair: the camera mode is not sgbm");
  const sim::Odometry& o = vehicle_->odometry();
  const sim::StereoPair pair = pairs_->render(sim::cameraPoseFromBody(o.worldTBody()));
  msg::StereoPair m;
  messages::fillHeader(m.mutable_header(), messages::toNs(o.time_s), ++image_seq_, "camera", "sim");
  messages::toProto(pair, &m);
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
  // A plan reflects images the simulator took: not newer than now (one frame of slack), and a new spline
  // cannot start far in the future.
  const std::int64_t now_ns = messages::toNs(vehicle_->timeS());
  if (message.header().stamp_ns() > now_ns + messages::toNs(0.1) ||
      (t.value().reset && t.value().reset_start_time_s > vehicle_->timeS() + 10.0)) {
    ++stats_.invalid;
    stats_.last_error = "sim: trajectory stamped in the future";
    return Status::invalid(stats_.last_error);
  }
  const std::uint64_t seq = message.header().seq();
  // A new planner process starts its sequence again at 1: accept a reset from anyone, else in order.
  if (!t.value().reset && seq <= last_trajectory_seq_) {
    ++stats_.invalid;
    stats_.last_error = "sim: trajectory sequence not increasing";
    return Status::invalid(stats_.last_error);
  }
  if (!t.value().reset && executed_.empty()) {
    ++stats_.invalid;
    stats_.last_error = "sim: the first trajectory must start a spline (reset)";
    return Status::invalid(stats_.last_error);
  }
  last_trajectory_seq_ = seq;
  executed_.commit(t.value().order, t.value().dt_s, t.value().reset, t.value().reset_start_time_s,
                   t.value().committed_m, vehicle_->timeS());
  ++stats_.trajectories;
  return Status::ok();
}

}  // namespace scrollgrid::services
