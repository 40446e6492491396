#include "scrollgrid/planning/corridor_search.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "scrollgrid/base/check.h"

namespace scrollgrid::planning {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kGoalSearchRadiusM = 2.0;
constexpr double kStartRelaxRadiusM = 1.5;

}  // namespace

Status SearchOptions::validate() const {
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    return Status::invalid("resolution_m must be > 0");
  if (!(clearance_m >= 0.0) || !std::isfinite(clearance_m))
    return Status::invalid("clearance_m must be >= 0");
  if (!(preferred_clearance_m > 0.0)) return Status::invalid("preferred_clearance_m must be > 0");
  if (!(clearance_weight >= 0.0)) return Status::invalid("clearance_weight must be >= 0");
  if (!(horizontal_margin_m >= 0.0) || !(vertical_margin_m >= 0.0))
    return Status::invalid("margins must be >= 0");
  if (max_cells_per_axis < 2 || max_cells_per_axis > 1024)
    return Status::invalid("max_cells_per_axis in [2, 1024]");
  if (max_expansions < 1) return Status::invalid("max_expansions must be >= 1");
  return Status::ok();
}

CorridorSearch::CorridorSearch(const SearchOptions& options) : options_(options) {
  const Status s = options.validate();
  SCROLLGRID_CHECK(s.isOk(), s.message().c_str());
  const int r = static_cast<int>(std::ceil(kGoalSearchRadiusM / options.resolution_m));
  for (int x = -r; x <= r; ++x)
    for (int y = -r; y <= r; ++y)
      for (int z = -r; z <= r; ++z) {
        const Eigen::Vector3i o(x, y, z);
        if (o.cast<double>().norm() * options.resolution_m <= kGoalSearchRadiusM) goal_offsets_.push_back(o);
      }
  std::stable_sort(
      goal_offsets_.begin(), goal_offsets_.end(),
      [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) { return a.squaredNorm() < b.squaredNorm(); });
}

Eigen::Vector3i CorridorSearch::cellOf(int index) const {
  const int dz = box_.dims.z(), dy = box_.dims.y();
  return Eigen::Vector3i(index / (dy * dz), (index / dz) % dy, index % dz);
}

Eigen::Vector3d CorridorSearch::positionOf(int index) const {
  return box_.lo + cellOf(index).cast<double>() * options_.resolution_m;
}

float CorridorSearch::distanceOf(const DistanceField& field, int index) {
  float& d = dist_[index];
  if (std::isnan(d)) {
    d = static_cast<float>(field.distanceAt(positionOf(index), nullptr));
    ++queries_;
  }
  return d;
}

bool CorridorSearch::blocked(const DistanceField& field, int index) {
  if (!avoid_m_.empty()) {
    const Eigen::Vector3d p = positionOf(index);
    if ((p - start_m_).norm() > kStartRelaxRadiusM) {
      for (const Eigen::Vector3d& a : avoid_m_)
        if ((p - a).norm() < avoid_radius_m_) return true;
    }
  }
  const double d = distanceOf(field, index);
  if (d >= options_.clearance_m) return false;
  // Near the start, allow what does not get closer than the start already is.
  return !((positionOf(index) - start_m_).norm() <= kStartRelaxRadiusM && d >= start_distance_m_ - 1e-3);
}

bool CorridorSearch::segmentClear(const DistanceField& field, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * options_.resolution_m))));
  for (int i = 1; i <= n; ++i) {
    const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(i) / n);
    const double d = field.distanceAt(p, nullptr);
    ++queries_;
    if (d >= options_.clearance_m) continue;
    if ((p - start_m_).norm() <= kStartRelaxRadiusM && d >= start_distance_m_ - 1e-3) continue;
    return false;
  }
  return true;
}

SearchResult CorridorSearch::search(const DistanceField& field, const Eigen::Vector3d& start_m,
                                    const Eigen::Vector3d& goal_m,
                                    std::chrono::steady_clock::time_point deadline, double margin_scale) {
  SearchResult out;
  if (!start_m.allFinite() || !goal_m.allFinite()) return out;
  const double res = options_.resolution_m;
  const double h_margin = options_.horizontal_margin_m * std::max(1.0, margin_scale);
  const Eigen::Vector3d margin(h_margin, h_margin, options_.vertical_margin_m);
  Eigen::Vector3d lo = start_m.cwiseMin(goal_m) - margin;
  const Eigen::Vector3d hi = start_m.cwiseMax(goal_m) + margin;
  Eigen::Vector3i dims;
  for (int a = 0; a < 3; ++a) {
    dims[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / res)) + 1;
    if (dims[a] > options_.max_cells_per_axis) {  // too far apart: centre the box on the start's side
      dims[a] = options_.max_cells_per_axis;
    }
  }
  // Align the lattice on the start so that the start is a node.
  for (int a = 0; a < 3; ++a) lo[a] = start_m[a] - std::round((start_m[a] - lo[a]) / res) * res;
  box_ = Box{lo, dims};
  const int n = dims.x() * dims.y() * dims.z();
  dist_.assign(n, std::numeric_limits<float>::quiet_NaN());
  g_.assign(n, kInf);
  parent_.assign(n, -1);
  closed_.assign(n, 0);
  heap_.clear();
  queries_ = 0;
  start_m_ = start_m;
  start_distance_m_ = field.distanceAt(start_m, nullptr);
  ++queries_;

  auto clampCell = [&](const Eigen::Vector3d& p) {
    Eigen::Vector3i c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::lround((p[a] - lo[a]) / res)), 0, dims[a] - 1);
    return c;
  };
  const int start = indexOf(clampCell(start_m));
  int goal = -1;
  const Eigen::Vector3i goal_cell = clampCell(goal_m);
  for (const Eigen::Vector3i& o : goal_offsets_) {
    const Eigen::Vector3i c = goal_cell + o;
    if ((c.array() < 0).any() || (c.array() >= dims.array()).any()) continue;
    if (!blocked(field, indexOf(c))) {
      goal = indexOf(c);
      break;
    }
  }
  const Eigen::Vector3d goal_p = goal >= 0 ? positionOf(goal) : goal_m;

  auto heuristic = [&](int i) { return static_cast<float>((positionOf(i) - goal_p).norm()); };
  auto cmp = [](const std::pair<float, std::int32_t>& a, const std::pair<float, std::int32_t>& b) {
    return a.first > b.first;
  };
  g_[start] = 0.0f;
  heap_.emplace_back(heuristic(start), start);
  int best = start;
  float best_h = heuristic(start);
  int expansions = 0;
  bool found = false;
  const double pref = options_.preferred_clearance_m, wclr = options_.clearance_weight;
  while (!heap_.empty() && expansions < options_.max_expansions) {
    std::pop_heap(heap_.begin(), heap_.end(), cmp);
    const int cur = heap_.back().second;
    heap_.pop_back();
    if (closed_[cur]) continue;
    closed_[cur] = 1;
    ++expansions;
    if ((expansions & 127) == 0 && std::chrono::steady_clock::now() > deadline) {
      out.timed_out = true;
      break;
    }
    const float h = heuristic(cur);
    if (h < best_h) {
      best_h = h;
      best = cur;
    }
    if (cur == goal) {
      found = true;
      break;
    }
    const Eigen::Vector3i c = cellOf(cur);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const Eigen::Vector3i nc = c + Eigen::Vector3i(dx, dy, dz);
          if ((nc.array() < 0).any() || (nc.array() >= dims.array()).any()) continue;
          const int ni = indexOf(nc);
          if (closed_[ni] || blocked(field, ni)) continue;
          const double d = distanceOf(field, ni);
          const double pen = d < pref ? (1.0 - d / pref) : 0.0;
          const double step = res * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          const float g = g_[cur] + static_cast<float>(step * (1.0 + wclr * pen * pen));
          if (g < g_[ni]) {
            g_[ni] = g;
            parent_[ni] = cur;
            heap_.emplace_back(g + heuristic(ni), ni);
            std::push_heap(heap_.begin(), heap_.end(), cmp);
          }
        }
  }
  const int end = found ? goal : best;
  std::vector<Eigen::Vector3d> raw;
  for (int i = end; i >= 0; i = parent_[i]) raw.push_back(positionOf(i));
  std::reverse(raw.begin(), raw.end());
  raw.front() = start_m;
  // Shortcut: from each kept point, jump to the farthest following node in clear line of sight.
  std::vector<Eigen::Vector3d>& path = out.path_m;
  path.push_back(raw.front());
  std::size_t i = 0;
  while (i + 1 < raw.size()) {
    std::size_t j = i + 1;
    while (j + 1 < raw.size() && segmentClear(field, raw[i], raw[j + 1])) ++j;
    path.push_back(raw[j]);
    i = j;
  }
  out.found = found;
  out.expansions = expansions;
  out.queries = queries_;
  return out;
}

double polylineLengthM(const std::vector<Eigen::Vector3d>& path_m) {
  double len = 0.0;
  for (std::size_t i = 1; i < path_m.size(); ++i) len += (path_m[i] - path_m[i - 1]).norm();
  return len;
}

Eigen::Vector3d pointAlong(const std::vector<Eigen::Vector3d>& path_m, double s_m) {
  SCROLLGRID_CHECK(!path_m.empty(), "pointAlong: empty path");
  if (s_m <= 0.0) return path_m.front();
  for (std::size_t i = 1; i < path_m.size(); ++i) {
    const double seg = (path_m[i] - path_m[i - 1]).norm();
    if (s_m <= seg && seg > 0.0) return path_m[i - 1] + (path_m[i] - path_m[i - 1]) * (s_m / seg);
    s_m -= seg;
  }
  return path_m.back();
}

}  // namespace scrollgrid::planning
