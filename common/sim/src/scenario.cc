#include "scrollgrid/sim/scenario.h"

#include <cmath>

namespace scrollgrid::sim {

Result<StraightFlight> StraightFlight::create(const StraightFlightParams& params) {
  if (!(std::isfinite(params.speed_m_s) && params.speed_m_s > 0 && std::isfinite(params.frame_rate_hz) &&
        params.frame_rate_hz > 0 && std::isfinite(params.altitude_m) && params.altitude_m > 0 &&
        std::isfinite(params.max_range_m) && params.max_range_m > 0)) {
    return Status::invalid(
        "straight flight: speed, frame rate, altitude and range must be positive and finite");
  }
  Result<Forest> forest = Forest::generate(params.forest);
  if (!forest) return forest.status();
  // Keep the first metres of the path clear so the vehicle does not start inside a tree.
  std::vector<Tree> trees;
  const Eigen::Vector2d start(params.start_x_m, params.forest.side_m / 2);
  for (const Tree& t : forest.value().trees()) {
    if ((t.position_m - start).norm() > 2.0 + t.trunk_radius_m) trees.push_back(t);
  }
  return StraightFlight(params, forest.value().withTrees(std::move(trees)));
}

CameraFrame StraightFlight::frame(int k) const {
  CameraFrame f;
  f.time_s = k / params_.frame_rate_hz;
  f.body_position_m =
      Point3(params_.start_x_m + params_.speed_m_s * f.time_s, params_.forest.side_m / 2, params_.altitude_m);
  f.world_T_camera = cameraPose(f.body_position_m, 0.0);
  f.camera = thesisDisparityCamera();
  f.disparity_px = renderIdealDisparity(forest_, f.camera, f.world_T_camera, params_.max_range_m);
  return f;
}

}  // namespace scrollgrid::sim
