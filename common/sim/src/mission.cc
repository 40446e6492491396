#include "scrollgrid/sim/mission.h"

#include <cmath>
#include <random>
#include <sstream>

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

}  // namespace scrollgrid::sim
