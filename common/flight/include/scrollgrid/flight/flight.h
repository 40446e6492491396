#pragma once
// One flight through a simulated forest in one process, in simulated time (docs/FLIGHT.md): the camera
// and the mapper at camera_rate_hz, the distance transform and a replanning tick at plan_rate_hz, the
// vehicle's controller tracking the committed spline in between, the run monitor judging the outcome.
// Deterministic for a given configuration (the planner's wall-clock caps are off unless asked for).

#include <array>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/committed_trajectory.h"
#include "scrollgrid/planning/planner.h"
#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/run_monitor.h"

namespace scrollgrid::flight {

// How the distance field is brought up to date at a replanning tick.
enum class EdtMode : std::uint8_t {
  kAuto,         // one level: kBatch (the baseline recomputes everything, Table 5.2); else kIncremental
  kIncremental,  // truncated incremental update from the map delta since the last tick
  kBatch,        // full recompute; one level: the baseline's dense Felzenszwalb-Huttenlocher passes
};

struct FlightConfig {
  std::string map = "multires64x32L3@0.15";  // occupancy::parseGridSpec
  sim::ForestParams forest;                  // 50 m x 50 m, 0.1 trees/m^2, mesh trees
  // A world file to fly instead of the generated forest: a Gazebo world of forest_gen (.world, .sdf) or an
  // OctoMap (.bt), sim/world.h.
  std::string world;
  sim::MissionParams mission;         // start and goal 5 m outside the square, altitude 1 m
  sim::DisparityCameraConfig camera;  // noisy depth by default
  std::string planner = "ewok";
  double max_velocity_m_s = 2.0;
  // The straight-line reference runs at this fraction of the maximum velocity, leaving the planner room
  // to catch up after a detour without exceeding the limit.
  double reference_speed_fraction = 0.75;
  double camera_rate_hz = 20.0;
  // EDT and replanning ticks; 2 Hz is one tick per knot (dt 0.5 s, REFERENCE.md). Faster ticks replan
  // between knots (and, for the safe planner, retry a refused commit on the newer map).
  double plan_rate_hz = 2.0;
  // Commit each plan only after its measured compute time (EDT update + optimisation) has passed in
  // simulated time, as a vehicle with this computer would; off: plans take effect at once.
  bool delay_plans = false;
  // The controller's yaw follows the committed spline's horizontal direction of motion (above 0.3 m/s),
  // so that the camera looks where the vehicle goes; off: the mission's heading throughout (the thesis).
  bool yaw_along_velocity = false;
  // The mapper's sensor range for obstacles (occupancy::OccupancyGridOptions::max_hit_range_m): farther
  // points clear their ray up to it and mark nothing occupied. 0: unlimited (the thesis).
  double max_hit_range_m = 0.0;
  // ... and its isolated-disparity filter (OccupancyGridOptions::disparity_min_support); 0: off (the thesis).
  int disparity_min_support = 0;
  // ... and a hit holding the unknown cells around it against the image's misses
  // (OccupancyGridOptions::hit_guard).
  bool hit_guard = false;
  bool deterministic = true;  // see planning::makePlanner
  EdtMode edt_mode = EdtMode::kAuto;
  double truncation_m = 1.0;
  sim::RunMonitorParams monitor;  // its v_max_m_s is set from max_velocity_m_s

  Status validate() const;
};

// Mean wall-clock milliseconds per step (Table 5.2): scroll and occupancy per camera frame, EDT and
// trajectory optimisation per replanning tick.
struct StepTimes {
  double scroll_ms = 0.0;
  double occupancy_ms = 0.0;
  double edt_ms = 0.0;
  double plan_ms = 0.0;
  int frames = 0;
  int ticks = 0;
  double totalMs() const { return scroll_ms + occupancy_ms + edt_ms + plan_ms; }
};

// The outer window of every level at one instant, x-y extent in metres (for plots).
struct GridExtent {
  double time_s = 0.0;
  std::vector<Eigen::Vector2d> lo_m, hi_m;  // per level
};

// One replanning tick as the planner saw it.
struct TickRecord {
  double time_s = 0.0;
  Eigen::Vector3d position_m{0.0, 0.0, 0.0};
  Eigen::Vector3d velocity_m_s{0.0, 0.0, 0.0};
  double field_distance_m = 0.0;  // the EDT's distance at the vehicle
  double true_clearance_m = 0.0;  // the forest's, at the vehicle
  planning::FallbackReason fallback = planning::FallbackReason::kNone;
  double planned_clearance_m = 0.0;
  planning::CostBreakdown cost;
  int evaluations = 0;
  Eigen::Vector3d plan_end_m{0.0, 0.0, 0.0};  // the window's last control point
};

struct FlightResult {
  sim::Mission mission;
  sim::RunMetrics run;            // outcome, time, path length, clearances (ground truth)
  double squared_jerk_m2_s5 = 0;  // integral of |p'''|^2 over the flown spline, analytic (eq. 5.3)
  int ticks = 0;
  int fallback_ticks = 0;                                      // ticks that braked
  std::array<int, planning::kNumFallbackReasons> fallbacks{};  // per planning::FallbackReason
  int resets = 0;  // the planner re-initialised from the state (tracking diverged)
  // Distance between the vehicle and the committed spline at the camera frames (controller tracking).
  double mean_tracking_error_m = 0.0;
  double max_tracking_error_m = 0.0;
  StepTimes times;
  std::vector<Eigen::Vector3d> path_m;  // vehicle positions at the camera rate
  std::vector<double>
      tracking_error_m;              // per path_m sample: distance to the committed spline (NaN before it)
  std::vector<GridExtent> extents;   // at every replanning tick
  std::vector<TickRecord> tick_log;  // every replanning tick

  bool success() const { return run.outcome == sim::RunOutcome::kSuccess; }
};

// What the vehicle's controller follows at t: the committed spline, or hovering at hover_m before anything
// is committed; yaw fixed (the mission's heading).
sim::ReferenceState controllerReference(const planning::CommittedTrajectory& committed,
                                        const Eigen::Vector3d& hover_m, double yaw_rad, double t_s);

// FlightConfig::yaw_along_velocity, for the in-process flight and the simulator service alike: the yaw
// turns at most 0.8 rad/s towards the horizontal direction of the reference's velocity above 0.3 m/s;
// slower (hovering), towards the planner's look-at point (TickReport::look_at_m) when one is set and more
// than 0.5 m away horizontally, else it holds.
class VelocityYaw {
 public:
  explicit VelocityYaw(double yaw_rad) : yaw_rad_(yaw_rad) {}
  double yawRad() const { return yaw_rad_; }
  void setLookAt(const Eigen::Vector3d& look_at_m) { look_at_m_ = look_at_m; }
  // Sets ref's yaw (and yaw rate) from the yaw reached at t_s, turning from the last call's time on.
  void steer(sim::ReferenceState* ref, double t_s);

 private:
  double yaw_rad_;
  double time_s_ = 0.0;
  std::optional<Eigen::Vector3d> look_at_m_;
};

// The forest config flies: its world file, or the forest generated from config.forest.
Result<sim::Forest> makeForest(const FlightConfig& config);

// The trees as CSV (x_m, y_m, trunk_radius_m, crown_base_m, crown_radius_m, height_m, kind, model,
// yaw_rad, scale), for plots; for a mesh tree the radii and heights are its model's measurements.
void writeTreesCsv(std::ostream& out, const sim::Forest& forest, bool header = true);

// The trees' cross-section at z_m as CSV segments (x0_m, y0_m, x1_m, y1_m; Forest::sectionAt), for the plots
// of mesh and OctoMap forests; only the header for cone trees.
void writeSectionCsv(std::ostream& out, const sim::Forest& forest, double z_m, bool header = true);

// Called after every replanning tick with the simulated time (progress display).
using FlightProgress = std::function<void(double time_s, const FlightResult& so_far)>;

// Generates the forest and mission of config and flies it to an outcome (success, collision, timeout).
Result<FlightResult> fly(const FlightConfig& config, const FlightProgress& progress = {});

}  // namespace scrollgrid::flight
