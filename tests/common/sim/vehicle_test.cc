// The firefly rigid body with the Lee controller: hover, step response, tracking, limits.

#include "scrollgrid/sim/vehicle.h"

#include <cmath>

#include <gtest/gtest.h>

namespace scrollgrid::sim {
namespace {

Multirotor makeVehicle(const Odometry& start, const MultirotorParams& params = {}) {
  Result<Multirotor> made = Multirotor::create(params, LeeGains{}, VehicleSimParams{}, start);
  SCROLLGRID_CHECK(made.isOk(), made.status().message().c_str());
  return std::move(made).value();
}

ReferenceTrajectory holdAt(const Eigen::Vector3d& p, double yaw = 0.0) {
  return [p, yaw](double) {
    ReferenceState r;
    r.position_m = p;
    r.yaw_rad = yaw;
    return r;
  };
}

// A circle of radius r at speed v and height z, heading along the tangent.
ReferenceTrajectory circle(double r, double v, double z) {
  return [=](double t) {
    const double w = v / r;
    ReferenceState s;
    s.position_m = {r * std::cos(w * t), r * std::sin(w * t), z};
    s.velocity_m_s = {-r * w * std::sin(w * t), r * w * std::cos(w * t), 0.0};
    s.acceleration_m_s2 = {-r * w * w * std::cos(w * t), -r * w * w * std::sin(w * t), 0.0};
    s.yaw_rad = w * t + M_PI / 2;
    s.yaw_rate_rad_s = w;
    return s;
  };
}

TEST(Multirotor, HoversInPlace) {
  const Eigen::Vector3d p(1.0, -2.0, 1.0);
  Multirotor sut = makeVehicle(Multirotor::hoverAt(p, 0.3));
  sut.advanceTo(20.0, holdAt(p, 0.3));
  const Odometry& o = sut.odometry();
  EXPECT_NEAR(o.time_s, 20.0, 1e-9);
  EXPECT_LT((o.position_m - p).norm(), 1e-9);
  EXPECT_LT(o.velocity_m_s.norm(), 1e-9);
  EXPECT_LT(o.tiltRad(), 1e-9);
  EXPECT_NEAR(o.yawRad(), 0.3, 1e-9);
  EXPECT_NEAR(sut.actualWrench().thrust_n, 1.568 * 9.81, 1e-6);
}

TEST(Multirotor, OneMetreStepSettlesWithoutOvershootWithinLimits) {
  Multirotor sut = makeVehicle(Multirotor::hoverAt({0, 0, 2}, 0.0));
  const Eigen::Vector3d goal(1.0, 0.0, 2.0);
  double overshoot = 0.0, max_tilt = 0.0, settled_at = 0.0, max_dz = 0.0;
  for (int k = 1; k <= 800; ++k) {
    sut.advanceTo(0.01 * k, holdAt(goal));
    const Odometry& o = sut.odometry();
    overshoot = std::max(overshoot, o.position_m.x() - 1.0);
    max_tilt = std::max(max_tilt, o.tiltRad());
    max_dz = std::max(max_dz, std::abs(o.position_m.z() - 2.0));
    const double thrust = sut.actualWrench().thrust_n;
    ASSERT_GE(thrust, 0.0);
    ASSERT_LE(thrust, 36.0 + 1e-9);
    if ((o.position_m - goal).norm() > 0.05) settled_at = o.time_s;
  }
  EXPECT_LT(overshoot, 0.02);
  EXPECT_LT(settled_at, 2.0);                // within 5 cm after 1.5 s
  EXPECT_LT(max_tilt, 25.0 * M_PI / 180.0);  // 18.7 deg
  EXPECT_LT(max_dz, 0.03);
  EXPECT_LT((sut.odometry().position_m - goal).norm(), 1e-4);
}

TEST(Multirotor, ClimbStepSettles) {
  Multirotor sut = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  double overshoot = 0.0;
  for (int k = 1; k <= 500; ++k) {
    sut.advanceTo(0.01 * k, holdAt({0, 0, 2}));
    overshoot = std::max(overshoot, sut.odometry().position_m.z() - 2.0);
  }
  EXPECT_LT(overshoot, 0.05);
  EXPECT_LT((sut.odometry().position_m - Eigen::Vector3d(0, 0, 2)).norm(), 1e-3);
}

// Stated error: within 6 cm of a 3 m circle at 1, 2 and 3 m/s once settled (4.5 cm measured at 2 m/s, from
// attitude lag and the uncompensated rotor drag).
TEST(Multirotor, TracksACircleWithinSixCentimetres) {
  for (double v : {1.0, 2.0, 3.0}) {
    const ReferenceTrajectory ref = circle(3.0, v, 1.5);
    Odometry start = Multirotor::hoverAt(ref(0).position_m, ref(0).yaw_rad);
    start.velocity_m_s = ref(0).velocity_m_s;
    Multirotor sut = makeVehicle(start);
    double max_err = 0.0, max_yaw_err = 0.0;
    for (int k = 1; k <= 3000; ++k) {
      sut.advanceTo(0.01 * k, ref);
      if (k < 1000) continue;
      const ReferenceState r = ref(sut.timeS());
      max_err = std::max(max_err, (sut.odometry().position_m - r.position_m).norm());
      max_yaw_err =
          std::max(max_yaw_err, std::abs(std::remainder(sut.odometry().yawRad() - r.yaw_rad, 2 * M_PI)));
    }
    EXPECT_LT(max_err, 0.06) << v << " m/s";
    EXPECT_LT(max_yaw_err, 0.1) << v << " m/s";
  }
}

TEST(Multirotor, TracksAMinimumJerkDashWithinTwentyCentimetres) {
  // 20 m in 6 s (peak 6.25 m/s, 3.6 m/s^2), sampled position, velocity and acceleration.
  const ReferenceTrajectory ref = [](double t) {
    const double T = 6.0, L = 20.0, s = std::clamp(t / T, 0.0, 1.0);
    ReferenceState r;
    r.position_m = {L * (10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5)), 0.0, 1.0};
    if (t < T) {
      r.velocity_m_s.x() = L * (30 * s * s - 60 * std::pow(s, 3) + 30 * std::pow(s, 4)) / T;
      r.acceleration_m_s2.x() = L * (60 * s - 180 * s * s + 120 * std::pow(s, 3)) / (T * T);
    }
    return r;
  };
  Multirotor sut = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  double max_err = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    sut.advanceTo(0.01 * k, ref);
    max_err = std::max(max_err, (sut.odometry().position_m - ref(sut.timeS()).position_m).norm());
  }
  EXPECT_LT(max_err, 0.2);
  EXPECT_LT((sut.odometry().position_m - Eigen::Vector3d(20, 0, 1)).norm(), 1e-3);
}

TEST(Multirotor, ThrustSaturatesAtThirtySixNewtons) {
  Multirotor sut = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  ReferenceState r;
  r.position_m = {0, 0, 1};
  r.acceleration_m_s2 = {0, 0, 30};  // asks for 3 g up
  double max_thrust = 0.0, max_acc = 0.0;
  double vz = 0.0;
  for (int k = 1; k <= 50; ++k) {
    sut.advanceTo(0.01 * k, [&](double) { return r; });
    max_thrust = std::max(max_thrust, sut.actualWrench().thrust_n);
    max_acc = std::max(max_acc, (sut.odometry().velocity_m_s.z() - vz) / 0.01);
    vz = sut.odometry().velocity_m_s.z();
  }
  EXPECT_NEAR(max_thrust, 36.0, 1e-6);
  EXPECT_LE(max_acc, 36.0 / 1.568 - 9.81 + 1e-6);
  EXPECT_GT(max_acc, 36.0 / 1.568 - 9.81 - 0.05);
}

TEST(Multirotor, TurnsToTheReferenceYaw) {
  Multirotor sut = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  sut.advanceTo(10.0, holdAt({0, 0, 1}, 1.2));
  EXPECT_NEAR(sut.odometry().yawRad(), 1.2, 1e-3);
  EXPECT_LT((sut.odometry().position_m - Eigen::Vector3d(0, 0, 1)).norm(), 1e-3);
}

TEST(Multirotor, IsDeterministicAndAdvancesOnTheStepGrid) {
  Multirotor a = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  Multirotor b = makeVehicle(Multirotor::hoverAt({0, 0, 1}, 0.0));
  const ReferenceTrajectory ref = circle(2.0, 1.5, 1.0);
  a.advanceTo(3.0, ref);
  for (int k = 1; k <= 30; ++k) b.advanceTo(0.1 * k, ref);
  EXPECT_EQ(a.odometry().position_m, b.odometry().position_m);
  EXPECT_NEAR(a.timeS(), 3.0, 1e-9);
  a.advanceTo(2.0, ref);  // the past: nothing happens
  EXPECT_NEAR(a.timeS(), 3.0, 1e-9);
}

TEST(Multirotor, RejectsBadParameters) {
  MultirotorParams p;
  p.max_rotor_thrust_n = 2.0;  // 12 N cannot lift 1.568 kg
  EXPECT_FALSE(
      Multirotor::create(p, LeeGains{}, VehicleSimParams{}, Multirotor::hoverAt({0, 0, 1}, 0)).isOk());
  LeeGains g;
  g.attitude_n_m_rad.x() = 0.0;
  EXPECT_FALSE(Multirotor::create({}, g, VehicleSimParams{}, Multirotor::hoverAt({0, 0, 1}, 0)).isOk());
  VehicleSimParams s;
  s.control_period_s = 0.0001;
  EXPECT_FALSE(Multirotor::create({}, LeeGains{}, s, Multirotor::hoverAt({0, 0, 1}, 0)).isOk());
  Odometry bad = Multirotor::hoverAt({0, 0, 1}, 0);
  bad.position_m.x() = std::nan("");
  EXPECT_FALSE(Multirotor::create({}, LeeGains{}, VehicleSimParams{}, bad).isOk());
}

}  // namespace
}  // namespace scrollgrid::sim
