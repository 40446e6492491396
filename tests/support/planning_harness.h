#pragma once
// Closed-loop flights for the planner's tests and benchmarks: a vehicle that tracks the committed
// control points perfectly (the controller's spline, as ewok's B-spline Lee controller builds it), a
// replanning tick every dt, the planner seeing a (possibly windowed) analytic field, collisions judged
// against the untruncated true geometry.

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/planning/guided_planner.h"
#include "scrollgrid/planning/metrics.h"
#include "scrollgrid/planning/planner.h"
#include "support/analytic_fields.h"

namespace scrollgrid::test {

struct FlightParams {
  Eigen::Vector3d start_m{0.0, 0.0, 1.0};
  Eigen::Vector3d goal_m{30.0, 0.0, 1.0};
  double speed_m_s = 1.5;          // of the straight-line reference
  double reference_start_s = 0.0;  // when the reference leaves the start (< 0: the vehicle starts behind)
  double goal_tolerance_m = 0.5;   // REFERENCE.md success: within 0.5 m of the goal
  double robot_radius_m = 0.35;    // collision: true clearance below this
  double timeout_s = 0.0;          // 0: 3 * distance / speed + 10 s (REFERENCE.md, with the speed)
  Eigen::Vector3d map_half_extent_m{std::numeric_limits<double>::infinity(),
                                    std::numeric_limits<double>::infinity(),
                                    std::numeric_limits<double>::infinity()};  // the planner's map window
  bool keep_reports = false;
};

struct FlightResult {
  bool reached = false;
  bool collided = false;
  bool stuck = false;  // at rest away from the goal for 5 s
  double min_true_clearance_m = std::numeric_limits<double>::infinity();
  double flight_time_s = 0.0;
  int ticks = 0;
  int resets = 0;
  std::array<int, planning::kNumFallbackReasons> fallbacks{};  // per FallbackReason
  int total_fallbacks() const {
    int n = 0;
    for (std::size_t i = 1; i < fallbacks.size(); ++i) n += fallbacks[i];  // all but kNone
    return n;
  }
  planning::UniformBspline executed;    // the controller's spline: every committed control point
  planning::TrajectoryMetrics metrics;  // of the flown part, against the true geometry
  std::vector<double> tick_times_s;
  std::vector<planning::TickReport> reports;  // when keep_reports
  bool success() const { return reached && !collided; }
};

// Flies params.start -> params.goal. The planner must be fresh (not initialised).
FlightResult fly(planning::Planner& planner, const AnalyticField& map, const FlightParams& params);

// Snapshots of a flight: the planner before each of its first max_ticks ticks, with the inputs of that
// tick, so a benchmark can replay single ticks.
struct TickSnapshot {
  std::unique_ptr<planning::Planner> planner;
  planning::VehicleState state;
  Eigen::Vector3d map_centre_m{0.0, 0.0, 0.0};
};
std::vector<TickSnapshot> recordTicks(const planning::Planner& fresh_planner, const AnalyticField& map,
                                      const FlightParams& params, int max_ticks);
// The same on a fixed field (a distance transform), which also judges collisions; the planner sees it as
// fresh at every tick.
std::vector<TickSnapshot> recordTicks(const planning::Planner& fresh_planner,
                                      const planning::DistanceField& field, const FlightParams& params,
                                      int max_ticks);

// The guided planner with a time budget that never binds, so that outcomes depend on the evaluation caps
// only, not on the load of the machine (the benchmark measures the default budget).
planning::GuidedOptions deterministicGuided();
// The ewok planner, or the guided one with deterministicGuided().
std::unique_ptr<planning::Planner> makePlanner(bool guided);

}  // namespace scrollgrid::test
