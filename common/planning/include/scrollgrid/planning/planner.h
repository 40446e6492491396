#pragma once
// The receding-horizon planner interface (docs/PLANNING.md, "Interface"), shared by the faithful ewok
// planner (ewok_planner.h) and the search-guided one (guided_planner.h), so a user or the supervisor can
// swap them.
//
// The planner keeps a window of num_control_points control points of a uniform B-spline: num_fixed fixed
// ones (segment 0 of the window, made of fixed points only, is the one being flown) and the free ones it
// optimises. Each tick, about once per dt:
//   1. if the tick is late (the vehicle has entered segment 1), the planned points it has reached are
//      committed as they are;
//   2. checks (valid state, fresh field) and optimises the free points (warm-started from the last plan);
//   3. checks the plan against min_clearance_m; on a stale field, a failed optimisation or a collision it
//      brakes to a stop along the current trajectory instead (fallback, with its reason);
//   4. commits the first free point (it becomes fixed and is sent to the controller) and appends a copy
//      of the last point, as ewok does. A tick more than dt/2 early only replans.
// With safe_stop (docs/PLANNING.md, "Safe stop") the controller flies the fixed points followed by a stop
// to rest, never the plan itself: a plan's first free point is committed only when the stop that then
// follows it is dynamically feasible and keeps stop_margin_m from all space the map has not seen free
// (DistanceField::seenFreeDistanceM: obstacles and unknown space); otherwise (and on every fallback) the
// vehicle goes on along the stop committed before: nothing is committed then, and every later tick
// until the vehicle enters the point's segment may still commit a plan (ticks faster than dt retry a
// refused commit on newer maps), after which the stop's point is committed as it was flown (step 1).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/bspline.h"
#include "scrollgrid/planning/distance_field.h"
#include "scrollgrid/planning/optimizer.h"
#include "scrollgrid/planning/reference.h"
#include "scrollgrid/planning/window_cost.h"

namespace scrollgrid::planning {

struct VehicleState {
  double time_s = 0.0;
  Eigen::Vector3d position_m{0.0, 0.0, 0.0};
  Eigen::Vector3d velocity_m_s{0.0, 0.0, 0.0};
};

enum class FallbackReason : std::uint8_t {
  kNone,
  kStaleField,       // field stamp unknown, older than max_field_age_s, or that far in the future
  kOptimizerFailed,  // NLopt failed or produced a non-finite result
  kCollision,        // the optimised plan comes closer than min_clearance_m to an obstacle
  kInvalidState,     // non-finite position or velocity
  kDynamicLimits,    // the optimised plan exceeds limit_tolerance times the velocity or acceleration limit
  kUnsafeStop,       // safe_stop: the stop after the plan's next point is not clear in seen-free space
};
inline constexpr std::size_t kNumFallbackReasons = 7;  // counters indexed by FallbackReason
static_assert(static_cast<std::size_t>(FallbackReason::kUnsafeStop) + 1 == kNumFallbackReasons);
const char* fallbackReasonName(FallbackReason reason);

// Where the endpoint term's reference sample is taken.
enum class EndpointTiming : std::uint8_t {
  kTime,      // g(t_e), t_e the window's end time (ewok: the reference runs on the clock)
  kProgress,  // g(t_c + (t_e - t_1)), t_c the reference time closest to the plan at the first free
              // segment's start t_1: the target stays one horizon ahead of the vehicle's progress
};

struct PlannerOptions {
  int order = 6;
  double dt_s = 0.5;
  int num_control_points = 13;
  int num_fixed = 6;  // >= order, so that segment 0 has no free point
  CostParams cost;
  OptimizerOptions optimizer;
  EndpointTiming endpoint_timing = EndpointTiming::kTime;

  // Safety.
  double max_field_age_s = 1.0;         // older stamps (or newer by as much) are stale
  bool accept_unstamped_field = false;  // a field without stamp (NaN) is stale unless this is set
  double min_clearance_m = 0.35;        // the plan is checked against this (robot radius)
  int check_samples_per_segment = 20;
  double check_horizon_s = 0.0;    // checked span from the first free segment, 0: to the window end
  bool brake_on_collision = true;  // false: commit a colliding plan (ewok), reported in the tick
  // The cost's velocity and acceleration limits are soft; a plan whose peak speed or acceleration over
  // the checked span exceeds them by this factor is refused (braking instead), unless braking would come
  // closer than min_clearance_m to an obstacle. 0: no check.
  double limit_tolerance = 1.25;
  // > 0: a flight ceiling this far above the endpoint target's height, an obstacle like any other for
  // the cost and the checks (the crowns of a forest widen upwards); 0: none.
  double ceiling_above_target_m = 0.0;
  double brake_deceleration_m_s2 = 3.0;
  double reset_distance_m = 1.0;  // re-initialise when the state is this far from the plan
  // Safe by construction (see the file comment). stop_margin_m: the robot radius plus the controller's
  // tracking error (docs/FLIGHT.md, "Tracking"). The stop's peak acceleration may not exceed
  // limit_tolerance times the cost's acceleration limit (when both are set).
  bool safe_stop = false;
  double stop_margin_m = 0.5;
  // The take-off volume: within this distance of the first state's position the safe stop counts unknown
  // space as free (the vehicle takes off from clear space; the camera's near field is narrow).
  double takeoff_free_radius_m = 1.0;

  // REFERENCE.md's planner: order 6, dt 0.5 s, 13 points (6 fixed), ewok's weights, LD_MMA xtol 1e-4.
  static PlannerOptions ewok() { return PlannerOptions{}; }
  Status validate() const;
};

struct TickReport {
  // Control points newly fixed by this tick, in order: what the controller appends to its spline. When
  // reset is set they start with the fixed points of the re-initialised window (the controller restarts).
  std::vector<Vector3> committed_m;
  // What the controller flies from now on: the window's fixed points, followed (for a planner with a safe
  // stop) by the stop it has committed to, which ends at rest. Its start time places its control points on
  // the controller's spline, whose points from there on it replaces (CommittedTrajectory), so that a
  // lost update is harmless as long as a later one overlaps what was flown.
  UniformBspline flown;
  UniformBspline window;  // the window after the tick: fixed points, then the plan
  FallbackReason fallback = FallbackReason::kNone;
  bool reset = false;               // the window was (re-)initialised from the state
  double reset_start_time_s = 0.0;  // when reset: start time of the spline that committed_m begins
  bool collision_ignored = false;   // the plan was below min_clearance_m but brake_on_collision is off
  CostBreakdown cost;               // of the chosen plan (before committing)
  OptimizerOutcome optimizer_outcome = OptimizerOutcome::kFailed;
  int evaluations = 0;                   // objective evaluations, all candidates
  int candidates = 0;                    // optimisations run
  double planned_min_clearance_m = 0.0;  // over the checked span of the plan that was kept
  double planned_peak_speed_m_s = 0.0;   // of the optimised plan over the checked span (0 without one)
  double solve_time_s = 0.0;
  bool retried_for_limits = false;  // refused for its limits, optimised again towards the progress target
  // safe_stop: the lowest distance to space not seen free along the stop now committed (from the tick's
  // time to rest, at most stop_margin_m), and whether that stop is clear (checkStop) in this tick's map.
  // A stop committed earlier can cease to be clear when the map changes; nothing better is then committed.
  double stop_clearance_m = 0.0;
  bool stop_clear = true;
  // Where the planner wants to be one horizon ahead (the window's endpoint target, on the route for route
  // guidance), committed or not: a camera that can turn looks there while the vehicle hovers, so that the
  // space a refused plan needed is seen (flight::VelocityYaw).
  Vector3 look_at_m{0.0, 0.0, 0.0};

  bool braking() const { return fallback != FallbackReason::kNone; }
};

// Not thread-safe: one planner per thread (the field it reads may be shared).
class Planner {
 public:
  virtual ~Planner() = default;
  // One replanning tick (see the file comment). Errors, with the planner unchanged, on a non-finite or
  // decreasing time, or a non-finite state before the first plan.
  virtual Result<TickReport> tick(const VehicleState& state, const DistanceField& field,
                                  const GlobalReference& reference) = 0;
  virtual bool initialised() const = 0;
  // The current window (empty before the first tick).
  virtual const UniformBspline& window() const = 0;
  virtual std::string_view name() const = 0;
  virtual std::unique_ptr<Planner> clone() const = 0;
  // The soft velocity limit (an operator's goal may lower it); error unless positive and finite.
  virtual Status setMaxVelocity(double max_velocity_m_s) = 0;
};

// Steps 1-4 of the file comment; subclasses provide the optimisation of the free points.
class RecedingHorizonPlanner : public Planner {
 public:
  Result<TickReport> tick(const VehicleState& state, const DistanceField& field,
                          const GlobalReference& reference) final;
  bool initialised() const final { return initialised_; }
  const UniformBspline& window() const final { return window_; }
  const PlannerOptions& options() const { return options_; }
  // Run-time changes a supervisor may make between ticks: the optimiser's caps, and whether a plan
  // below min_clearance_m is braked for or committed.
  Status setOptimizerOptions(const OptimizerOptions& optimizer);
  void setBrakeOnCollision(bool brake) { options_.brake_on_collision = brake; }
  Status setLimitTolerance(double tolerance);  // PlannerOptions::limit_tolerance
  Status setMaxVelocity(double max_velocity_m_s) final;

 protected:
  struct SolveInput {
    const DistanceField& field;
    const GlobalReference& reference;
    const VehicleState& state;
    double time_s;
    std::chrono::steady_clock::time_point started;
  };
  struct SolveOutput {
    std::vector<double> x;  // free points, WindowCost layout
    CostBreakdown cost;
    OptimizerOutcome outcome = OptimizerOutcome::kFailed;
    int evaluations = 0;
    int candidates = 0;
  };

  explicit RecedingHorizonPlanner(const PlannerOptions& options);  // CHECKs options (validate first)

  // Optimises the free points of window_ with cost_ (fixed points, endpoint target and field set).
  virtual SolveOutput solve(const SolveInput& in) = 0;

  // The clearance a plan is judged by (>= min_clearance_m: clear): the lowest distance over the checked
  // span; except that a plan starting closer than min_clearance_m (a disturbance, or an obstacle mapped
  // that close) which never comes closer than where it starts and ends clear is an escape and counts as
  // exactly min_clearance_m; otherwise a vehicle inside the margin could never move again.
  double checkedClearanceM(const std::vector<Vector3>& pts, const DistanceField& field) const;
  // The same from the distances along the checked span (checkedDistancesM).
  double judgedClearanceM(const std::vector<double>& distances_m) const;
  // The field's distances along the checked span (what TickReport::planned_min_clearance_m reports).
  std::vector<double> checkedDistancesM(const std::vector<Vector3>& pts, const DistanceField& field) const;
  // Whether braking along the current window (the fallback) keeps min_clearance_m over the checked span.
  bool brakingIsClear(const DistanceField& field) const;
  // safe_stop: the spline the controller flies when window has these free points as its stop: its fixed
  // points, then stop.
  static UniformBspline flownOf(const UniformBspline& window, int num_fixed,
                                const std::vector<Vector3>& stop);
  struct StopCheck {
    bool clear = false;
    double clearance_m = 0.0;  // lowest DistanceField::seenFreeDistanceM from from_s on
  };
  // Whether flown, from the state's time to its end, keeps stop_margin_m from space not seen free
  // (unknown space within min_clearance_m of the vehicle, which is there, or in the take-off volume
  // counts as free) and stays within the acceleration limit (see PlannerOptions::safe_stop). NaN fails.
  StopCheck checkStop(const UniformBspline& flown, const VehicleState& state,
                      const DistanceField& field) const;
  // safe_stop: whether the window with control points pts may be committed: the stop that would follow
  // its next point (returned in *stop when given) passes checkStop. What step 4 checks before a commit.
  bool planStopIsClear(const std::vector<Vector3>& pts, const VehicleState& state, const DistanceField& field,
                       std::vector<Vector3>* stop = nullptr) const;
  // Samples of the checked span of the window with control points pts: from the first free segment to
  // the window's end or check_horizon_s, check_samples_per_segment per segment, of the given derivative.
  // After a reset the span starts at segment 0 (the re-initialised segment is flown unchecked otherwise).
  std::vector<Vector3> checkedSamples(const std::vector<Vector3>& pts, int derivative) const;
  // Peak speed and acceleration over the checked span of the window with control points pts, and whether
  // they exceed limit_tolerance times the cost's limits (the dynamic-limit check).
  struct PeakDynamics {
    double speed_m_s = 0.0, acceleration_m_s2 = 0.0;
    bool beyond_limits = false;
  };
  PeakDynamics peakDynamics(const std::vector<Vector3>& pts) const;
  // The free points of window_ as a WindowCost vector.
  std::vector<double> currentFree() const;
  double firstFreeSegmentStartS() const {
    return window_.segmentStartS(options_.num_fixed - options_.order + 1);
  }

  PlannerOptions options_;
  WindowCost cost_;
  UniformBspline window_;

 private:
  void initialiseFrom(const VehicleState& state);
  void commitFirstFree(std::vector<Vector3>* committed);
  bool fieldIsStale(const DistanceField& field, double time_s) const;
  ReferenceSample endpointTarget(const GlobalReference& reference, EndpointTiming timing) const;
  // Optimises (solve) and applies the safety checks; a plan that passes them replaces the free points.
  FallbackReason optimiseAndJudge(const SolveInput& in, TickReport* out);

  // safe_stop: commits the first free point (the plan's, or the stop's on a fallback) and keeps stop_
  // in step; plan_stop is the stop checked for the plan (used when fallback is kNone).
  void commitSafe(FallbackReason fallback, std::vector<Vector3> plan_stop, std::vector<Vector3>* committed);

  bool initialised_ = false;
  bool check_from_start_ = false;     // this tick reset the window: its checks start at segment 0
  Vector3 takeoff_m_{0.0, 0.0, 0.0};  // the first state's position
  double last_time_s_ = 0.0;
  std::vector<Vector3> stop_;  // safe_stop: the committed stop, aligned with the window's free points
};

}  // namespace scrollgrid::planning
