#include "scrollgrid/occupancy/log_odds.h"

#include <sstream>

namespace scrollgrid::occupancy {

Status OccupancyParams::validate() const {
  std::ostringstream why;
  if (hit_steps < 1 || hit_steps > 127) {
    why << "hit_steps must be in [1, 127], got " << hit_steps;
  } else if (miss_steps < 1 || miss_steps > 127) {
    why << "miss_steps must be in [1, 127], got " << miss_steps;
  } else if (!(clamp_min < kUnknown && kUnknown < clamp_max)) {
    why << "clamps must satisfy clamp_min < 128 < clamp_max, got [" << int(clamp_min) << ", "
        << int(clamp_max) << "]";
  } else if (free_below > kUnknown || occupied_above < kUnknown) {
    why << "thresholds must satisfy free_below <= 128 <= occupied_above, got free_below " << int(free_below)
        << ", occupied_above " << int(occupied_above);
  }
  const std::string s = why.str();
  return s.empty() ? Status::ok() : Status::invalid("occupancy params: " + s);
}

}  // namespace scrollgrid::occupancy
