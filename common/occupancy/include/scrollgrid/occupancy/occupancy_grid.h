#pragma once
// The multiresolution scrolling occupancy grid (thesis ch. 3): per level a 3D circular buffer of uint8
// log-odds and a uint8 flag grid, scrolling with fine-to-coarse and coarse-to-fine transfer
// (Algorithm 1, eq. 3.6, 3.7) and once-per-image updates at the finest level that covers a cell.
// One level with OccupancyParams::ewokBaseline() is the uniform baseline.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/grid/geometry.h"
#include "scrollgrid/occupancy/camera.h"
#include "scrollgrid/occupancy/log_odds.h"
#include "scrollgrid/occupancy/raycast.h"

namespace scrollgrid::occupancy {

using grid::Index3;
using grid::Point3;

// What a scroll does when the parent of a leaving cell has already left its level (large moves).
enum class ScrollPolicy : std::uint8_t {
  kRescue,   // send the value to the nearest ancestor still inside its window (default)
  kLiteral,  // Algorithm 1 as printed: drop it (an observed obstacle may become free)
};

struct OccupancyGridOptions {
  grid::GridConfig grid;
  OccupancyParams params = OccupancyParams::multires();
  RayCaster caster = RayCaster::kFinestBresenham;
  ScrollPolicy scroll_policy = ScrollPolicy::kRescue;
  // scrollTo keeps the window's height while the robot stays within this distance of the centre cell
  // (along z only): a vehicle that bobs around a cell boundary at its flight altitude does not scroll
  // every time it crosses it. 0 (the thesis): the robot's own finest cell is always the centre. At most a
  // quarter of the finest level's height, so the robot stays well inside it.
  double vertical_deadband_m = 0.0;
  // Sensor range for obstacles: a point farther than this from the sensor marks the cells of its ray up to
  // this distance free and no hit (a stereo camera's far disparities are below a pixel, and where nothing
  // lies within range, the sky, SGBM matches noise: docs/SIMULATOR.md, "no_truth"). 0 (the thesis): every
  // point is a hit, as far as the window reaches.
  double max_hit_range_m = 0.0;
  // integrateDisparity drops isolated disparities first (filterIsolatedDisparities with this support, in
  // camera.h): a matcher's single-pixel gross errors would each mark a cell in the air occupied. 0 (the
  // thesis): every valid pixel is a ray.
  int disparity_min_support = 0;
  // A hit also holds the unknown cells among the 26 around its end cell (in its level) against the misses
  // of the same image: they stay unknown. A surface seen at a grazing angle (a branch card edge-on, the
  // ground far ahead) gets a hit only every cell or two, and the rays ending further along it pass
  // through the cells it crosses in between, so without the guard they clear cells the surface lies in
  // (docs/results/safe_planner.md). Observed cells are not held: an occupied one held so stayed occupied
  // as long as its neighbour was seen, and a matcher's errors in front of surfaces thickened them.
  // false (the thesis): every cell a ray crosses is a miss.
  bool hit_guard = false;

  // Baseline uniform grid of REFERENCE.md: one level, ewok occupancy parameters.
  static OccupancyGridOptions uniformBaseline(int dim_cells, double cell_m);
  static OccupancyGridOptions multires(const Index3& dims_cells, int num_levels, double finest_cell_m);
  Status validate() const;
};

// One cell whose value changed state (free / unknown / occupied), with its value afterwards.
struct CellChange {
  std::int8_t level = 0;
  Index3 cell{0, 0, 0};
  std::uint8_t value = kUnknown;
};

struct ScrollReport {
  Index3 old_centre{0, 0, 0};
  Index3 new_centre{0, 0, 0};
  grid::LevelOffsets old_offsets{};
  grid::LevelOffsets new_offsets{};
  long long rescued = 0;         // values sent past a parent that had left its level (kRescue)
  long long lost_obstacles = 0;  // occupied values dropped inside the outer window (kLiteral only)
  long long discarded = 0;       // values whose whole region left the outer window
  // Active cells whose state changed by the fine-to-coarse max (a coarse cell inheriting an obstacle).
  std::vector<CellChange> state_changes;

  bool moved() const { return old_centre != new_centre; }
};

struct UpdateReport {
  int rays = 0;                     // rays cast (valid pixels or points, duplicates of an end cell skipped)
  int skipped = 0;                  // invalid pixels or non-finite points
  int isolated = 0;                 // valid pixels dropped by the isolated-disparity filter (also skipped)
  int cells_updated = 0;            // distinct cells updated once each
  int guarded = 0;                  // unknown cells next to a hit, without one of their own, left unknown
  std::vector<CellChange> flipped;  // cells whose state changed, with their new value
};

// Full state in the documented layout (docs/GRID.md): per level all cells, occluded ones too, in grid
// order (gx * dy + gy) * dz + gz with g = v - o^l.
struct GridState {
  grid::GridConfig config;
  grid::LevelOffsets offsets{};
  std::vector<std::uint8_t> cells;  // num_levels * dx * dy * dz
};

class OccupancyGrid {
 public:
  static Result<OccupancyGrid> create(const OccupancyGridOptions& options);

  const OccupancyGridOptions& options() const { return options_; }
  const grid::Geometry& geometry() const { return geometry_; }
  const OccupancyParams& params() const { return options_.params; }

  // --- scrolling (sec. 3.3, Algorithm 1) ---
  // Centres every level on the robot's finest cell (along z, not while the robot is within
  // vertical_deadband_m of the current centre cell). Fails, leaving the grid unchanged, on a non-finite
  // position or one beyond the representable range.
  Result<ScrollReport> scrollTo(const Point3& robot_position_m);
  // The same from the robot's finest cell; |c0| must be at most 2^28 per axis (checked, aborts otherwise).
  ScrollReport scrollToCentre(const Index3& c0);
  // Scrolls to offsets that centring produces (o^l = (c0 >> l) - d/2 for some c0), else an error.
  Result<ScrollReport> scrollToOffsets(const grid::LevelOffsets& offsets);

  // --- sensor updates (sec. 3.2) ---
  // Casts a ray per valid pixel from the camera centre; the camera must be inside the finest level (scroll
  // first). Bad input (size, camera model, non-finite pose) is rejected with the grid unchanged.
  Result<UpdateReport> integrateDisparity(const DisparityFrame& frame);
  // The same for points in the world frame seen from sensor_origin_m.
  Result<UpdateReport> integratePoints(const Point3& sensor_origin_m, std::span<const Point3> points_m);

  // --- cell access ---
  std::uint8_t value(int level, const Index3& cell) const {
    return cells_[geometry_.levelIndex(level, cell)];
  }
  CellState state(int level, const Index3& cell) const { return params().state(value(level, cell)); }
  // The owner cell of the finest cell v0 and its value; level -1 outside the outer window.
  int ownerOf(const Index3& v0, Index3* owner_cell) const;
  // Value at a world point: its owner cell's, unknown outside the grid.
  std::uint8_t valueAt(const Point3& p_m) const;
  // The distance from p to the nearest space within radius_m of it that the grid has not seen free: the
  // volume of an occupied cell, or of an unknown one (outside the grid too) unless free_anyway holds at
  // the centre of the finest cell concerned. Exact on the cells' volumes (each owner cell is probed through
  // the finest cells it covers); radius_m when all is free, 0 for a non-finite p. The planner's safe stop.
  double unseenDistanceM(const Point3& p_m, double radius_m,
                         const std::function<bool(const Point3&)>& free_anyway = {}) const;
  // Raw write to an active cell (tests and tools); an error if the cell is not active at that level.
  Status setValue(int level, const Index3& cell, std::uint8_t value);
  // Storage of one level in circular-buffer order (geometry().wrapIndex).
  std::span<const std::uint8_t> levelCells(int level) const {
    return {cells_.data() + static_cast<std::size_t>(level) * geometry_.cellsPerLevel(),
            geometry_.cellsPerLevel()};
  }

  // --- state export / import (keyframes) ---
  GridState exportState() const;
  // Replaces the whole state; the configuration must match. Validated before anything changes.
  Status importState(const GridState& state);

  // Bytes this object allocates for cells, flags and scratch.
  std::size_t allocatedBytes() const;

 private:
  OccupancyGrid(const OccupancyGridOptions& options, const grid::Geometry& geometry);

  // The centre c0 of offsets that centring produces, else an error (range checked without overflow).
  Result<Index3> centreOfOffsets(const grid::LevelOffsets& offsets) const;
  void markHit(int level, const Index3& cell);
  // end_m, or where the ray to it reaches max_hit_range_m (*hit false) when it lies beyond.
  Point3 withinHitRange(const Point3& origin_m, const Point3& end_m, bool* hit) const;
  // Marks the cells from the origin to end_m free and end_m's cell a hit (else free too).
  void castOne(const Point3& origin_m, const Point3& end_m, bool hit, UpdateReport* report);
  void applyMarks(UpdateReport* report);
  void maxInto(int level, const Index3& cell, std::uint8_t v, ScrollReport* report);

  OccupancyGridOptions options_;
  grid::Geometry geometry_;
  std::vector<std::uint8_t> cells_;      // all levels, level-major, circular order within a level
  std::vector<std::uint8_t> flags_;      // per image: 0 untouched, kMissFlag, kGuardFlag, kHitFlag
  std::vector<std::uint32_t> touched_;   // levelIndex of every flagged cell, in first-touch order
  std::vector<std::uint64_t> end_keys_;  // scratch for skipping duplicate end cells along an image row
  std::vector<float> filtered_;          // scratch: the image after the isolated-disparity filter
};

}  // namespace scrollgrid::occupancy
