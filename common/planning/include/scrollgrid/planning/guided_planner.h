#pragma once
// The search-guided multi-start planner (the thesis's future work; docs/PLANNING.md, "Better planner").
// Same interface, window, objective terms and safety as the faithful planner; per tick it optimises
// several initialisations and keeps the cheapest plan that passes the clearance check:
//   1. the warm start (the faithful planner's only candidate);
//   2. a corridor: A* on the distance field (corridor_search.h) from the plan's first free segment to the
//      endpoint target (again in a wider box when blocked), the free points fitted to it at the reference
//      speed;
//   3. while no candidate is clear and time remains: random restarts, the warm start shifted sideways.
// Each optimisation is capped by max_evaluations_per_candidate and by a share of time_budget_s; the two
// main candidates always run (with at least a quarter of the budget each), so an overloaded machine makes
// a tick late rather than planless. The warm start is kept unless another candidate is cheaper by
// switch_margin (no flip-flopping between equivalent detours).
// Defaults that differ from the faithful planner: endpoint timing kProgress and cost span kAllFree.
// GuidedOptions::safe() adds the safe stop (PlannerOptions::safe_stop): the planner "safe".

#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string_view>

#include "scrollgrid/planning/corridor_search.h"
#include "scrollgrid/planning/planner.h"

namespace scrollgrid::planning {

struct GuidedOptions {
  PlannerOptions planner = defaultPlanner();
  SearchOptions search;
  double time_budget_s = 0.008;  // search and optimisations of a tick together (soft, see above)
  int max_evaluations_per_candidate = 300;
  bool always_search = true;        // false: search only when the warm start is not clear
  double wide_search_factor = 2.0;  // a corridor not found is searched again with margins this much wider
  int max_restarts = 2;
  double restart_offset_m = 1.5;  // lateral shift of a restart, uniform in [-offset, offset]
  double switch_margin = 0.1;     // relative cost advantage needed to leave the warm start
  double fit_jerk_weight = 1e-3;  // regularisation of the corridor fit
  // Route guidance (docs/PLANNING.md, "Route guidance"), on when route_range_m > 0: the corridor is
  // searched towards the mission's goal, at most route_range_m away, rather than to the window's
  // endpoint target, and the endpoint target is then the route's point one horizon ahead at the
  // reference speed. When the distance to the goal has not shrunk by stall_progress_m for stall_time_s,
  // the stretch of the route 2-5 m ahead is avoided by the following searches (a topologically distinct
  // route) until progress resumes.
  double route_range_m = 0.0;
  double stall_time_s = 4.0;
  double stall_progress_m = 1.0;
  double avoid_radius_m = 1.0;
  // The corridor candidate's timing: along a speed ramp from the window's speed to the reference speed at
  // half the acceleration limit (on in safe(): after a slowdown a corridor fitted at the reference speed
  // at once is beyond the limits, and the slow warm start wins); off: at the reference speed from its
  // first free segment on.
  bool corridor_speed_ramp = false;
  std::uint64_t seed = 1;

  static PlannerOptions defaultPlanner();
  // The safe stop, with the optimiser's and the search's clearances raised to what its check needs,
  // and route guidance.
  static GuidedOptions safe();
  Status validate() const;
};

struct GuidedStats {
  int searches = 0;
  int searches_found = 0;  // the corridor reached the endpoint target (or its free substitute)
  int search_wins = 0;     // ticks whose plan came from the corridor
  int restart_wins = 0;    // ticks whose plan came from a random restart
  int route_switches = 0;  // route guidance: stalled routes replaced
};

class GuidedPlanner final : public RecedingHorizonPlanner {
 public:
  static Result<GuidedPlanner> create(const GuidedOptions& options = {});

  std::string_view name() const override { return options_.safe_stop ? "safe" : "guided"; }
  std::unique_ptr<Planner> clone() const override { return std::make_unique<GuidedPlanner>(*this); }
  const GuidedStats& stats() const { return stats_; }
  const GuidedOptions& guidedOptions() const { return guided_; }
  // The corridor of the last search (empty if none ran).
  const std::vector<Eigen::Vector3d>& lastCorridor() const { return last_corridor_; }

 private:
  explicit GuidedPlanner(const GuidedOptions& options);
  SolveOutput solve(const SolveInput& in) override;

  GuidedOptions guided_;
  CorridorSearch search_;
  std::mt19937_64 rng_;
  GuidedStats stats_;
  std::vector<Eigen::Vector3d> last_corridor_;
  // Route guidance: progress towards the goal, and the stretches of stalled routes to avoid.
  double best_goal_distance_m_ = std::numeric_limits<double>::infinity();
  double last_progress_s_ = std::numeric_limits<double>::quiet_NaN();
  std::vector<Eigen::Vector3d> avoid_m_;
  // Updates the progress and, on a stall, the points to avoid.
  void watchProgress(const Eigen::Vector3d& position_m, const Eigen::Vector3d& goal_m, double time_s);
};

}  // namespace scrollgrid::planning
