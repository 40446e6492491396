#include "scrollgrid/planning/guided_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "scrollgrid/planning/window_fit.h"

namespace scrollgrid::planning {
namespace {

enum Source : int { kWarm = 0, kCorridor = 1, kRestart = 2 };

struct Candidate {
  std::vector<double> x;
  CostBreakdown cost;
  double total = std::numeric_limits<double>::infinity();
  double clearance_m = -std::numeric_limits<double>::infinity();
  bool within_limits = false;  // passes the dynamic-limit check (RecedingHorizonPlanner::peakDynamics)
  bool stop_clear = true;      // safe_stop: its stop passes (RecedingHorizonPlanner::planStopIsClear)
  OptimizerOutcome outcome = OptimizerOutcome::kFailed;
  int source = kWarm;
};

}  // namespace

PlannerOptions GuidedOptions::defaultPlanner() {
  PlannerOptions p = PlannerOptions::ewok();
  p.endpoint_timing = EndpointTiming::kProgress;
  p.cost.span = CostSpan::kAllFree;
  return p;
}

GuidedOptions GuidedOptions::safe() {
  GuidedOptions o;
  o.planner.safe_stop = true;
  // The robot radius, 0.35 m, and 0.10 m of tracking (docs/PLANNING.md, "Margin").
  o.planner.stop_margin_m = 0.45;
  // The optimiser keeps about the distance the stop check needs: its margin from the cells' volumes, which
  // the EDT (between cell centres) reads up to sqrt(3)/2 cell farther, 0.13 m at 0.15 m cells. The search
  // blocks only what is nearer than the margin and a little (its cost prefers 1 m): blocking more than the
  // vehicle may fly closes the way back out of pockets it entered (docs/results/safe_planner.md). It may
  // leave the line's height by 1 m (under and over crowns).
  o.planner.cost.collision_threshold_m = 0.65;
  o.search.clearance_m = 0.5;
  o.search.vertical_margin_m = 1.0;
  // The optimiser keeps below the same height (a flight ceiling 1 m above the line): the crowns' thin
  // branches, which the map holds least well, fill the air above it (docs/results/safe_planner.md).
  o.planner.ceiling_above_target_m = 1.0;
  // The velocity and acceleration terms weigh enough against the collision term (1e5) that a vehicle
  // hovering inside the threshold is not driven by plans beyond its limits, each refused (docs/results/
  // safe_planner.md: with ewok's 1, vehicles hovered for minutes).
  o.planner.cost.limit_weight = 1e3;
  o.route_range_m = 12.0;
  o.corridor_speed_ramp = true;
  // Missions start at least 2 m from every tree (sim::MissionParams::min_clearance_m): the space the
  // climb to the line's height needs above the start is rarely seen by a camera looking ahead.
  o.planner.takeoff_free_radius_m = 2.0;
  return o;
}

void GuidedPlanner::watchProgress(const Eigen::Vector3d& position_m, const Eigen::Vector3d& goal_m,
                                  double time_s) {
  constexpr std::size_t kMaxAvoid = 40;
  const double dist = (position_m - goal_m).norm();
  if (std::isnan(last_progress_s_) || dist < best_goal_distance_m_ - guided_.stall_progress_m) {
    best_goal_distance_m_ = dist;
    last_progress_s_ = time_s;
    avoid_m_.clear();
    return;
  }
  if (time_s - last_progress_s_ < guided_.stall_time_s || last_corridor_.size() < 2) return;
  for (const double s : {2.0, 3.0, 4.0, 5.0}) {
    if (avoid_m_.size() < kMaxAvoid) avoid_m_.push_back(pointAlong(last_corridor_, s));
  }
  best_goal_distance_m_ = dist;
  last_progress_s_ = time_s;
  ++stats_.route_switches;
}

Status GuidedOptions::validate() const {
  if (Status s = planner.validate(); !s) return s;
  if (Status s = search.validate(); !s) return s;
  if (!(time_budget_s > 0.0) || !std::isfinite(time_budget_s))
    return Status::invalid("time_budget_s must be > 0");
  if (max_evaluations_per_candidate < 1) return Status::invalid("max_evaluations_per_candidate must be >= 1");
  if (max_restarts < 0) return Status::invalid("max_restarts must be >= 0");
  if (!(restart_offset_m >= 0.0)) return Status::invalid("restart_offset_m must be >= 0");
  if (!(switch_margin >= 0.0 && switch_margin < 1.0))
    return Status::invalid("switch_margin must be in [0, 1)");
  if (!(fit_jerk_weight >= 0.0)) return Status::invalid("fit_jerk_weight must be >= 0");
  if (!(wide_search_factor >= 1.0)) return Status::invalid("wide_search_factor must be >= 1");
  if (!(route_range_m >= 0.0) || !std::isfinite(route_range_m))
    return Status::invalid("route_range_m must be >= 0");
  if (!(stall_time_s > 0.0) || !(stall_progress_m >= 0.0) || !(avoid_radius_m >= 0.0))
    return Status::invalid("stall_time_s must be > 0, stall_progress_m and avoid_radius_m >= 0");
  return Status::ok();
}

Result<GuidedPlanner> GuidedPlanner::create(const GuidedOptions& options) {
  if (Status s = options.validate(); !s) return s;
  return GuidedPlanner(options);
}

GuidedPlanner::GuidedPlanner(const GuidedOptions& options)
    : RecedingHorizonPlanner(options.planner),
      guided_(options),
      search_(options.search),
      rng_(options.seed) {}

RecedingHorizonPlanner::SolveOutput GuidedPlanner::solve(const SolveInput& in) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point deadline = in.started + std::chrono::duration_cast<Clock::duration>(
                                                      std::chrono::duration<double>(guided_.time_budget_s));
  SolveOutput out;
  std::vector<Candidate> cands;
  const double min_clear = options_.min_clearance_m;

  // Optimises from x with a share (1 / shares) of the remaining budget. A main candidate (warm start,
  // corridor) always runs, with at least a quarter of the budget, so that an overloaded machine delays the
  // tick instead of leaving it without a plan; an optional one (restart) only runs within the budget.
  auto run = [&](std::vector<double> x, int source, int shares, bool optional) {
    const double remaining = std::chrono::duration<double>(deadline - Clock::now()).count();
    if (optional && remaining <= 0.0) return false;
    OptimizerOptions opt = options_.optimizer;
    const double cap = std::max(remaining / std::max(1, shares), 0.25 * guided_.time_budget_s);
    opt.max_time_s = opt.max_time_s > 0.0 ? std::min(opt.max_time_s, cap) : cap;
    opt.max_evaluations = opt.max_evaluations > 0
                              ? std::min(opt.max_evaluations, guided_.max_evaluations_per_candidate)
                              : guided_.max_evaluations_per_candidate;
    const OptimizerReport r = minimizeMma(cost_, &x, opt);
    ++out.candidates;
    out.evaluations += r.evaluations;
    Candidate c;
    c.outcome = r.outcome;
    c.source = source;
    if (r.usable()) {
      c.total = cost_.total(x.data(), nullptr, &c.cost);
      const std::vector<Vector3> pts = cost_.windowPoints(x.data());
      c.clearance_m = checkedClearanceM(pts, in.field);
      c.within_limits = !peakDynamics(pts).beyond_limits;
      if (options_.safe_stop) c.stop_clear = planStopIsClear(pts, in.state, in.field);
    }
    c.x = std::move(x);
    cands.push_back(std::move(c));
    return true;
  };
  // Clear: usable, the clearance kept, and (safe_stop) a stop that may be committed, so that restarts are
  // tried, and another candidate chosen, when the cheapest plan's stop would be refused (a vehicle under
  // a crown otherwise hovered for 45 s, every tick refusing the same warm-started plan).
  auto isClear = [&](const Candidate& c) {
    return c.outcome != OptimizerOutcome::kFailed && c.clearance_m >= min_clear && c.stop_clear;
  };
  auto anyClear = [&] { return std::any_of(cands.begin(), cands.end(), isClear); };

  // The corridor first (bounded by the budget), so that both main candidates share what is left.
  const std::vector<double> warm = currentFree();
  const double t1 = firstFreeSegmentStartS();
  std::vector<double> corridor_x;
  const bool warm_clear_before = checkedClearanceM(cost_.windowPoints(warm.data()), in.field) >= min_clear;
  if (guided_.always_search || !warm_clear_before) {
    const Eigen::Vector3d start = window_.evaluate(t1);
    Eigen::Vector3d goal = cost_.endpointTarget().position_m;
    const bool route = guided_.route_range_m > 0.0;
    if (route) {
      watchProgress(start, in.reference.goalM(), in.time_s);
      search_.setAvoid(avoid_m_, guided_.avoid_radius_m);
      const Eigen::Vector3d to_goal = in.reference.goalM() - start;
      const double n = to_goal.norm();
      goal = n > guided_.route_range_m ? Eigen::Vector3d(start + to_goal * (guided_.route_range_m / n))
                                       : in.reference.goalM();
    }
    // Bounded by max_expansions, and by the budget on an overloaded machine.
    const Clock::time_point search_deadline = deadline;
    SearchResult sr = search_.search(in.field, start, goal, search_deadline);
    if (!sr.found && !sr.timed_out && guided_.wide_search_factor > 1.0 && Clock::now() < search_deadline) {
      SearchResult w = search_.search(in.field, start, goal, search_deadline, guided_.wide_search_factor);
      if (w.found || (!w.path_m.empty() && !sr.path_m.empty() &&
                      (w.path_m.back() - goal).norm() < (sr.path_m.back() - goal).norm())) {
        sr = std::move(w);
      }
    }
    ++stats_.searches;
    stats_.searches_found += sr.found;
    last_corridor_ = sr.path_m;
    if (route && sr.path_m.size() >= 2) {
      // The endpoint target follows the route one horizon ahead.
      const double speed = in.reference.speedMS();
      const double s_end = speed * (window_.endTimeS() - t1), len = polylineLengthM(sr.path_m);
      ReferenceSample target;
      target.position_m = pointAlong(sr.path_m, s_end);
      const Eigen::Vector3d ahead = pointAlong(sr.path_m, s_end + 0.2) - pointAlong(sr.path_m, s_end - 0.2);
      const bool at_goal = s_end >= len && (sr.path_m.back() - in.reference.goalM()).norm() < 0.5;
      if (!at_goal && ahead.norm() > 1e-9) target.velocity_m_s = ahead.normalized() * speed;
      cost_.setEndpointTarget(target);
    }
    if (sr.path_m.size() >= 2) {
      const std::vector<Eigen::Vector3d>& path = sr.path_m;
      // Along the corridor at the reference speed, or (corridor_speed_ramp) from the speed the window has
      // at its first free segment to it at half the acceleration limit.
      const double v1 = in.reference.speedMS();
      const double v0 = guided_.corridor_speed_ramp ? window_.evaluate(t1, 1).norm() : v1;
      const double a = 0.5 * options_.cost.max_acceleration_m_s2;
      const double ramp_s = a > 0.0 ? std::abs(v1 - v0) / a : 0.0;
      auto target = [&](double t) {
        const double tau = std::max(0.0, t - t1), r = std::min(tau, ramp_s);
        const double s = v0 * r + 0.5 * (v1 > v0 ? a : -a) * r * r + v1 * (tau - r);
        return pointAlong(path, s);
      };
      const std::vector<Vector3> free =
          fitFreePoints(window_, options_.num_fixed, target, guided_.fit_jerk_weight, false);
      corridor_x.resize(cost_.numVariables());
      WindowCost::packFree(free, corridor_x.data());
    }
  }
  run(warm, kWarm, corridor_x.empty() ? 1 : 2, false);
  if (!corridor_x.empty()) run(std::move(corridor_x), kCorridor, 1, false);

  // Random restarts: the warm start shifted sideways (relative to the reference), more so further ahead.
  const Eigen::Vector3d along = in.reference.goalM() - window_.evaluate(firstFreeSegmentStartS());
  Eigen::Vector3d lateral(-along.y(), along.x(), 0.0);
  if (lateral.norm() < 1e-9) lateral = Eigen::Vector3d::UnitY();
  lateral.normalize();
  std::uniform_real_distribution<double> offset(-guided_.restart_offset_m, guided_.restart_offset_m);
  for (int r = 0; r < guided_.max_restarts && !anyClear(); ++r) {
    std::vector<double> x = warm;
    const double o = offset(rng_);
    const int nf = cost_.numFree();
    for (int i = 0; i < nf; ++i) {
      const double ramp = static_cast<double>(i + 1) / nf;
      for (int a = 0; a < 3; ++a) x[3 * i + a] += o * ramp * lateral[a];
    }
    if (!run(std::move(x), kRestart, 1, true)) break;
  }

  // Choose: the cheapest clear candidate within the dynamic limits, else the cheapest clear one (the base
  // class refuses it for its limits unless braking is not clear either); the warm start unless beaten by
  // switch_margin.
  const Candidate* best = nullptr;
  for (const bool need_limits : {true, false}) {
    for (const Candidate& c : cands) {
      if (!isClear(c)) continue;
      if (need_limits && !c.within_limits) continue;
      if (best == nullptr) {
        best = &c;
        continue;
      }
      const double factor = best->source == kWarm ? 1.0 - guided_.switch_margin : 1.0;
      if (c.total < factor * best->total) best = &c;
    }
    if (best != nullptr) break;
  }
  // Nothing clear: the cheapest keeping the clearance (its stop refused), else the cheapest usable one;
  // the base class refuses it and the vehicle flies its committed stop.
  for (const bool need_clearance : {true, false}) {
    if (best != nullptr) break;
    for (const Candidate& c : cands) {
      if (c.outcome == OptimizerOutcome::kFailed || (need_clearance && c.clearance_m < min_clear)) continue;
      if (best == nullptr || c.total < best->total) best = &c;
    }
  }
  if (best == nullptr) {
    out.outcome = OptimizerOutcome::kFailed;
    return out;
  }
  if (best->source == kCorridor) ++stats_.search_wins;
  if (best->source == kRestart) ++stats_.restart_wins;
  out.x = best->x;
  out.cost = best->cost;
  out.outcome = best->outcome;
  return out;
}

}  // namespace scrollgrid::planning
