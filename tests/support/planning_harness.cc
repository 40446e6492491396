#include "support/planning_harness.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "scrollgrid/base/check.h"
#include "scrollgrid/planning/committed_trajectory.h"
#include "scrollgrid/planning/ewok_planner.h"

namespace scrollgrid::test {
namespace {

constexpr double kClearanceStepS = 0.01;
constexpr double kStuckTimeS = 5.0;
constexpr double kRestSpeedMS = 0.05;

double timeoutOf(const FlightParams& p) {
  return p.timeout_s > 0.0 ? p.timeout_s : 3.0 * (p.goal_m - p.start_m).norm() / p.speed_m_s + 10.0;
}

// Runs the closed loop: field_for(state) gives the field of each tick, truth judges collisions; calls
// before_tick(planner, state, map_centre) before every tick.
template <class FieldFor, class BeforeTick>
FlightResult runFlight(planning::Planner& planner, FieldFor&& field_for, const planning::DistanceField& truth,
                       const FlightParams& params, int max_ticks, BeforeTick&& before_tick) {
  FlightResult out;
  const double t0 = 0.0;
  const planning::LineReference reference =
      planning::LineReference::create(params.start_m, params.goal_m, params.speed_m_s,
                                      params.reference_start_s)
          .value();
  const double timeout = timeoutOf(params);
  planning::CommittedTrajectory executed;
  double rest_since = -1.0;
  planning::VehicleState state{t0, params.start_m, Eigen::Vector3d::Zero()};
  for (int n = 0; max_ticks < 0 || n < max_ticks; ++n) {
    const double t = t0 + n * 0.5;
    if (n > 0) {
      const planning::CommittedTrajectory::Sample s = executed.sample(t);
      state = planning::VehicleState{t, s.position_m, s.velocity_m_s};
    }
    const planning::DistanceField& field = field_for(state);
    before_tick(planner, state, state.position_m);
    Result<planning::TickReport> r = planner.tick(state, field, reference);
    SCROLLGRID_CHECK(r.isOk(), r.status().message().c_str());
    planning::TickReport& rep = r.value();
    ++out.ticks;
    out.tick_times_s.push_back(rep.solve_time_s);
    ++out.fallbacks[static_cast<int>(rep.fallback)];
    if (rep.reset) {
      ++out.resets;
      if (n > 0) break;  // perfect tracking never diverges; a reset would break the flown spline
    }
    executed.commit(rep, t);
    if (params.keep_reports) out.reports.push_back(rep);
    // The vehicle flies [t, t + dt] on the committed spline.
    const planning::UniformBspline& spline = executed.spline();
    const double dt = spline.dtS();
    const double clearance = planning::minClearanceM(spline, truth, t, t + dt, kClearanceStepS);
    out.min_true_clearance_m = std::min(out.min_true_clearance_m, clearance);
    if (clearance < params.robot_radius_m) {
      out.collided = true;
      out.flight_time_s = t + dt;
      break;
    }
    const Eigen::Vector3d p_end = spline.evaluate(t + dt);
    if ((p_end - params.goal_m).norm() <= params.goal_tolerance_m) {
      out.reached = true;
      out.flight_time_s = t + dt;
      break;
    }
    if (spline.evaluate(t + dt, 1).norm() < kRestSpeedMS && t > 1.0) {
      if (rest_since < 0.0) rest_since = t + dt;
      if (t + dt - rest_since >= kStuckTimeS) {
        out.stuck = true;
        out.flight_time_s = t + dt;
        break;
      }
    } else {
      rest_since = -1.0;
    }
    if (t + dt >= timeout) {
      out.flight_time_s = t + dt;
      break;
    }
  }
  if (!executed.empty()) out.executed = executed.spline();
  out.metrics =
      planning::computeMetrics(out.executed, t0, std::max(t0, out.flight_time_s), &truth, kClearanceStepS);
  return out;
}

// A field seen as fresh at every tick: forwards to another field, stamped with the tick's time.
class RestampedField final : public planning::DistanceField {
 public:
  explicit RestampedField(const planning::DistanceField& field) : field_(&field) {}
  const planning::DistanceField& operator()(const planning::VehicleState& s) {
    stamp_s_ = s.time_s;
    return *this;
  }
  double distanceAt(const Eigen::Vector3d& p_m, Eigen::Vector3d* gradient) const override {
    return field_->distanceAt(p_m, gradient);
  }
  void distancesAt(std::span<const Eigen::Vector3d> points_m, std::span<double> distances_m,
                   std::span<Eigen::Vector3d> gradients) const override {
    field_->distancesAt(points_m, distances_m, gradients);
  }
  double seenFreeDistanceM(const Eigen::Vector3d& p_m, double radius_m,
                           const FreeAnyway& free_anyway) const override {
    return field_->seenFreeDistanceM(p_m, radius_m, free_anyway);
  }
  double truncationM() const override { return field_->truncationM(); }
  double stampS() const override { return stamp_s_; }

 private:
  const planning::DistanceField* field_;
  double stamp_s_ = 0.0;
};

// The planner's view of an analytic map: windowed around the vehicle, stamped with the tick's time.
struct WindowedView {
  MapView view;
  Eigen::Vector3d half_extent_m;
  const planning::DistanceField& operator()(const planning::VehicleState& s) {
    view.setWindow(s.position_m, half_extent_m);
    view.setStampS(s.time_s);
    return view;
  }
};

}  // namespace

FlightResult fly(planning::Planner& planner, const AnalyticField& map, const FlightParams& params) {
  SCROLLGRID_CHECK(!planner.initialised(), "fly: the planner must be fresh");
  const AnalyticField truth = map.withTruncation(std::numeric_limits<double>::infinity(), true);
  return runFlight(planner, WindowedView{MapView(map), params.map_half_extent_m}, truth, params, -1,
                   [](planning::Planner&, const planning::VehicleState&, const Eigen::Vector3d&) {});
}

std::vector<TickSnapshot> recordTicks(const planning::Planner& fresh_planner, const AnalyticField& map,
                                      const FlightParams& params, int max_ticks) {
  std::vector<TickSnapshot> out;
  std::unique_ptr<planning::Planner> planner = fresh_planner.clone();
  const AnalyticField truth = map.withTruncation(std::numeric_limits<double>::infinity(), true);
  (void)runFlight(*planner, WindowedView{MapView(map), params.map_half_extent_m}, truth, params, max_ticks,
                  [&](planning::Planner& p, const planning::VehicleState& s, const Eigen::Vector3d& c) {
                    out.push_back(TickSnapshot{p.clone(), s, c});
                  });
  return out;
}

std::vector<TickSnapshot> recordTicks(const planning::Planner& fresh_planner,
                                      const planning::DistanceField& field, const FlightParams& params,
                                      int max_ticks) {
  std::vector<TickSnapshot> out;
  std::unique_ptr<planning::Planner> planner = fresh_planner.clone();
  (void)runFlight(*planner, RestampedField(field), field, params, max_ticks,
                  [&](planning::Planner& p, const planning::VehicleState& s, const Eigen::Vector3d& c) {
                    out.push_back(TickSnapshot{p.clone(), s, c});
                  });
  return out;
}

planning::GuidedOptions deterministicGuided() {
  planning::GuidedOptions o;
  o.time_budget_s = 1.0;
  return o;
}

std::unique_ptr<planning::Planner> makePlanner(bool guided) {
  if (guided) {
    return std::make_unique<planning::GuidedPlanner>(
        planning::GuidedPlanner::create(deterministicGuided()).value());
  }
  return std::make_unique<planning::EwokPlanner>(planning::EwokPlanner::create().value());
}

}  // namespace scrollgrid::test
