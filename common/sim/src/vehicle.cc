#include "scrollgrid/sim/vehicle.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace scrollgrid::sim {
namespace {

constexpr int kStateSize = 13 + Multirotor::kMaxRotors;  // p, v, q (w x y z), omega, rotor thrusts
using StateVec = Eigen::Matrix<double, kStateSize, 1>;

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

bool positiveFinite(const Eigen::Vector3d& v) { return v.allFinite() && (v.array() > 0.0).all(); }

}  // namespace

Eigen::Isometry3d Odometry::worldTBody() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = orientation.toRotationMatrix();
  t.translation() = position_m;
  return t;
}

double Odometry::yawRad() const {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

double Odometry::tiltRad() const {
  const Eigen::Matrix3d r = orientation.toRotationMatrix();
  return std::acos(std::clamp(r(2, 2), -1.0, 1.0));
}

Status MultirotorParams::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(mass_kg) && mass_kg > 0.0))
    why << "mass_kg must be positive";
  else if (!positiveFinite(inertia_kg_m2))
    why << "inertia_kg_m2 must be positive";
  else if (!(std::isfinite(arm_length_m) && arm_length_m > 0.0))
    why << "arm_length_m must be positive";
  else if (num_rotors < 4 || num_rotors > Multirotor::kMaxRotors || num_rotors % 2 != 0)
    why << "num_rotors must be 4, 6 or 8, got " << num_rotors;
  else if (!(std::isfinite(max_rotor_thrust_n) && max_rotor_thrust_n > 0.0))
    why << "max_rotor_thrust_n must be positive";
  else if (!(maxThrustN() > mass_kg * gravity_m_s2))
    why << "the rotors cannot lift the vehicle";
  else if (!(std::isfinite(moment_constant_m) && moment_constant_m > 0.0))
    why << "moment_constant_m must be positive";
  else if (!(motor_time_constant_up_s >= 0.0 && motor_time_constant_down_s >= 0.0))
    why << "motor time constants must be >= 0";
  else if (!(std::isfinite(rotor_drag_n_s_m) && rotor_drag_n_s_m >= 0.0))
    why << "rotor_drag_n_s_m must be >= 0";
  else if (!(std::isfinite(gravity_m_s2) && gravity_m_s2 > 0.0))
    why << "gravity_m_s2 must be positive";
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("multirotor params: " + s);
}

Status LeeGains::validate() const {
  if (!(positiveFinite(position_n_m) && positiveFinite(velocity_n_s_m) && positiveFinite(attitude_n_m_rad) &&
        positiveFinite(angular_rate_n_m_s_rad))) {
    return Status::invalid("lee gains: every gain must be positive and finite");
  }
  return Status::ok();
}

Status VehicleSimParams::validate() const {
  if (!(std::isfinite(physics_step_s) && physics_step_s > 0.0 && physics_step_s <= 0.01))
    return Status::invalid("vehicle sim: physics_step_s must be in (0, 0.01]");
  if (!(std::isfinite(control_period_s) && control_period_s >= physics_step_s && control_period_s <= 0.1))
    return Status::invalid("vehicle sim: control_period_s must be in [physics_step_s, 0.1]");
  return Status::ok();
}

Wrench LeeController::compute(const Odometry& odom, const ReferenceState& ref) const {
  const Eigen::Matrix3d r = odom.orientation.toRotationMatrix();
  const Eigen::Vector3d e3 = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e_p = odom.position_m - ref.position_m;
  const Eigen::Vector3d e_v = odom.velocity_m_s - ref.velocity_m_s;
  // Desired force: PD on position and velocity plus the feedforward acceleration and gravity.
  const Eigen::Vector3d force = -gains_.position_n_m.cwiseProduct(e_p) -
                                gains_.velocity_n_s_m.cwiseProduct(e_v) +
                                vehicle_.mass_kg * (ref.acceleration_m_s2 + vehicle_.gravity_m_s2 * e3);
  Wrench w;
  w.thrust_n = force.dot(r.col(2));
  // Desired attitude: body z along the force, body x as close to the reference yaw as that allows.
  const Eigen::Vector3d b3d = force.norm() > 1e-9 ? Eigen::Vector3d(force.normalized()) : e3;
  const Eigen::Vector3d b1c(std::cos(ref.yaw_rad), std::sin(ref.yaw_rad), 0.0);
  Eigen::Vector3d b2d = b3d.cross(b1c);
  if (b2d.norm() < 1e-6)
    b2d = b3d.cross(r.col(0));  // force along the yaw direction: keep the current heading
  b2d.normalize();
  Eigen::Matrix3d rd;
  rd.col(0) = b2d.cross(b3d);
  rd.col(1) = b2d;
  rd.col(2) = b3d;
  const Eigen::Vector3d e_r = 0.5 * vee(rd.transpose() * r - r.transpose() * rd);
  const Eigen::Vector3d omega_d(0.0, 0.0, ref.yaw_rate_rad_s);  // desired body rate: the yaw rate only
  const Eigen::Vector3d e_w = odom.angular_velocity_rad_s - r.transpose() * rd * omega_d;
  const Eigen::Vector3d& w_b = odom.angular_velocity_rad_s;
  w.moment_n_m = -gains_.attitude_n_m_rad.cwiseProduct(e_r) -
                 gains_.angular_rate_n_m_s_rad.cwiseProduct(e_w) +
                 w_b.cross(vehicle_.inertia_kg_m2.cwiseProduct(w_b));
  return w;
}

Result<Multirotor> Multirotor::create(const MultirotorParams& vehicle, const LeeGains& gains,
                                      const VehicleSimParams& sim, const Odometry& initial) {
  if (Status s = vehicle.validate(); !s) return s;
  if (Status s = gains.validate(); !s) return s;
  if (Status s = sim.validate(); !s) return s;
  if (!(std::isfinite(initial.time_s) && initial.position_m.allFinite() && initial.velocity_m_s.allFinite() &&
        initial.orientation.coeffs().allFinite() && initial.orientation.norm() > 0.5 &&
        initial.angular_velocity_rad_s.allFinite())) {
    return Status::invalid("multirotor: the initial odometry must be finite with a unit quaternion");
  }
  return Multirotor(vehicle, gains, sim, initial);
}

Odometry Multirotor::hoverAt(const Eigen::Vector3d& position_m, double yaw_rad, double time_s) {
  Odometry o;
  o.time_s = time_s;
  o.position_m = position_m;
  o.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  return o;
}

Multirotor::Multirotor(const MultirotorParams& vehicle, const LeeGains& gains, const VehicleSimParams& sim,
                       const Odometry& initial)
    : vehicle_(vehicle), controller_(vehicle, gains), sim_(sim), t0_s_(initial.time_s), odom_(initial) {
  odom_.orientation.normalize();
  control_every_ = std::max(1, static_cast<int>(std::lround(sim.control_period_s / sim.physics_step_s)));
  const int n = vehicle.num_rotors;
  allocation_.resize(4, n);
  for (int i = 0; i < n; ++i) {
    const double angle = M_PI / n + 2.0 * M_PI * i / n;  // 30, 90, ... deg for six rotors
    const double spin = (i % 2 == 0) ? 1.0 : -1.0;
    allocation_.col(i) << 1.0, vehicle.arm_length_m * std::sin(angle),
        -vehicle.arm_length_m * std::cos(angle), spin * vehicle.moment_constant_m;
  }
  const Eigen::Matrix4d aat = allocation_ * allocation_.transpose();
  allocation_inv_ = allocation_.transpose() * aat.inverse();
  const double hover = vehicle.mass_kg * vehicle.gravity_m_s2 / n;
  rotor_thrust_n_.fill(0.0);
  rotor_cmd_n_.fill(0.0);
  for (int i = 0; i < n; ++i) rotor_thrust_n_[i] = rotor_cmd_n_[i] = hover;
  commanded_.thrust_n = hover * n;
}

Wrench Multirotor::actualWrench() const {
  const int n = vehicle_.num_rotors;
  Eigen::VectorXd f(n);
  for (int i = 0; i < n; ++i) f[i] = rotor_thrust_n_[i];
  const Eigen::Vector4d w = allocation_ * f;
  return {w[0], w.tail<3>()};
}

void Multirotor::command(const ReferenceState& ref) {
  commanded_ = controller_.compute(odom_, ref);
  Eigen::Vector4d w;
  w << commanded_.thrust_n, commanded_.moment_n_m;
  const Eigen::VectorXd f = allocation_inv_ * w;
  // Each rotor between off and full thrust; the wrench the rotors can give may then differ from the command.
  for (int i = 0; i < vehicle_.num_rotors; ++i)
    rotor_cmd_n_[i] = std::clamp(f[i], 0.0, vehicle_.max_rotor_thrust_n);
}

void Multirotor::step() {
  const int n = vehicle_.num_rotors;
  const double dt = sim_.physics_step_s;
  const MultirotorParams& vp = vehicle_;
  auto deriv = [&](const StateVec& x) {
    StateVec dx = StateVec::Zero();
    const Eigen::Quaterniond q(x[6], x[7], x[8], x[9]);
    const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
    const Eigen::Vector3d v = x.segment<3>(3);
    const Eigen::Vector3d w = x.segment<3>(10);
    Eigen::VectorXd f(n);
    for (int i = 0; i < n; ++i) f[i] = x[13 + i];
    const Eigen::Vector4d wrench = allocation_ * f;
    const Eigen::Vector3d b3 = r.col(2);
    const Eigen::Vector3d drag = -vp.rotor_drag_n_s_m * (v - v.dot(b3) * b3);
    dx.segment<3>(0) = v;
    dx.segment<3>(3) = (b3 * wrench[0] + drag) / vp.mass_kg - vp.gravity_m_s2 * Eigen::Vector3d::UnitZ();
    const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0.0, w.x(), w.y(), w.z());
    dx[6] = 0.5 * qd.w(), dx[7] = 0.5 * qd.x(), dx[8] = 0.5 * qd.y(), dx[9] = 0.5 * qd.z();
    const Eigen::Vector3d jw = vp.inertia_kg_m2.cwiseProduct(w);
    dx.segment<3>(10) = (wrench.tail<3>() - w.cross(jw)).cwiseQuotient(vp.inertia_kg_m2);
    for (int i = 0; i < n; ++i) {
      const double err = rotor_cmd_n_[i] - x[13 + i];
      const double tau = err > 0.0 ? vp.motor_time_constant_up_s : vp.motor_time_constant_down_s;
      // A zero time constant is an ideal motor: reach the command within one step.
      dx[13 + i] = err / std::max(tau, dt);
    }
    return dx;
  };
  StateVec x = StateVec::Zero();
  x.segment<3>(0) = odom_.position_m;
  x.segment<3>(3) = odom_.velocity_m_s;
  x[6] = odom_.orientation.w(), x[7] = odom_.orientation.x(), x[8] = odom_.orientation.y(),
  x[9] = odom_.orientation.z();
  x.segment<3>(10) = odom_.angular_velocity_rad_s;
  for (int i = 0; i < n; ++i) x[13 + i] = rotor_thrust_n_[i];
  const StateVec k1 = deriv(x);
  const StateVec k2 = deriv(x + 0.5 * dt * k1);
  const StateVec k3 = deriv(x + 0.5 * dt * k2);
  const StateVec k4 = deriv(x + dt * k3);
  x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  ++steps_;
  odom_.time_s = t0_s_ + steps_ * dt;
  odom_.position_m = x.segment<3>(0);
  odom_.velocity_m_s = x.segment<3>(3);
  odom_.orientation = Eigen::Quaterniond(x[6], x[7], x[8], x[9]).normalized();
  odom_.angular_velocity_rad_s = x.segment<3>(10);
  for (int i = 0; i < n; ++i) rotor_thrust_n_[i] = std::clamp(x[13 + i], 0.0, vp.max_rotor_thrust_n);
}

void Multirotor::advanceTo(double t_s, const ReferenceTrajectory& reference) {
  const double dt = sim_.physics_step_s;
  while (t0_s_ + (steps_ + 1) * dt <= t_s + 1e-9) {
    if (steps_ % control_every_ == 0) command(reference(odom_.time_s));
    step();
  }
}

}  // namespace scrollgrid::sim
