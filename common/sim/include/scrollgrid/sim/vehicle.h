#pragma once
// The simulated vehicle: a rigid-body hexacopter with the RotorS "firefly" parameters (mass, inertia, rotor
// layout, per-rotor thrust limit, first-order motors, rotor drag) flown by a Lee-style geometric position
// controller (Lee, Leok, McClamroch 2010) with the RotorS gains, tracking position, velocity, acceleration
// and yaw sampled from a reference trajectory, as the baseline's controller tracks the planner's spline.
// docs/SIMULATOR.md says what is modelled and what is not.

#include <array>
#include <functional>

#include <Eigen/Geometry>

#include "scrollgrid/base/status.h"

namespace scrollgrid::sim {

// What the controller is asked to follow at one instant (world ENU).
struct ReferenceState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_m_s2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
};
// The reference as a function of time: the planner's spline plugs in here.
using ReferenceTrajectory = std::function<ReferenceState(double t_s)>;

// Ground-truth odometry: world ENU position and velocity, world_R_body (body FLU) and body angular rate.
struct Odometry {
  double time_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity_rad_s = Eigen::Vector3d::Zero();

  Eigen::Isometry3d worldTBody() const;
  double yawRad() const;
  double tiltRad() const;  // angle between body z and world z
};

// RotorS firefly (REFERENCE.md; rotor layout, motor and drag constants from its model description).
struct MultirotorParams {
  double mass_kg = 1.568;
  Eigen::Vector3d inertia_kg_m2{0.0348, 0.0459, 0.0977};  // diagonal
  double arm_length_m = 0.215;
  int num_rotors = 6;                // evenly spaced, the first at 30 deg, alternating spin
  double max_rotor_thrust_n = 6.0;   // 6 x 6 N = 36 N, thrust-to-weight 2.3
  double moment_constant_m = 0.016;  // yaw reaction torque per newton of rotor thrust
  double motor_time_constant_up_s = 0.0125;
  double motor_time_constant_down_s = 0.025;
  // Rotor drag: a force against the velocity component in the rotor plane, the sum over rotors of RotorS's
  // 8.06e-5 N s / (m rad) times the hover rotor speed (~545 rad/s). 0 disables it.
  double rotor_drag_n_s_m = 0.26;
  double gravity_m_s2 = 9.81;
  Status validate() const;
  double maxThrustN() const { return num_rotors * max_rotor_thrust_n; }
};

// RotorS Lee position controller gains for the firefly: force per metre and per metre per second, moment per
// radian (attitude error) and per radian per second (rate error).
struct LeeGains {
  Eigen::Vector3d position_n_m{6.0, 6.0, 6.0};
  Eigen::Vector3d velocity_n_s_m{4.7, 4.7, 4.7};
  Eigen::Vector3d attitude_n_m_rad{3.0, 3.0, 0.15};
  Eigen::Vector3d angular_rate_n_m_s_rad{0.52, 0.52, 0.18};
  Status validate() const;
};

struct Wrench {
  double thrust_n = 0.0;                                 // along body z
  Eigen::Vector3d moment_n_m = Eigen::Vector3d::Zero();  // body frame
};

// The geometric controller: the wrench that tracks `ref` from the state `odom`.
class LeeController {
 public:
  LeeController(const MultirotorParams& vehicle, const LeeGains& gains) : vehicle_(vehicle), gains_(gains) {}
  Wrench compute(const Odometry& odom, const ReferenceState& ref) const;

 private:
  MultirotorParams vehicle_;
  LeeGains gains_;
};

struct VehicleSimParams {
  double physics_step_s = 0.001;   // RK4 step of the rigid body and motors
  double control_period_s = 0.01;  // the controller runs at 100 Hz on ground-truth odometry (RotorS's rate)
  Status validate() const;
};

class Multirotor {
 public:
  static constexpr int kMaxRotors = 8;

  static Result<Multirotor> create(const MultirotorParams& vehicle, const LeeGains& gains,
                                   const VehicleSimParams& sim, const Odometry& initial);
  // Hovering at rest at position_m with yaw_rad, the motors spun up to hover thrust.
  static Odometry hoverAt(const Eigen::Vector3d& position_m, double yaw_rad, double time_s = 0.0);

  // Advances to t_s (no-op if already there), sampling `reference` at each control instant and holding
  // the command in between.
  void advanceTo(double t_s, const ReferenceTrajectory& reference);
  const Odometry& odometry() const { return odom_; }
  double timeS() const { return odom_.time_s; }
  const Wrench& commandedWrench() const { return commanded_; }  // what the controller asked for
  Wrench actualWrench() const;                                  // what the rotors deliver now
  const MultirotorParams& params() const { return vehicle_; }

 private:
  Multirotor(const MultirotorParams& vehicle, const LeeGains& gains, const VehicleSimParams& sim,
             const Odometry& initial);
  void command(const ReferenceState& ref);
  void step();

  MultirotorParams vehicle_;
  LeeController controller_;
  VehicleSimParams sim_;
  int control_every_ = 10;
  long long steps_ = 0;
  double t0_s_ = 0.0;
  Odometry odom_;
  std::array<double, kMaxRotors> rotor_thrust_n_{};      // current, per rotor
  std::array<double, kMaxRotors> rotor_cmd_n_{};         // commanded, per rotor
  Eigen::Matrix<double, 4, Eigen::Dynamic> allocation_;  // rotor thrusts -> (thrust, moment)
  Eigen::Matrix<double, Eigen::Dynamic, 4> allocation_inv_;
  Wrench commanded_;
};

}  // namespace scrollgrid::sim
