#include "scrollgrid/sim/mission.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <sstream>
#include <vector>

namespace scrollgrid::sim {

Status MissionParams::validate() const {
  std::ostringstream why;
  if (!(std::isfinite(altitude_m) && altitude_m > 0.0))
    why << "altitude_m must be positive, got " << altitude_m;
  else if (!(std::isfinite(margin_m) && margin_m >= 0.0))
    why << "margin_m must be >= 0, got " << margin_m;
  else if (!(std::isfinite(min_clearance_m) && min_clearance_m >= 0.0))
    why << "min_clearance_m must be >= 0, got " << min_clearance_m;
  else if (y_m && !std::isfinite(*y_m))
    why << "y_m must be finite";
  else if (!(lateral_lo >= 0.0 && lateral_lo <= lateral_hi && lateral_hi <= 1.0))
    why << "need 0 <= lateral_lo <= lateral_hi <= 1";
  else if (!(std::isfinite(search_step_m) && search_step_m > 0.0))
    why << "search_step_m must be positive, got " << search_step_m;
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("mission params: " + s);
}

double Mission::headingRad() const { return std::atan2(goal_m.y() - start_m.y(), goal_m.x() - start_m.x()); }

Result<Mission> makeMission(const Forest& forest, const MissionParams& params) {
  if (Status s = params.validate(); !s) return s;
  const double side = forest.sideM();
  double y0 = 0.0;
  if (params.y_m) {
    y0 = *params.y_m;
  } else {
    std::mt19937_64 rng(params.seed);
    y0 = std::uniform_real_distribution<double>(params.lateral_lo * side, params.lateral_hi * side)(rng);
  }
  auto clear = [&](const Point3& p) { return forest.clearanceM(p) >= params.min_clearance_m; };
  const int max_steps = static_cast<int>(std::ceil(side / params.search_step_m)) + 1;
  for (int k = 0; k <= max_steps; ++k) {
    for (int sign : {1, -1}) {
      if (k == 0 && sign < 0) continue;
      const double y = y0 + sign * k * params.search_step_m;
      if (y < 0.0 || y > side) continue;
      Mission m;
      m.start_m = Point3(-params.margin_m, y, params.altitude_m);
      m.goal_m = Point3(side + params.margin_m, y, params.altitude_m);
      if (clear(m.start_m) && clear(m.goal_m)) return m;
    }
  }
  return Status::invalid("mission: no line across the forest gives start and goal " +
                         std::to_string(params.min_clearance_m) + " m clearance");
}

Status PassageParams::validate() const {
  const bool finite = std::isfinite(radius_m) && std::isfinite(z_lo_m) && std::isfinite(z_hi_m) &&
                      std::isfinite(lateral_margin_m) && std::isfinite(cell_m);
  if (!finite || radius_m < 0.0 || lateral_margin_m < 0.0 || !(cell_m >= 0.01) || !(z_hi_m >= z_lo_m))
    return Status::invalid("passage: need radius >= 0, margin >= 0, cell >= 0.01 m and z_hi >= z_lo");
  return Status::ok();
}

Result<bool> hasPassage(const Forest& forest, const Mission& mission, const PassageParams& params) {
  if (Status s = params.validate(); !s) return s;
  // A mesh is a surface: its distance is unsigned, so a node inside a trunk may look free. No step between
  // free nodes crosses a surface when the step (at most cell sqrt(3)) is shorter than twice the clearance
  // each end keeps (radius - cell sqrt(3) / 2).
  if (forest.kind() == TreeKind::kMesh && !forest.isOctomap() &&
      params.cell_m * std::sqrt(3.0) >= params.radius_m)
    return Status::invalid("passage: on mesh trees the cell must be below radius / sqrt(3)");
  const double h = params.cell_m;
  const Point3 lo(std::min(mission.start_m.x(), mission.goal_m.x()) - params.lateral_margin_m,
                  std::min(mission.start_m.y(), mission.goal_m.y()) - params.lateral_margin_m, params.z_lo_m);
  std::array<int, 3> n{};
  for (int a = 0; a < 2; ++a) {
    const double extent = std::abs(mission.goal_m[a] - mission.start_m[a]) + 2.0 * params.lateral_margin_m;
    n[a] = static_cast<int>(std::ceil(extent / h)) + 1;
  }
  // The lattice covers the box and the band (its last nodes may lie up to a cell beyond them), so that
  // every point inside is within cell_m / 2 of a node along each axis.
  n[2] = static_cast<int>(std::ceil((params.z_hi_m - params.z_lo_m) / h)) + 1;
  const std::size_t total = static_cast<std::size_t>(n[0]) * n[1] * n[2];
  if (total > 50'000'000) return Status::invalid("passage: the lattice would exceed 50 million nodes");
  const double needed = params.radius_m - h * std::sqrt(3.0) / 2.0;
  auto centre = [&](int i, int j, int k) { return Point3(lo.x() + i * h, lo.y() + j * h, lo.z() + k * h); };
  auto index = [&](int i, int j, int k) { return (static_cast<std::size_t>(i) * n[1] + j) * n[2] + k; };
  auto nearest = [&](const Point3& p, int* ijk) {
    for (int a = 0; a < 3; ++a)
      ijk[a] = std::clamp(static_cast<int>(std::lround((p[a] - lo[a]) / h)), 0, n[a] - 1);
  };
  // The trees that can come nearer than `needed` to a node of each 2 m column of the box: a tree lies
  // inside the vertical cylinder of its widest radius, so the others are farther away.
  constexpr double kColumnM = 2.0;
  const int cx = static_cast<int>(std::ceil(n[0] * h / kColumnM)) + 1;
  const int cy = static_cast<int>(std::ceil(n[1] * h / kColumnM)) + 1;
  std::vector<std::vector<Tree>> near(static_cast<std::size_t>(cx) * cy);
  for (const Tree& t : forest.trees()) {
    const double reach = std::max(t.trunk_radius_m, t.crown_radius_m) + std::max(needed, 0.0);
    const int x0 = std::max(0, static_cast<int>(std::floor((t.position_m.x() - reach - lo.x()) / kColumnM)));
    const int x1 =
        std::min(cx - 1, static_cast<int>(std::floor((t.position_m.x() + reach - lo.x()) / kColumnM)));
    const int y0 = std::max(0, static_cast<int>(std::floor((t.position_m.y() - reach - lo.y()) / kColumnM)));
    const int y1 =
        std::min(cy - 1, static_cast<int>(std::floor((t.position_m.y() + reach - lo.y()) / kColumnM)));
    for (int x = x0; x <= x1; ++x)
      for (int y = y0; y <= y1; ++y) near[static_cast<std::size_t>(x) * cy + y].push_back(t);
  }
  std::vector<Forest> columns;
  columns.reserve(near.size());
  for (std::vector<Tree>& trees : near) columns.push_back(forest.withTrees(std::move(trees)));
  // 0 not looked at, 1 free, 2 blocked, 3 free and reached.
  std::vector<std::uint8_t> state(total, 0);
  auto open = [&](int i, int j, int k) {
    std::uint8_t& s = state[index(i, j, k)];
    if (s == 0) {
      const Point3 p = centre(i, j, k);
      const int x = static_cast<int>((p.x() - lo.x()) / kColumnM),
                y = static_cast<int>((p.y() - lo.y()) / kColumnM);
      s = columns[static_cast<std::size_t>(x) * cy + y].within(p, needed) ? 2 : 1;
    }
    return s;
  };
  int s0[3], g0[3];
  nearest(mission.start_m, s0);
  nearest(mission.goal_m, g0);
  // The start and the goal lie in the band only up to a cell: they enter at their nearest nodes.
  if (open(s0[0], s0[1], s0[2]) != 1 || open(g0[0], g0[1], g0[2]) != 1) return false;
  std::deque<std::array<int, 3>> queue{{s0[0], s0[1], s0[2]}};
  state[index(s0[0], s0[1], s0[2])] = 3;
  while (!queue.empty()) {
    const std::array<int, 3> c = queue.front();
    queue.pop_front();
    if (c[0] == g0[0] && c[1] == g0[1] && c[2] == g0[2]) return true;
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const int i = c[0] + di, j = c[1] + dj, k = c[2] + dk;
          if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2]) continue;
          if (open(i, j, k) != 1) continue;
          state[index(i, j, k)] = 3;
          queue.push_back({i, j, k});
        }
  }
  return false;
}

}  // namespace scrollgrid::sim
