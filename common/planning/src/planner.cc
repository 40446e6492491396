#include "scrollgrid/planning/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "scrollgrid/base/check.h"
#include "scrollgrid/planning/window_fit.h"

namespace scrollgrid::planning {
namespace {

double lowest(const std::vector<double>& d) { return *std::min_element(d.begin(), d.end()); }

}  // namespace

const char* fallbackReasonName(FallbackReason reason) {
  switch (reason) {
    case FallbackReason::kNone:
      return "none";
    case FallbackReason::kStaleField:
      return "stale_field";
    case FallbackReason::kOptimizerFailed:
      return "optimizer_failed";
    case FallbackReason::kCollision:
      return "collision";
    case FallbackReason::kInvalidState:
      return "invalid_state";
    case FallbackReason::kDynamicLimits:
      return "dynamic_limits";
    case FallbackReason::kUnsafeStop:
      return "unsafe_stop";
  }
  return "unknown";
}

Status PlannerOptions::validate() const {
  if (order < 2 || order > kMaxSplineOrder) return Status::invalid("order must be in [2, 12]");
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return Status::invalid("dt_s must be > 0");
  if (num_fixed < order) return Status::invalid("num_fixed must be >= order (segment 0 all fixed)");
  if (num_control_points <= num_fixed) return Status::invalid("num_control_points must exceed num_fixed");
  if (Status s = cost.validate(); !s) return s;
  if (Status s = optimizer.validate(); !s) return s;
  if (!(limit_tolerance == 0.0 || limit_tolerance >= 1.0) || !std::isfinite(limit_tolerance))
    return Status::invalid("limit_tolerance must be 0 (no check) or >= 1");
  if (!(max_field_age_s >= 0.0)) return Status::invalid("max_field_age_s must be >= 0");
  if (!(min_clearance_m >= 0.0) || !std::isfinite(min_clearance_m))
    return Status::invalid("min_clearance_m must be >= 0");
  if (check_samples_per_segment < 1 || check_samples_per_segment > 1000)
    return Status::invalid("check_samples_per_segment must be in [1, 1000]");
  if (!(check_horizon_s >= 0.0) || !std::isfinite(check_horizon_s))
    return Status::invalid("check_horizon_s must be >= 0");
  if (!(ceiling_above_target_m >= 0.0) || !std::isfinite(ceiling_above_target_m))
    return Status::invalid("ceiling_above_target_m must be >= 0");
  if (!(brake_deceleration_m_s2 > 0.0) || !std::isfinite(brake_deceleration_m_s2))
    return Status::invalid("brake_deceleration_m_s2 must be > 0");
  if (!(reset_distance_m > 0.0)) return Status::invalid("reset_distance_m must be > 0");
  if (!(stop_margin_m >= 0.0) || !std::isfinite(stop_margin_m))
    return Status::invalid("stop_margin_m must be >= 0");
  if (!(takeoff_free_radius_m >= 0.0) || !std::isfinite(takeoff_free_radius_m))
    return Status::invalid("takeoff_free_radius_m must be >= 0");
  return Status::ok();
}

RecedingHorizonPlanner::RecedingHorizonPlanner(const PlannerOptions& options)
    : options_(options),
      cost_(WindowCost::create(options.order, options.dt_s, options.num_control_points, options.num_fixed,
                               options.cost)
                .value()),
      window_(options.order, options.dt_s, 0.0, {}) {
  const Status s = options.validate();
  SCROLLGRID_CHECK(s.isOk(), s.message().c_str());
}

Status RecedingHorizonPlanner::setOptimizerOptions(const OptimizerOptions& optimizer) {
  if (Status s = optimizer.validate(); !s) return s;
  options_.optimizer = optimizer;
  return Status::ok();
}

void RecedingHorizonPlanner::initialiseFrom(const VehicleState& state) {
  // Control points on the line of constant velocity through the state: p(t) = position + velocity (t - t0)
  // on segment 0 (at rest: all points at the position, as ewok starts).
  const int k = options_.order;
  const double centre = 0.5 * (k - 2);  // sum_m m B_m(0) for a uniform B-spline of order k
  std::vector<Vector3> pts(options_.num_control_points);
  for (int i = 0; i < options_.num_control_points; ++i) {
    pts[i] = state.position_m + state.velocity_m_s * options_.dt_s * (i - centre);
  }
  window_ = UniformBspline(k, options_.dt_s, state.time_s, std::move(pts));
  if (!initialised_) takeoff_m_ = state.position_m;
  initialised_ = true;
  if (options_.safe_stop) {
    stop_ = restingFreePoints(window_, options_.num_fixed);
    std::copy(stop_.begin(), stop_.end(), window_.controlPoints().begin() + options_.num_fixed);
  }
}

void RecedingHorizonPlanner::commitFirstFree(std::vector<Vector3>* committed) {
  committed->push_back(window_.controlPoint(options_.num_fixed));
  window_.pushBack(window_.controlPoints().back());
  window_.dropFront(1);
}

void RecedingHorizonPlanner::commitSafe(FallbackReason fallback, std::vector<Vector3> plan_stop,
                                        std::vector<Vector3>* committed) {
  const auto free_begin = window_.controlPoints().begin() + options_.num_fixed;
  if (fallback != FallbackReason::kNone) std::copy(stop_.begin(), stop_.end(), free_begin);
  commitFirstFree(committed);
  // On a fallback the window's free points are the rest of the stop (at rest: the appended copy of its
  // last point changes nothing); else the stop checked for the plan, which starts from the same points.
  if (fallback != FallbackReason::kNone) {
    stop_.assign(window_.controlPoints().begin() + options_.num_fixed, window_.controlPoints().end());
  } else {
    stop_ = std::move(plan_stop);
  }
}

UniformBspline RecedingHorizonPlanner::flownOf(const UniformBspline& window, int num_fixed,
                                               const std::vector<Vector3>& stop) {
  std::vector<Vector3> pts(window.controlPoints().begin(), window.controlPoints().begin() + num_fixed);
  pts.insert(pts.end(), stop.begin(), stop.end());
  return UniformBspline(window.order(), window.dtS(), window.startTimeS(), std::move(pts));
}

RecedingHorizonPlanner::StopCheck RecedingHorizonPlanner::checkStop(const UniformBspline& flown,
                                                                    const VehicleState& state,
                                                                    const DistanceField& field) const {
  const double from_s = state.time_s;
  StopCheck out;
  out.clearance_m = std::numeric_limits<double>::infinity();
  bool feasible = true;
  const double t0 = std::clamp(from_s, flown.startTimeS(), flown.endTimeS());
  const double span = flown.endTimeS() - t0;
  const int n =
      std::max(1, static_cast<int>(std::ceil(span / flown.dtS() * options_.check_samples_per_segment)));
  const CostParams& c = options_.cost;
  const double max_accel = options_.limit_tolerance * c.max_acceleration_m_s2;
  const double margin = options_.stop_margin_m;
  constexpr double kStopEscapeToleranceM = 0.02;
  // Unknown space counts as free only within the robot radius of where the vehicle is (it is there) and
  // within the take-off volume.
  const Vector3 here = state.position_m;
  const DistanceField::FreeAnyway free_anyway = [&](const Vector3& q) {
    return (q - here).norm() <= options_.min_clearance_m ||
           (q - takeoff_m_).norm() <= options_.takeoff_free_radius_m;
  };
  // Where the vehicle is, not where flown's checked span starts: a candidate's spline starts at its next
  // point, up to a knot ahead, and a start that close to an obstacle would excuse the whole stop.
  const double start_clearance = field.seenFreeDistanceM(here, margin, free_anyway);
  for (int i = 0; i <= n; ++i) {
    const double t = t0 + span * i / n;
    const Vector3 p = flown.evaluate(t);
    const double d = field.seenFreeDistanceM(p, margin, free_anyway);
    out.clearance_m = std::isnan(d) ? -std::numeric_limits<double>::infinity() : std::min(out.clearance_m, d);
    if (max_accel > 0.0) feasible = feasible && flown.evaluate(t, 2).norm() <= max_accel;
  }
  // A vehicle already inside the margin (a disturbance, or an obstacle mapped late) may move on along a
  // stop that never comes closer than where it starts: otherwise it could never leave.
  const double required =
      start_clearance > 0.0 ? std::min(margin, start_clearance - kStopEscapeToleranceM) : margin;
  out.clear = feasible && out.clearance_m >= required;
  return out;
}

bool RecedingHorizonPlanner::planStopIsClear(const std::vector<Vector3>& pts, const VehicleState& state,
                                             const DistanceField& field, std::vector<Vector3>* stop) const {
  UniformBspline next = window_;
  next.controlPoints() = pts;
  next.pushBack(next.controlPoints().back());
  next.dropFront(1);
  std::vector<Vector3> resting = restingFreePoints(next, options_.num_fixed);
  const bool clear = checkStop(flownOf(next, options_.num_fixed, resting), state, field).clear;
  if (stop != nullptr) *stop = std::move(resting);
  return clear;
}

bool RecedingHorizonPlanner::fieldIsStale(const DistanceField& field, double time_s) const {
  const double stamp = field.stampS();
  if (std::isnan(stamp)) return !options_.accept_unstamped_field;
  return std::abs(time_s - stamp) > options_.max_field_age_s;
}

ReferenceSample RecedingHorizonPlanner::endpointTarget(const GlobalReference& reference,
                                                       EndpointTiming timing) const {
  const double t_end = window_.endTimeS();
  if (timing == EndpointTiming::kTime) return reference.sample(t_end);
  const double t1 = firstFreeSegmentStartS();
  const double tc = reference.closestTimeS(window_.evaluate(t1));
  return reference.sample(tc + (t_end - t1));
}

std::vector<double> RecedingHorizonPlanner::currentFree() const {
  std::vector<double> x(cost_.numVariables());
  const auto& pts = window_.controlPoints();
  WindowCost::packFree(std::span<const Vector3>(pts.data() + options_.num_fixed, cost_.numFree()), x.data());
  return x;
}

Status RecedingHorizonPlanner::setMaxVelocity(double max_velocity_m_s) {
  if (!(max_velocity_m_s > 0.0) || !std::isfinite(max_velocity_m_s))
    return Status::invalid("planner: the maximum velocity must be positive and finite");
  options_.cost.max_velocity_m_s = max_velocity_m_s;
  cost_.setMaxVelocity(max_velocity_m_s);
  return Status::ok();
}

Status RecedingHorizonPlanner::setLimitTolerance(double tolerance) {
  PlannerOptions o = options_;
  o.limit_tolerance = tolerance;
  if (Status s = o.validate(); !s) return s;
  options_.limit_tolerance = tolerance;
  return Status::ok();
}

std::vector<Vector3> RecedingHorizonPlanner::checkedSamples(const std::vector<Vector3>& pts,
                                                            int derivative) const {
  const UniformBspline spline(options_.order, options_.dt_s, window_.startTimeS(), pts);
  const int j1 = check_from_start_ ? 0 : options_.num_fixed - options_.order + 1;
  int j_end = spline.numSegments();
  if (options_.check_horizon_s > 0.0) {
    j_end =
        std::min(j_end, j1 + static_cast<int>(std::ceil(options_.check_horizon_s / options_.dt_s - 1e-9)));
  }
  const int s = options_.check_samples_per_segment;
  std::vector<Vector3> samples;
  samples.reserve(static_cast<std::size_t>(j_end - j1) * s + 1);
  for (int j = j1; j < j_end; ++j)
    for (int i = 0; i < s; ++i)
      samples.push_back(spline.evaluateSegment(j, static_cast<double>(i) / s, derivative));
  samples.push_back(spline.evaluateSegment(j_end - 1, 1.0, derivative));
  return samples;
}

bool RecedingHorizonPlanner::brakingIsClear(const DistanceField& field) const {
  std::vector<Vector3> pts = window_.controlPoints();
  const std::vector<Vector3> brake =
      brakingFreePoints(window_, options_.num_fixed, options_.brake_deceleration_m_s2);
  std::copy(brake.begin(), brake.end(), pts.begin() + options_.num_fixed);
  return checkedClearanceM(pts, field) >= options_.min_clearance_m;
}

std::vector<double> RecedingHorizonPlanner::checkedDistancesM(const std::vector<Vector3>& pts,
                                                              const DistanceField& field) const {
  const std::vector<Vector3> samples = checkedSamples(pts, 0);
  std::vector<double> d(samples.size());
  field.distancesAt(samples, d, {});
  return d;
}

double RecedingHorizonPlanner::checkedClearanceM(const std::vector<Vector3>& pts,
                                                 const DistanceField& field) const {
  return judgedClearanceM(checkedDistancesM(pts, field));
}

double RecedingHorizonPlanner::judgedClearanceM(const std::vector<double>& d) const {
  constexpr double kEscapeToleranceM = 0.02;  // interpolation noise of the field along a plan moving away
  if (std::any_of(d.begin(), d.end(), [](double v) { return std::isnan(v); }))
    return -std::numeric_limits<double>::infinity();
  const double least = lowest(d);
  const double m = options_.min_clearance_m;
  // An escape leaves the margin within kEscapeSegments (a start from rest is slow), never coming closer
  // than where it starts, and then stays clear; a plan starting inside an obstacle is no escape.
  constexpr int kEscapeSegments = 3;
  if (d.front() > 0.0 && d.front() < m) {
    const auto out = std::find_if(d.begin(), d.end(), [&](double v) { return v >= m; });
    const bool leaves =
        out != d.end() && out - d.begin() <= kEscapeSegments * options_.check_samples_per_segment;
    const bool receding =
        std::all_of(d.begin(), out, [&](double v) { return v >= d.front() - kEscapeToleranceM; });
    const bool stays = std::all_of(out, d.end(), [&](double v) { return v >= m; });
    if (leaves && receding && stays) return m;
  }
  return least;
}

RecedingHorizonPlanner::PeakDynamics RecedingHorizonPlanner::peakDynamics(
    const std::vector<Vector3>& pts) const {
  PeakDynamics p;
  for (const Vector3& v : checkedSamples(pts, 1)) p.speed_m_s = std::max(p.speed_m_s, v.norm());
  for (const Vector3& a : checkedSamples(pts, 2))
    p.acceleration_m_s2 = std::max(p.acceleration_m_s2, a.norm());
  const double k = options_.limit_tolerance;
  const CostParams& c = options_.cost;
  p.beyond_limits =
      k > 0.0 && ((c.max_velocity_m_s > 0.0 && p.speed_m_s > k * c.max_velocity_m_s) ||
                  (c.max_acceleration_m_s2 > 0.0 && p.acceleration_m_s2 > k * c.max_acceleration_m_s2));
  return p;
}

FallbackReason RecedingHorizonPlanner::optimiseAndJudge(const SolveInput& in, TickReport* out) {
  SolveOutput sol = solve(in);
  out->optimizer_outcome = sol.outcome;
  out->evaluations = sol.evaluations;
  out->candidates = sol.candidates;
  if (sol.outcome == OptimizerOutcome::kFailed || static_cast<int>(sol.x.size()) != cost_.numVariables()) {
    return FallbackReason::kOptimizerFailed;
  }
  std::vector<Vector3> pts = cost_.windowPoints(sol.x.data());
  // The safety checks: clearance, then the dynamic limits.
  const std::vector<double> distances = checkedDistancesM(pts, in.field);
  const double clearance = judgedClearanceM(distances);
  const PeakDynamics peak = peakDynamics(pts);
  out->planned_peak_speed_m_s = peak.speed_m_s;
  const bool beyond_limits = peak.beyond_limits;
  if (clearance < options_.min_clearance_m && options_.brake_on_collision) return FallbackReason::kCollision;
  if (beyond_limits && clearance >= options_.min_clearance_m && brakingIsClear(in.field)) {
    // A clear plan beyond the limits is refused only where braking instead is clear too: a fast swerve
    // around an obstacle is safer than braking into it.
    return FallbackReason::kDynamicLimits;
  }
  out->collision_ignored = clearance < options_.min_clearance_m;
  out->planned_min_clearance_m = lowest(distances);
  window_.controlPoints() = std::move(pts);
  out->cost = sol.cost;
  return FallbackReason::kNone;
}

Result<TickReport> RecedingHorizonPlanner::tick(const VehicleState& state, const DistanceField& field,
                                                const GlobalReference& reference) {
  if (!std::isfinite(state.time_s)) return Status::invalid("tick: state time is not finite");
  const bool state_ok = state.position_m.allFinite() && state.velocity_m_s.allFinite();
  if (!initialised_ && !state_ok) return Status::invalid("tick: cannot start from a non-finite state");
  if (initialised_ && state.time_s < last_time_s_) return Status::invalid("tick: time went backwards");
  const auto started = std::chrono::steady_clock::now();
  TickReport out;
  if (!initialised_) {
    initialiseFrom(state);
    out.reset = true;
  }
  const std::vector<Vector3> no_stop;
  last_time_s_ = state.time_s;
  const double dt = options_.dt_s;

  // 1. Late tick: the vehicle has entered segments with free points; commit them as planned.
  while (state.time_s >= window_.segmentStartS(1)) {
    if (options_.safe_stop) {
      commitSafe(FallbackReason::kStaleField, no_stop, &out.committed_m);  // along the committed stop
    } else {
      commitFirstFree(&out.committed_m);
    }
  }
  // (An early tick's time precedes the window, whose start it cannot be compared with.)
  if (state_ok && state.time_s >= window_.startTimeS() &&
      (state.position_m - window_.evaluate(state.time_s)).norm() > options_.reset_distance_m) {
    initialiseFrom(state);
    out.reset = true;
    out.committed_m.clear();
  }
  check_from_start_ = out.reset;
  if (out.reset) {
    out.reset_start_time_s = window_.startTimeS();
    out.committed_m.assign(window_.controlPoints().begin(),
                           window_.controlPoints().begin() + options_.num_fixed);
  }

  // 2. Checks and optimisation.
  cost_.setFixedPoints(std::span<const Vector3>(window_.controlPoints().data(), options_.num_fixed));
  cost_.setEndpointTarget(endpointTarget(reference, options_.endpoint_timing));
  const CeilingField ceiling(field, cost_.endpointTarget().position_m.z() + options_.ceiling_above_target_m);
  const DistanceField& seen = options_.ceiling_above_target_m > 0.0 ? ceiling : field;
  cost_.setField(&seen);
  FallbackReason reason = FallbackReason::kNone;
  if (!state_ok) {
    reason = FallbackReason::kInvalidState;
  } else if (fieldIsStale(field, state.time_s)) {
    reason = FallbackReason::kStaleField;
  } else {
    // A plan refused for its dynamic limits is retried once towards the progress target
    // (EndpointTiming::kProgress) when the clock's target is used: that target has run ahead of a
    // vehicle that fell behind, and braking for it again at every tick would leave the vehicle
    // hovering while the target runs away.
    const SolveInput in{seen, reference, state, state.time_s, started};
    reason = optimiseAndJudge(in, &out);
    if (reason == FallbackReason::kDynamicLimits && options_.endpoint_timing == EndpointTiming::kTime) {
      cost_.setEndpointTarget(endpointTarget(reference, EndpointTiming::kProgress));
      out.retried_for_limits = true;
      const int evaluations = out.evaluations, candidates = out.candidates;
      reason = optimiseAndJudge(in, &out);
      out.evaluations += evaluations;
      out.candidates += candidates;
    }
  }
  // 4 (safe_stop). The stop that would follow the plan's next point is checked before it is committed.
  const bool commit_now = state.time_s >= window_.startTimeS() - 0.5 * dt;
  std::vector<Vector3> plan_stop;
  if (options_.safe_stop && reason == FallbackReason::kNone && commit_now &&
      !planStopIsClear(window_.controlPoints(), state, seen, &plan_stop)) {
    reason = FallbackReason::kUnsafeStop;
  }
  if (reason != FallbackReason::kNone) {
    const std::vector<Vector3> brake =
        options_.safe_stop ? stop_
                           : brakingFreePoints(window_, options_.num_fixed, options_.brake_deceleration_m_s2);
    std::copy(brake.begin(), brake.end(), window_.controlPoints().begin() + options_.num_fixed);
    const std::vector<double> x = currentFree();
    out.cost = CostBreakdown{};
    (void)cost_.total(x.data(), nullptr, &out.cost);
    out.planned_min_clearance_m = state_ok ? lowest(checkedDistancesM(window_.controlPoints(), seen))
                                           : std::numeric_limits<double>::quiet_NaN();
  }
  out.fallback = reason;
  out.look_at_m = cost_.endpointTarget().position_m;
  cost_.setField(nullptr);  // the field is only borrowed for the tick

  // 4. Commit the first free point, unless the tick is more than dt/2 early. With safe_stop a refused
  // plan commits nothing: the vehicle flies the stop committed before in any case, and a later tick, on
  // a newer map, may still commit a plan before the vehicle enters that point's segment (step 1 commits
  // the stop's points it has entered).
  if (commit_now) {
    if (options_.safe_stop) {
      if (reason == FallbackReason::kNone) commitSafe(reason, std::move(plan_stop), &out.committed_m);
    } else {
      commitFirstFree(&out.committed_m);
    }
  }
  out.window = window_;
  if (options_.safe_stop) {
    out.flown = flownOf(window_, options_.num_fixed, stop_);
    const StopCheck stop = checkStop(out.flown, state, seen);
    out.stop_clear = stop.clear;
    out.stop_clearance_m = stop.clearance_m;
  } else {
    out.flown = UniformBspline(
        window_.order(), window_.dtS(), window_.startTimeS(),
        {window_.controlPoints().begin(), window_.controlPoints().begin() + options_.num_fixed});
  }
  out.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

}  // namespace scrollgrid::planning
