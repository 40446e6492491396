#include "scrollgrid/flight/flight.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <ostream>
#include <utility>

#include "scrollgrid/edt/edt_field.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/planning/committed_trajectory.h"
#include "scrollgrid/planning/planner_factory.h"
#include "scrollgrid/planning/reference.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/vehicle.h"
#include "scrollgrid/sim/world.h"

namespace scrollgrid::flight {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

GridExtent extentOf(const grid::Geometry& geo, double time_s) {
  GridExtent e;
  e.time_s = time_s;
  for (int l = 0; l < geo.numLevels(); ++l) {
    const double r = geo.cellSizeM(l);
    const grid::Index3& o = geo.offset(l);
    e.lo_m.emplace_back(o.x() * r, o.y() * r);
    e.hi_m.emplace_back((o.x() + geo.dims().x()) * r, (o.y() + geo.dims().y()) * r);
  }
  return e;
}

}  // namespace

sim::ReferenceState controllerReference(const planning::CommittedTrajectory& committed,
                                        const Eigen::Vector3d& hover_m, double yaw_rad, double t_s) {
  sim::ReferenceState ref;
  ref.yaw_rad = yaw_rad;
  ref.position_m = hover_m;
  if (committed.empty()) return ref;
  const planning::CommittedTrajectory::Sample s = committed.sample(t_s);
  ref.position_m = s.position_m;
  ref.velocity_m_s = s.velocity_m_s;
  ref.acceleration_m_s2 = s.acceleration_m_s2;
  return ref;
}

void VelocityYaw::steer(sim::ReferenceState* ref, double t_s) {
  constexpr double kMinSpeedMS = 0.3, kYawRateRadS = 0.8, kMinLookM = 0.5;
  const Eigen::Vector2d v = ref->velocity_m_s.head<2>();
  const double step = kYawRateRadS * std::max(0.0, t_s - time_s_);
  time_s_ = std::max(time_s_, t_s);
  Eigen::Vector2d towards = Eigen::Vector2d::Zero();
  if (v.norm() > kMinSpeedMS) {
    towards = v;
  } else if (look_at_m_) {
    const Eigen::Vector2d to_look = look_at_m_->head<2>() - ref->position_m.head<2>();
    if (to_look.norm() > kMinLookM) towards = to_look;
  }
  if (!towards.isZero()) {
    const double error = std::remainder(std::atan2(towards.y(), towards.x()) - yaw_rad_, 2.0 * M_PI);
    const double turn = std::clamp(error, -step, step);
    yaw_rad_ += turn;
    ref->yaw_rate_rad_s = step > 0.0 ? turn / std::max(1e-9, step) * kYawRateRadS : 0.0;
  }
  ref->yaw_rad = yaw_rad_;
}

void writeTreesCsv(std::ostream& out, const sim::Forest& forest, bool header) {
  if (header) out << "x_m,y_m,trunk_radius_m,crown_base_m,crown_radius_m,height_m,kind,model,yaw_rad,scale\n";
  const std::string_view kind = sim::toString(forest.kind());
  for (const sim::Tree& t : forest.trees()) {
    out << t.position_m.x() << ',' << t.position_m.y() << ',' << t.trunk_radius_m << ',' << t.crown_base_m
        << ',' << t.crown_radius_m << ',' << t.height_m << ',' << kind << ',' << t.shape << ',' << t.yaw_rad
        << ',' << t.scale << '\n';
  }
}

void writeSectionCsv(std::ostream& out, const sim::Forest& forest, double z_m, bool header) {
  if (header) out << "x0_m,y0_m,x1_m,y1_m\n";
  for (const auto& [a, b] : forest.sectionAt(z_m))
    out << a.x() << ',' << a.y() << ',' << b.x() << ',' << b.y() << '\n';
}

Result<sim::Forest> makeForest(const FlightConfig& config) {
  if (!config.world.empty()) return sim::loadWorld(config.world);
  return sim::Forest::generate(config.forest);
}

Status FlightConfig::validate() const {
  if (Result<occupancy::GridSpec> spec = occupancy::parseGridSpec(map); !spec) return spec.status();
  if (Status s = mission.validate(); !s) return s;
  if (Status s = camera.validate(); !s) return s;
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(max_velocity_m_s) || max_velocity_m_s > 20.0) {
    return Status::invalid("flight: max velocity must be in (0, 20] m/s");
  }
  if (!positive(reference_speed_fraction) || reference_speed_fraction > 1.0) {
    return Status::invalid("flight: the reference speed fraction must be in (0, 1]");
  }
  if (!positive(camera_rate_hz) || !positive(plan_rate_hz) || plan_rate_hz > camera_rate_hz) {
    return Status::invalid("flight: rates must be positive, the planning rate at most the camera rate");
  }
  if (!(max_hit_range_m >= 0.0) || !std::isfinite(max_hit_range_m))
    return Status::invalid("flight: the hit range must be >= 0 (0: unlimited) and finite");
  if (!positive(truncation_m)) return Status::invalid("flight: the truncation distance must be positive");
  return Status::ok();
}

Result<FlightResult> fly(const FlightConfig& config, const FlightProgress& progress) {
  if (Status s = config.validate(); !s) return s;
  occupancy::GridSpec spec = occupancy::parseGridSpec(config.map).value();
  spec.options.max_hit_range_m = config.max_hit_range_m;
  spec.options.disparity_min_support = config.disparity_min_support;
  spec.options.hit_guard = config.hit_guard;

  Result<sim::Forest> forest = makeForest(config);
  if (!forest) return forest.status();
  Result<sim::Mission> mission = sim::makeMission(forest.value(), config.mission);
  if (!mission) return mission.status();
  Result<std::unique_ptr<sim::DisparitySource>> camera =
      sim::makeDisparitySource(forest.value(), config.camera);
  if (!camera) return camera.status();
  Result<occupancy::OccupancyGrid> made_grid = occupancy::OccupancyGrid::create(spec.options);
  if (!made_grid) return made_grid.status();
  occupancy::OccupancyGrid& grid = made_grid.value();

  const bool uniform = grid.geometry().numLevels() == 1;
  const EdtMode edt_mode = config.edt_mode == EdtMode::kAuto
                               ? (uniform ? EdtMode::kBatch : EdtMode::kIncremental)
                               : config.edt_mode;
  edt::EdtOptions edt_options;
  edt_options.truncation_m = config.truncation_m;
  edt_options.incremental = edt_mode == EdtMode::kIncremental;
  edt_options.sparse_batch = !uniform;  // the baseline scans every line (REFERENCE.md)
  Result<edt::MultiresEdt> made_edt = edt::MultiresEdt::create(grid.geometry().config(), edt_options);
  if (!made_edt) return made_edt.status();
  edt::MultiresEdt& edt = made_edt.value();
  edt::EdtField field(edt);
  field.setOccupancy(&grid);

  Result<std::unique_ptr<planning::Planner>> planner =
      planning::makePlanner(config.planner, config.max_velocity_m_s, config.deterministic);
  if (!planner) return planner.status();

  const sim::Mission& m = mission.value();
  const double yaw = m.headingRad();
  Result<planning::LineReference> reference = planning::LineReference::create(
      m.start_m, m.goal_m, config.reference_speed_fraction * config.max_velocity_m_s, 0.0);
  if (!reference) return reference.status();
  Result<sim::Multirotor> vehicle =
      sim::Multirotor::create(sim::MultirotorParams{}, sim::LeeGains{}, sim::VehicleSimParams{},
                              sim::Multirotor::hoverAt(m.start_m, yaw));
  if (!vehicle) return vehicle.status();
  sim::RunMonitorParams monitor_params = config.monitor;
  monitor_params.v_max_m_s = config.max_velocity_m_s;
  Result<sim::RunMonitor> monitor = sim::RunMonitor::create(forest.value(), m, monitor_params);
  if (!monitor) return monitor.status();

  FlightResult out;
  out.mission = m;
  planning::CommittedTrajectory executed;
  VelocityYaw yaw_along(yaw);  // config.yaw_along_velocity
  const sim::ReferenceTrajectory follow = [&](double t_s) {
    sim::ReferenceState ref = controllerReference(executed, m.start_m, yaw_along.yawRad(), t_s);
    if (config.yaw_along_velocity) yaw_along.steer(&ref, t_s);
    return ref;
  };
  // A plan waiting for its compute time to pass (delay_plans).
  std::optional<std::pair<double, planning::TickReport>> pending;
  const auto advanceTo = [&](double t_s) {
    if (pending && pending->first <= t_s) {
      vehicle.value().advanceTo(pending->first, follow);
      executed.commit(pending->second, pending->first);
      pending.reset();
    }
    vehicle.value().advanceTo(t_s, follow);
  };

  const double frame_period_s = 1.0 / config.camera_rate_hz;
  const double plan_period_s = 1.0 / config.plan_rate_hz;
  double next_plan_s = 0.0;
  edt::MapDelta delta;
  double sum_scroll = 0, sum_occ = 0, sum_edt = 0, sum_plan = 0, sum_tracking = 0;
  int tracked = 0;
  for (long long k = 0;; ++k) {
    const double t = static_cast<double>(k) * frame_period_s;
    advanceTo(t);
    const sim::Odometry& odom = vehicle.value().odometry();
    out.path_m.push_back(odom.position_m);
    out.tracking_error_m.push_back(std::numeric_limits<double>::quiet_NaN());
    if (!executed.empty()) {
      const double e = (odom.position_m - executed.sample(t).position_m).norm();
      out.tracking_error_m.back() = e;
      sum_tracking += e;
      ++tracked;
      out.max_tracking_error_m = std::max(out.max_tracking_error_m, e);
    }
    if (monitor.value().add(odom) != sim::RunOutcome::kInProgress) break;

    // Camera and mapping.
    const sim::DisparityImage image = camera.value()->render(sim::cameraPoseFromBody(odom.worldTBody()));
    Clock::time_point t0 = Clock::now();
    Result<occupancy::ScrollReport> scrolled = grid.scrollTo(odom.position_m);
    sum_scroll += msSince(t0);
    if (!scrolled) return scrolled.status();
    delta.addScroll(scrolled.value());
    t0 = Clock::now();
    Result<occupancy::UpdateReport> updated = grid.integrateDisparity(image.frame());
    sum_occ += msSince(t0);
    if (!updated) return updated.status();
    delta.addUpdate(updated.value());
    ++out.times.frames;

    if (t + 1e-9 < next_plan_s) continue;
    next_plan_s += plan_period_s;

    // Distance transform and replanning.
    t0 = Clock::now();
    if (edt_mode == EdtMode::kIncremental && edt.initialised()) {
      Result<edt::ChangeMask> mask = edt.update(grid, delta);
      if (!mask) return mask.status();
    } else if (Status s = edt.computeBatch(grid); !s) {
      return s;
    }
    const double edt_ms = msSince(t0);
    sum_edt += edt_ms;
    delta.clear();
    field.setStampS(t);

    const planning::VehicleState state{t, odom.position_m, odom.velocity_m_s};
    t0 = Clock::now();
    Result<planning::TickReport> tick = planner.value()->tick(state, field, reference.value());
    const double plan_ms = msSince(t0);
    sum_plan += plan_ms;
    if (!tick) return tick.status();
    const planning::TickReport& r = tick.value();
    ++out.ticks;
    ++out.times.ticks;
    out.fallback_ticks += r.braking() ? 1 : 0;
    ++out.fallbacks[static_cast<std::size_t>(r.fallback)];
    out.resets += r.reset && out.ticks > 1 ? 1 : 0;
    out.extents.push_back(extentOf(grid.geometry(), t));
    TickRecord rec;
    rec.time_s = t;
    rec.position_m = odom.position_m;
    rec.velocity_m_s = odom.velocity_m_s;
    rec.field_distance_m = field.distanceAt(odom.position_m, nullptr);
    rec.true_clearance_m = forest.value().clearanceM(odom.position_m);
    rec.fallback = r.fallback;
    rec.planned_clearance_m = r.planned_min_clearance_m;
    rec.cost = r.cost;
    rec.evaluations = r.evaluations;
    rec.plan_end_m = r.window.controlPoints().back();
    yaw_along.setLookAt(r.look_at_m);
    out.tick_log.push_back(rec);
    if (config.delay_plans) {
      if (pending)
        executed.commit(pending->second, t);  // a plan slower than a period: the older one lands now
      pending.emplace(t + (edt_ms + plan_ms) * 1e-3, r);
    } else {
      executed.commit(r, t);
    }
    out.run = monitor.value().metrics();
    if (progress) progress(t, out);
  }
  out.run = monitor.value().metrics();
  out.squared_jerk_m2_s5 = executed.squaredJerkM2S5(out.run.outcome_time_s);
  const auto mean = [](double sum, int n) { return n > 0 ? sum / n : 0.0; };
  out.times.scroll_ms = mean(sum_scroll, out.times.frames);
  out.times.occupancy_ms = mean(sum_occ, out.times.frames);
  out.times.edt_ms = mean(sum_edt, out.times.ticks);
  out.times.plan_ms = mean(sum_plan, out.times.ticks);
  out.mean_tracking_error_m = mean(sum_tracking, tracked);
  return out;
}

}  // namespace scrollgrid::flight
