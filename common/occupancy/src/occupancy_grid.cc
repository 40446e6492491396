#include "scrollgrid/occupancy/occupancy_grid.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "scrollgrid/grid/box.h"

namespace scrollgrid::occupancy {
namespace {

using grid::Box;
using grid::coveredBox;
using grid::windowBox;

// Within an image flags only grow: a hit wins over a guard, a guard over a miss, whatever the rays' order.
constexpr std::uint8_t kMissFlag = 1;
constexpr std::uint8_t kGuardFlag = 2;  // unknown, next to a hit (hit_guard): the cell stays unknown
constexpr std::uint8_t kHitFlag = 3;

// Robot positions beyond this many finest cells from the origin are refused (int headroom for shifts).
constexpr double kMaxAbsFineCells = 1 << 28;

// Visits every cell of every level in the state layout: fn(k, i) with k the position in GridState::cells
// (level-major, then grid order (gx * dy + gy) * dz + gz) and i its levelIndex in storage.
template <class Fn>
void forEachInStateOrder(const grid::Geometry& geometry, Fn&& fn) {
  const Index3& d = geometry.dims();
  std::size_t k = 0;
  for (int l = 0; l < geometry.numLevels(); ++l) {
    const Index3& o = geometry.offset(l);
    for (int gx = 0; gx < d.x(); ++gx)
      for (int gy = 0; gy < d.y(); ++gy)
        for (int gz = 0; gz < d.z(); ++gz)
          fn(k++, geometry.levelIndex(l, Index3(o.x() + gx, o.y() + gy, o.z() + gz)));
  }
}

std::string describe(const Index3& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

}  // namespace

// ---------------------------------------------------------------------------------------------------
// Options

OccupancyGridOptions OccupancyGridOptions::uniformBaseline(int dim_cells, double cell_m) {
  OccupancyGridOptions o;
  o.grid.num_levels = 1;
  o.grid.dims_cells = Index3::Constant(dim_cells);
  o.grid.finest_cell_m = cell_m;
  o.params = OccupancyParams::ewokBaseline();
  return o;
}

OccupancyGridOptions OccupancyGridOptions::multires(const Index3& dims_cells, int num_levels,
                                                    double finest_cell_m) {
  OccupancyGridOptions o;
  o.grid.num_levels = num_levels;
  o.grid.dims_cells = dims_cells;
  o.grid.finest_cell_m = finest_cell_m;
  o.params = OccupancyParams::multires();
  return o;
}

Status OccupancyGridOptions::validate() const {
  if (Status s = grid.validate(); !s) return s;
  if (Status s = params.validate(); !s) return s;
  const double max_deadband_m = grid.finest_cell_m * grid.dims_cells.z() / 4.0;
  if (!(vertical_deadband_m >= 0.0 && vertical_deadband_m <= max_deadband_m)) {
    std::ostringstream why;
    why << "occupancy grid: vertical_deadband_m must be in [0, " << max_deadband_m
        << "] (a quarter of the finest level's height), got " << vertical_deadband_m;
    return Status::invalid(why.str());
  }
  if (disparity_min_support < 0 || disparity_min_support > 8) {
    return Status::invalid("occupancy grid: disparity_min_support must be in [0, 8] neighbours");
  }
  if (!(max_hit_range_m >= 0.0) || !std::isfinite(max_hit_range_m)) {
    return Status::invalid("occupancy grid: max_hit_range_m must be >= 0 (0: unlimited) and finite");
  }
  if (grid.num_levels > 1 && (params.free_below != kUnknown || params.occupied_above != kUnknown)) {
    return Status::invalid(
        "occupancy params: a multiresolution grid needs the state thresholds at 128 (eq. 3.6 keeps states "
        "only "
        "there)");
  }
  return Status::ok();
}

// ---------------------------------------------------------------------------------------------------
// Construction

Result<OccupancyGrid> OccupancyGrid::create(const OccupancyGridOptions& options) {
  if (Status s = options.validate(); !s) return s;
  Result<grid::Geometry> geometry = grid::Geometry::create(options.grid);
  if (!geometry) return geometry.status();
  return OccupancyGrid(options, geometry.value());
}

OccupancyGrid::OccupancyGrid(const OccupancyGridOptions& options, const grid::Geometry& geometry)
    : options_(options),
      geometry_(geometry),
      cells_(geometry.totalCells(), kUnknown),
      flags_(geometry.totalCells(), 0) {
  // Initial state: active cells unknown, occluded cells 0.
  for (int l = 1; l < geometry_.numLevels(); ++l) {
    grid::forEachCell(coveredBox(geometry_.offset(l - 1), geometry_.dims()),
                      [&](const Index3& v) { cells_[geometry_.levelIndex(l, v)] = kOccludedValue; });
  }
  touched_.reserve(1 << 16);
}

std::size_t OccupancyGrid::allocatedBytes() const {
  return cells_.capacity() + flags_.capacity() + touched_.capacity() * sizeof(std::uint32_t) +
         end_keys_.capacity() * sizeof(std::uint64_t);
}

// ---------------------------------------------------------------------------------------------------
// Scrolling (Algorithm 1 with the rescue of INTERPRETATION.md)

Result<ScrollReport> OccupancyGrid::scrollTo(const Point3& robot_position_m) {
  if (!robot_position_m.allFinite()) return Status::invalid("scroll: robot position is not finite");
  const Point3 cells = robot_position_m * geometry_.finestCellInv();
  if (cells.cwiseAbs().maxCoeff() > kMaxAbsFineCells) {
    std::ostringstream why;
    why << "scroll: robot position (" << robot_position_m.transpose()
        << ") m is beyond the representable range of " << kMaxAbsFineCells * geometry_.finestCellM() << " m";
    return Status::invalid(why.str());
  }
  Index3 c0 = grid::fineCellOf(robot_position_m, geometry_.finestCellInv());
  if (options_.vertical_deadband_m > 0.0) {
    const int current = geometry_.centreCell().z();
    const double r0 = geometry_.finestCellM();
    const double centre_z_m = (current + 0.5) * r0;
    if (std::abs(robot_position_m.z() - centre_z_m) <= 0.5 * r0 + options_.vertical_deadband_m)
      c0.z() = current;
  }
  return scrollToCentre(c0);
}

Result<Index3> OccupancyGrid::centreOfOffsets(const grid::LevelOffsets& offsets) const {
  Index3 c0;
  for (int a = 0; a < 3; ++a) {
    const long long c = static_cast<long long>(offsets[0][a]) + geometry_.dims()[a] / 2;  // no int overflow
    if (std::llabs(c) > static_cast<long long>(kMaxAbsFineCells)) {
      return Status::invalid("offsets " + describe(offsets[0]) + " are beyond the representable range");
    }
    c0[a] = static_cast<int>(c);
  }
  const grid::LevelOffsets expected = geometry_.offsetsFor(c0);
  for (int l = 0; l < geometry_.numLevels(); ++l) {
    if (offsets[l] != expected[l]) {
      return Status::invalid("offsets of level " + std::to_string(l) + " " + describe(offsets[l]) +
                             " are not centred with level 0 (expected " + describe(expected[l]) + ")");
    }
  }
  return c0;
}

Result<ScrollReport> OccupancyGrid::scrollToOffsets(const grid::LevelOffsets& offsets) {
  Result<Index3> c0 = centreOfOffsets(offsets);
  if (!c0) return Status::invalid("scroll: " + c0.status().message());
  return scrollToCentre(c0.value());
}

void OccupancyGrid::maxInto(int level, const Index3& cell, std::uint8_t v, ScrollReport* report) {
  std::uint8_t& dst = cells_[geometry_.levelIndex(level, cell)];
  if (v <= dst) return;
  const CellState before = params().state(dst);
  dst = v;
  if (params().state(v) != before) {
    report->state_changes.push_back({static_cast<std::int8_t>(level), cell, v});
  }
}

ScrollReport OccupancyGrid::scrollToCentre(const Index3& c0) {
  SCROLLGRID_CHECK(c0.cast<double>().cwiseAbs().maxCoeff() <= kMaxAbsFineCells,
                   "scrollToCentre: centre beyond the representable range (use scrollTo to validate input)");
  ScrollReport report;
  report.old_centre = geometry_.centreCell();
  report.new_centre = c0;
  report.old_offsets = geometry_.offsets();
  report.new_offsets = geometry_.offsetsFor(c0);
  if (!report.moved()) return report;

  const grid::LevelOffsets& old_o = report.old_offsets;
  const grid::LevelOffsets& new_o = report.new_offsets;
  const Index3& d = geometry_.dims();
  const int top = geometry_.coarsestLevel();
  // Indexing goes through levelIndex only (offset independent), inside tests through these boxes.
  auto newWindow = [&](int l) { return windowBox(new_o[l], d); };

  // Coarsest level: its leaving cells leave the map; entering cells start unknown.
  grid::forEachCellInDifference(newWindow(top), windowBox(old_o[top], d),
                                [&](const Index3& v) { cells_[geometry_.levelIndex(top, v)] = kUnknown; });

  for (int l = top - 1; l >= 0; --l) {
    const Box old_window = windowBox(old_o[l], d);
    const Box new_window = newWindow(l);
    // Fine-to-coarse (eq. 3.7) for the cells leaving level l. Coarser levels already hold their new offsets.
    grid::forEachCellInDifference(old_window, new_window, [&](const Index3& v) {
      const std::uint8_t value = cells_[geometry_.levelIndex(l, v)];
      if (value == kOccludedValue) return;  // max with 0 changes nothing
      const Index3 parent = grid::parentOf(v);
      if (newWindow(l + 1).contains(parent)) {
        maxInto(l + 1, parent, value, &report);
        return;
      }
      // The parent left its level in this scroll (a move larger than the margin of level l inside l+1).
      int k = l + 2;
      while (k <= top && !newWindow(k).contains(grid::parentOf(v, k - l))) ++k;
      if (k > top) {
        ++report.discarded;
      } else if (options_.scroll_policy == ScrollPolicy::kRescue) {
        maxInto(k, grid::parentOf(v, k - l), value, &report);
        ++report.rescued;
      } else if (params().state(value) == CellState::kOccupied) {
        ++report.lost_obstacles;
      }
    });
    // Coarse-to-fine (eq. 3.6) for the cells entering level l. Their parents are inside level l+1 (nesting)
    // and active before the clearing below, because a child of theirs was outside the old window l.
    grid::forEachCellInDifference(new_window, old_window, [&](const Index3& v) {
      cells_[geometry_.levelIndex(l, v)] =
          coarseToFine(cells_[geometry_.levelIndex(l + 1, grid::parentOf(v))]);
    });
  }

  // Coarse cells that the new finer window covers entirely, and the old one did not, are cleared to 0.
  for (int l = 1; l <= top; ++l) {
    grid::forEachCellInDifference(
        coveredBox(new_o[l - 1], d), coveredBox(old_o[l - 1], d),
        [&](const Index3& v) { cells_[geometry_.levelIndex(l, v)] = kOccludedValue; });
  }
  // A state change recorded on a cell that is now occluded is not a change of the map.
  std::erase_if(report.state_changes, [&](const CellChange& c) {
    return c.level > 0 && coveredBox(new_o[c.level - 1], d).contains(c.cell);
  });

  geometry_.setCentre(c0);
  return report;
}

// ---------------------------------------------------------------------------------------------------
// Sensor updates

void OccupancyGrid::markHit(int level, const Index3& cell) {
  const std::size_t i = geometry_.levelIndex(level, cell);
  if (flags_[i] == 0) touched_.push_back(static_cast<std::uint32_t>(i));
  flags_[i] = kHitFlag;
  if (!options_.hit_guard) return;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        const Index3 n(cell.x() + dx, cell.y() + dy, cell.z() + dz);
        if (!geometry_.isInside(level, n)) continue;
        const std::size_t j = geometry_.levelIndex(level, n);
        if (params().state(cells_[j]) != CellState::kUnknown) continue;
        if (flags_[j] == 0) touched_.push_back(static_cast<std::uint32_t>(j));
        if (flags_[j] < kGuardFlag) flags_[j] = kGuardFlag;
      }
    }
  }
}

Point3 OccupancyGrid::withinHitRange(const Point3& origin_m, const Point3& end_m, bool* hit) const {
  const double range = options_.max_hit_range_m;
  const Point3 ray = end_m - origin_m;
  *hit = range <= 0.0 || ray.squaredNorm() <= range * range;
  return *hit ? end_m : Point3(origin_m + ray * (range / ray.norm()));
}

void OccupancyGrid::castOne(const Point3& origin_m, const Point3& end_m, bool hit, UpdateReport* report) {
  int end_level = -1;
  Index3 end_cell;
  // The visitor runs once per cell along every ray: keep it inline.
  std::uint8_t* const flags = flags_.data();
  const auto markMiss = [&](int level, const Index3& cell) __attribute__((always_inline)) {
    const std::size_t i = geometry_.levelIndex(level, cell);
    if (flags[i] == 0) {
      flags[i] = kMissFlag;
      touched_.push_back(static_cast<std::uint32_t>(i));
    }
  };
  const bool end_inside =
      castRay(geometry_, options_.caster, origin_m, end_m, markMiss, &end_level, &end_cell);
  if (end_inside) {
    if (hit) {
      markHit(end_level, end_cell);
    } else {
      markMiss(end_level, end_cell);
    }
  }
  ++report->rays;
}

void OccupancyGrid::applyMarks(UpdateReport* report) {
  const std::size_t n = geometry_.cellsPerLevel();
  const Index3& mask = Index3(geometry_.dims().array() - 1);
  const int shift_z = std::countr_zero(static_cast<unsigned>(geometry_.dims().z()));
  const int shift_y = std::countr_zero(static_cast<unsigned>(geometry_.dims().y()));
  for (const std::uint32_t i : touched_) {
    std::uint8_t& v = cells_[i];
    const std::uint8_t before = v;
    const std::uint8_t flag = flags_[i];
    flags_[i] = 0;
    if (flag == kGuardFlag) {
      ++report->guarded;
      continue;
    }
    v = flag == kHitFlag ? params().applyHit(v) : params().applyMiss(v);
    if (params().state(v) != params().state(before)) {
      // Invert the circular index: the world cell is o + ((wrapped - o) & (d - 1)) per axis.
      const int level = static_cast<int>(i / n);
      const std::size_t w = i % n;
      const Index3 wrapped(static_cast<int>(w >> (shift_y + shift_z)),
                           static_cast<int>((w >> shift_z) & mask.y()), static_cast<int>(w & mask.z()));
      const Index3& o = geometry_.offset(level);
      const Index3 cell(o.x() + ((wrapped.x() - o.x()) & mask.x()),
                        o.y() + ((wrapped.y() - o.y()) & mask.y()),
                        o.z() + ((wrapped.z() - o.z()) & mask.z()));
      report->flipped.push_back({static_cast<std::int8_t>(level), cell, v});
    }
  }
  report->cells_updated = static_cast<int>(touched_.size()) - report->guarded;
  touched_.clear();
}

Result<UpdateReport> OccupancyGrid::integrateDisparity(const DisparityFrame& frame) {
  if (Status s = frame.validate(); !s) return s;
  const Point3 origin = frame.world_T_camera.translation();
  if (!geometry_.isInside(0, geometry_.cellOf(0, origin))) {
    return Status::invalid("disparity update: the camera at (" + describe(geometry_.cellOf(0, origin)) +
                           " fine cells) is outside the finest level; scroll the grid to the robot first");
  }
  const StereoCameraModel& cam = frame.camera;
  const int w = cam.width_px;
  const Eigen::Matrix3d r = frame.world_T_camera.linear();
  const double inv_f = 1.0 / cam.focal_px;
  const double fb = cam.focal_px * cam.baseline_m;
  // Rays to the same finest end cell inside the grid are identical for the finest Bresenham (it depends on
  // integer end cells only): skip one when its left or upper neighbour pixel ended in the same cell.
  const bool skip_duplicates = options_.caster == RayCaster::kFinestBresenham;
  constexpr std::uint64_t kNoKey = ~0ULL;
  end_keys_.assign(static_cast<std::size_t>(w), kNoKey);
  const Index3 outer_lo = geometry_.fineLo(geometry_.coarsestLevel());
  const Index3 outer_hi = geometry_.fineHi(geometry_.coarsestLevel());

  UpdateReport report;
  std::span<const float> image = frame.disparity_px;
  if (options_.disparity_min_support > 0) {
    report.isolated = filterIsolatedDisparities(image, cam, options_.disparity_min_support, &filtered_);
    image = filtered_;
  }
  // World direction of pixel (u, v) per unit depth: r * ((u - cx) / f, (v - cy) / f, 1).
  const Eigen::Vector3d du = r.col(0) * inv_f;
  const double inv_r0 = geometry_.finestCellInv();
  constexpr double kMaxKeyCells = 1 << 30;  // beyond, floor to int is undefined: such ends get no key
  for (int v = 0; v < cam.height_px; ++v) {
    std::uint64_t left_key = kNoKey;
    const Eigen::Vector3d row_dir = r.col(2) + r.col(1) * ((v - cam.cy_px) * inv_f) - du * cam.cx_px;
    const float* row = image.data() + static_cast<std::size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      const float disparity = row[u];
      std::uint64_t key = kNoKey;
      if (!cam.isValidDisparity(disparity)) {
        ++report.skipped;
      } else {
        bool hit = true;
        const Point3 end = withinHitRange(origin, origin + (row_dir + du * u) * (fb / disparity), &hit);
        const Point3 q = end * inv_r0;
        if (skip_duplicates && q.cwiseAbs().maxCoeff() < kMaxKeyCells) {
          const Index3 c(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
          if ((c.array() >= outer_lo.array()).all() && (c.array() < outer_hi.array()).all()) {
            key = (static_cast<std::uint64_t>(c.x() - outer_lo.x()) << 42) |
                  (static_cast<std::uint64_t>(c.y() - outer_lo.y()) << 21) |
                  static_cast<std::uint64_t>(c.z() - outer_lo.z());
            if (!hit) key |= 1ULL << 63;  // a free ray is not a hit ray to the same cell
          }
        }
        if (key == kNoKey || (key != left_key && key != end_keys_[u])) castOne(origin, end, hit, &report);
      }
      left_key = key;
      end_keys_[u] = key;
    }
  }
  applyMarks(&report);
  return report;
}

Result<UpdateReport> OccupancyGrid::integratePoints(const Point3& sensor_origin_m,
                                                    std::span<const Point3> points_m) {
  if (!sensor_origin_m.allFinite()) return Status::invalid("point update: sensor origin is not finite");
  if (!geometry_.isInside(0, geometry_.cellOf(0, sensor_origin_m))) {
    return Status::invalid("point update: the sensor is outside the finest level; scroll the grid first");
  }
  UpdateReport report;
  for (const Point3& p : points_m) {
    if (!p.allFinite()) {
      ++report.skipped;
      continue;
    }
    bool hit = true;
    const Point3 end = withinHitRange(sensor_origin_m, p, &hit);
    castOne(sensor_origin_m, end, hit, &report);
  }
  applyMarks(&report);
  return report;
}

// ---------------------------------------------------------------------------------------------------
// Cell access and state

int OccupancyGrid::ownerOf(const Index3& v0, Index3* owner_cell) const {
  const int level = geometry_.ownerLevel(v0);
  if (level >= 0 && owner_cell != nullptr) *owner_cell = grid::parentOf(v0, level);
  return level;
}

std::uint8_t OccupancyGrid::valueAt(const Point3& p_m) const {
  if (!p_m.allFinite() || (p_m * geometry_.finestCellInv()).cwiseAbs().maxCoeff() > kMaxAbsFineCells) {
    return kUnknown;
  }
  Index3 owner;
  const int level = ownerOf(grid::fineCellOf(p_m, geometry_.finestCellInv()), &owner);
  return level < 0 ? kUnknown : value(level, owner);
}

double OccupancyGrid::unseenDistanceM(const Point3& p_m, double radius_m,
                                      const std::function<bool(const Point3&)>& free_anyway) const {
  if (!p_m.allFinite() || !(radius_m >= 0.0)) return 0.0;
  const double inv = geometry_.finestCellInv(), r0 = geometry_.finestCellM();
  if ((p_m.cwiseAbs().array() + radius_m).maxCoeff() * inv > kMaxAbsFineCells) return 0.0;
  const Index3 lo = grid::fineCellOf(p_m.array() - radius_m, inv);
  const Index3 hi = grid::fineCellOf(p_m.array() + radius_m, inv);
  // Squared distance from p to the finest cell c's extent along axis a.
  auto gap2 = [&](int a, int c) {
    const double g = std::max({0.0, c * r0 - p_m[a], p_m[a] - (c + 1) * r0});
    return g * g;
  };
  double best2 = radius_m * radius_m;
  for (int x = lo.x(); x <= hi.x(); ++x) {
    const double dx2 = gap2(0, x);
    if (dx2 >= best2) continue;
    for (int y = lo.y(); y <= hi.y(); ++y) {
      const double dxy2 = dx2 + gap2(1, y);
      if (dxy2 >= best2) continue;
      for (int z = lo.z(); z <= hi.z(); ++z) {
        const double d2 = dxy2 + gap2(2, z);
        if (d2 >= best2) continue;
        Index3 owner;
        const int level = ownerOf(Index3(x, y, z), &owner);
        const CellState s = level < 0 ? CellState::kUnknown : state(level, owner);
        if (s == CellState::kFree) continue;
        if (s == CellState::kUnknown && free_anyway && free_anyway(Point3(x + 0.5, y + 0.5, z + 0.5) * r0))
          continue;
        best2 = d2;
      }
    }
  }
  return std::sqrt(best2);
}

Status OccupancyGrid::setValue(int level, const Index3& cell, std::uint8_t value) {
  if (level < 0 || level >= geometry_.numLevels()) {
    return Status::invalid("setValue: level " + std::to_string(level) + " out of range");
  }
  if (!geometry_.isActive(level, cell)) {
    return Status::invalid("setValue: cell " + describe(cell) + " is not active at level " +
                           std::to_string(level));
  }
  cells_[geometry_.levelIndex(level, cell)] = value;
  return Status::ok();
}

GridState OccupancyGrid::exportState() const {
  GridState s;
  s.config = geometry_.config();
  s.offsets = geometry_.offsets();
  s.cells.resize(geometry_.totalCells());
  forEachInStateOrder(geometry_, [&](std::size_t k, std::size_t i) { s.cells[k] = cells_[i]; });
  return s;
}

Status OccupancyGrid::importState(const GridState& s) {
  const grid::GridConfig& mine = geometry_.config();
  if (s.config.num_levels != mine.num_levels || s.config.dims_cells != mine.dims_cells ||
      s.config.finest_cell_m != mine.finest_cell_m) {
    return Status::invalid("importState: the state's grid configuration differs from this grid's");
  }
  if (s.cells.size() != geometry_.totalCells()) {
    return Status::invalid("importState: " + std::to_string(s.cells.size()) + " cells, expected " +
                           std::to_string(geometry_.totalCells()));
  }
  Result<Index3> c0 = centreOfOffsets(s.offsets);
  if (!c0) return Status::invalid("importState: " + c0.status().message());
  geometry_.setCentre(c0.value());
  forEachInStateOrder(geometry_, [&](std::size_t k, std::size_t i) { cells_[i] = s.cells[k]; });
  return Status::ok();
}

}  // namespace scrollgrid::occupancy
