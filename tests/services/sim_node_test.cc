// The simulator service's node (services/sim/sim_node.h) as the controller: trajectory messages carry
// the spline flown from their start on, so that a lost one does not shift what the vehicle flies; with
// yaw_along_velocity the camera turns towards the flight.

#include "sim/sim_node.h"

#include <cmath>

#include <gtest/gtest.h>

#include "chain_checks.h"
#include "scrollgrid/messages/codec.h"

namespace scrollgrid::services {
namespace {

// The same flight twice, once with the trajectory of the tick at 2 s lost: from the next message on the
// controller's spline is the same, and so is the flight.
TEST(SimNode, ALostTrajectoryMessageDoesNotShiftTheSpline) {
  ChainConfig c = smallChain(0.05, 3);
  NodeChain all = NodeChain::create(c).value();
  transport::FaultSpec drop;
  drop.drop = 1.0;
  c.faults["trajectory"] = drop;
  c.faults_from_s = 2.0;  // the tick at frame 40
  c.faults_until_s = 2.01;
  NodeChain lossy = NodeChain::create(c).value();
  double max_apart_m = 0.0;
  while (all.frame() < 20 * 8) {
    const int k = all.frame();
    all.step();
    lossy.step();
    max_apart_m =
        std::max(max_apart_m, (all.sim().state().position_m - lossy.sim().state().position_m).norm());
    if (k < 50 || k % 10 != 0) continue;
    // From the next tick on, the splines are the same.
    SCOPED_TRACE("frame " + std::to_string(k));
    const planning::UniformBspline& a = all.sim().trajectory().spline();
    const planning::UniformBspline& b = lossy.sim().trajectory().spline();
    ASSERT_NEAR(a.startTimeS(), b.startTimeS(), 1e-9);
    ASSERT_EQ(a.numControlPoints(), b.numControlPoints());
    for (int i = 0; i < a.numControlPoints(); ++i)
      ASSERT_LT((a.controlPoint(i) - b.controlPoint(i)).norm(), 1e-6) << i;
  }
  EXPECT_EQ(lossy.report().injected.at("trajectory").dropped, 1u);
  EXPECT_EQ(all.sim().stats().trajectories, lossy.sim().stats().trajectories + 1);
  EXPECT_LT(max_apart_m, 1e-3);
}

// Messages that do not continue the spline start a new one: the first ones lost (no reset arrives), or
// a gap longer than the spline.
TEST(SimNode, AMessageThatDoesNotOverlapStartsANewSpline) {
  SimNode sut = SimNode::create(smallWorld(0.0, 1)).value();
  sut.advanceTo(1.0);
  messages::TrajectoryUpdate u;
  u.planner = "test";
  u.start_time_s = 1.0;
  for (int i = 0; i < 6; ++i)
    u.control_points_m.push_back(sut.mission().start_m + Eigen::Vector3d(0.1 * i, 0, 0));
  msg::Trajectory m;
  messages::fillHeader(m.mutable_header(), messages::toNs(1.0), 5, "world", "planner");
  messages::toProto(u, &m);
  ASSERT_TRUE(sut.onTrajectory(m).isOk());  // no reset: the planner's first messages were lost
  EXPECT_EQ(sut.trajectory().spline().startTimeS(), 1.0);
  u.start_time_s = 1.5;  // overlaps: replaces from point 1 on
  u.control_points_m.push_back(u.control_points_m.back());
  m.mutable_header()->set_seq(6);
  messages::toProto(u, &m);
  ASSERT_TRUE(sut.onTrajectory(m).isOk());
  EXPECT_EQ(sut.trajectory().spline().startTimeS(), 1.0);
  EXPECT_EQ(sut.trajectory().spline().numControlPoints(), 8);
  u.start_time_s = 9.0;  // beyond the spline's last point: a new one
  m.mutable_header()->set_seq(9);
  messages::toProto(u, &m);
  ASSERT_TRUE(sut.onTrajectory(m).isOk());
  EXPECT_EQ(sut.trajectory().spline().startTimeS(), 9.0);
  EXPECT_EQ(sut.trajectory().spline().numControlPoints(), 7);
}

double yawOf(const SimNode& node) {
  const Eigen::Vector3d x = node.state().orientation * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

// A spline flown sideways (+y, 0.5 m/s) while the mission heads along +x: with yaw_along_velocity the
// vehicle turns towards +y at most 0.8 rad/s (flight::VelocityYaw, as the in-process flight); without it
// it keeps the mission's heading.
TEST(SimNode, YawAlongVelocityTurnsTheCameraTowardsTheFlight) {
  for (bool along : {false, true}) {
    SCOPED_TRACE(along);
    SimNodeConfig c = smallWorld(0.0, 1);
    c.yaw_along_velocity = along;
    SimNode sut = SimNode::create(c).value();
    const double heading = sut.mission().headingRad();
    ASSERT_NEAR(std::remainder(heading - M_PI / 2, 2 * M_PI), -M_PI / 2, 0.2);  // the mission heads along +x
    messages::TrajectoryUpdate u;
    u.planner = "test";
    u.reset = true;
    for (int i = 0; i < 30; ++i)
      u.control_points_m.push_back(sut.mission().start_m + Eigen::Vector3d(0, 0.25 * i, 0));
    msg::Trajectory m;
    messages::fillHeader(m.mutable_header(), 0, 1, "world", "planner");
    messages::toProto(u, &m);
    ASSERT_TRUE(sut.onTrajectory(m).isOk());
    for (int k = 1; k <= 120; ++k) {
      sut.advanceTo(k / 20.0);
      const double turned = std::abs(std::remainder(yawOf(sut) - heading, 2 * M_PI));
      if (!along) {
        ASSERT_LT(turned, 0.05) << k;
      } else {
        ASSERT_LT(turned, 0.8 * k / 20.0 + 0.05) << k;  // at most 0.8 rad/s, with the controller's lag
      }
    }
    if (along) {
      EXPECT_LT(std::abs(std::remainder(yawOf(sut) - M_PI / 2, 2 * M_PI)), 0.1);
    }
  }
}

// Hovering (a spline at rest) with the planner's look-at point to +y: the camera turns towards it; without
// the point it keeps the mission's heading.
TEST(SimNode, HoveringCameraTurnsTowardsThePlannersLookAtPoint) {
  for (bool look : {false, true}) {
    SCOPED_TRACE(look);
    SimNodeConfig c = smallWorld(0.0, 1);
    c.yaw_along_velocity = true;
    SimNode sut = SimNode::create(c).value();
    const double heading = sut.mission().headingRad();
    messages::TrajectoryUpdate u;
    u.planner = "test";
    u.reset = true;
    for (int i = 0; i < 8; ++i) u.control_points_m.push_back(sut.mission().start_m);
    if (look) u.look_at_m = sut.mission().start_m + Eigen::Vector3d(0, 5, 0);
    msg::Trajectory m;
    messages::fillHeader(m.mutable_header(), 0, 1, "world", "planner");
    messages::toProto(u, &m);
    ASSERT_TRUE(sut.onTrajectory(m).isOk());
    sut.advanceTo(6.0);
    const double target = look ? M_PI / 2 : heading;
    EXPECT_LT(std::abs(std::remainder(yawOf(sut) - target, 2 * M_PI)), 0.1) << yawOf(sut);
  }
}

}  // namespace
}  // namespace scrollgrid::services
