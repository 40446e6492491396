#pragma once
// A* over a lattice sampled from the distance field: a collision-free corridor from the plan's start to
// its endpoint target, for the guided planner's initialisation (docs/PLANNING.md, "Better planner").
//
// Nodes are lattice points in the box spanned by start and goal, grown by the margins. A node is
// blocked when its distance is below clearance_m (near the start: below the start's own distance, so a
// vehicle already close to an obstacle can leave). 26-connected; an edge costs its length times
// 1 + clearance_weight (1 - d / preferred_clearance_m)^2 for d < preferred_clearance_m at the node it
// enters, which keeps the corridor centred between obstacles. The heuristic is the Euclidean distance.
// When the goal is blocked the nearest free node within 2 m is the goal; when it cannot be reached the
// path ends at the expanded node nearest to it. The path is then shortcut (straight segments that stay
// clear replace node chains).

#include <chrono>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/planning/distance_field.h"

namespace scrollgrid::planning {

struct SearchOptions {
  double resolution_m = 0.3;
  double clearance_m = 0.45;
  double preferred_clearance_m = 1.0;
  double clearance_weight = 5.0;
  double horizontal_margin_m = 3.0;
  double vertical_margin_m = 0.6;
  int max_cells_per_axis = 160;
  int max_expansions = 20000;

  Status validate() const;
};

struct SearchResult {
  bool found = false;                   // the path ends at the goal (or its free substitute)
  std::vector<Eigen::Vector3d> path_m;  // start .. end, shortcut; empty when the search could not start
  int expansions = 0;
  int queries = 0;  // distance field queries
  bool timed_out = false;
};

// Scratch buffers are kept between searches; not thread-safe.
class CorridorSearch {
 public:
  explicit CorridorSearch(const SearchOptions& options = {});  // CHECKs options.validate()
  const SearchOptions& options() const { return options_; }

  // The search stops (found = false, path to the nearest node so far) at max_expansions or the deadline.
  // margin_scale widens the horizontal margin for this search.
  // Nodes within radius_m of these points are blocked too (beyond the start's own neighbourhood) until
  // the next call: the guided planner's way to ask for a route distinct from a stalled one.
  void setAvoid(std::vector<Eigen::Vector3d> points_m, double radius_m) {
    avoid_m_ = std::move(points_m);
    avoid_radius_m_ = radius_m;
  }
  SearchResult search(
      const DistanceField& field, const Eigen::Vector3d& start_m, const Eigen::Vector3d& goal_m,
      std::chrono::steady_clock::time_point deadline = std::chrono::steady_clock::time_point::max(),
      double margin_scale = 1.0);

 private:
  struct Box {
    Eigen::Vector3d lo;
    Eigen::Vector3i dims;
  };
  int indexOf(const Eigen::Vector3i& c) const {
    return (c.x() * box_.dims.y() + c.y()) * box_.dims.z() + c.z();
  }
  Eigen::Vector3i cellOf(int index) const;
  Eigen::Vector3d positionOf(int index) const;
  float distanceOf(const DistanceField& field, int index);
  bool blocked(const DistanceField& field, int index);
  bool segmentClear(const DistanceField& field, const Eigen::Vector3d& a, const Eigen::Vector3d& b);

  SearchOptions options_;
  Box box_;
  double start_distance_m_ = 0.0;
  Eigen::Vector3d start_m_{0.0, 0.0, 0.0};
  int queries_ = 0;
  std::vector<float> dist_;  // NaN: not queried
  std::vector<float> g_;     // best cost so far, +inf: unseen
  std::vector<std::int32_t> parent_;
  std::vector<std::uint8_t> closed_;
  std::vector<std::pair<float, std::int32_t>> heap_;
  std::vector<Eigen::Vector3i> goal_offsets_;  // lattice offsets within 2 m, nearest first
  std::vector<Eigen::Vector3d> avoid_m_;
  double avoid_radius_m_ = 0.0;
};

// The point at arc length s along a polyline (clamped to its ends).
Eigen::Vector3d pointAlong(const std::vector<Eigen::Vector3d>& path_m, double s_m);
double polylineLengthM(const std::vector<Eigen::Vector3d>& path_m);

}  // namespace scrollgrid::planning
