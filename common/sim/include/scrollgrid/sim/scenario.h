#pragma once
// A straight flight through a forest with its camera frames: the synthetic scene of the grid demo and the
// benchmarks (the full simulator with planning flies its own trajectories).

#include <vector>

#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/forest.h"

namespace scrollgrid::sim {

struct StraightFlightParams {
  ForestParams forest;
  double altitude_m = 1.0;
  double speed_m_s = 3.0;
  double frame_rate_hz = 20.0;
  double max_range_m = 20.0;  // returns beyond are invalid pixels (sky)
  double start_x_m = 5.0;     // flight along +x at y = side / 2
};

struct CameraFrame {
  double time_s = 0.0;
  Point3 body_position_m{0.0, 0.0, 0.0};
  Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
  occupancy::StereoCameraModel camera;
  std::vector<float> disparity_px;
};

class StraightFlight {
 public:
  static Result<StraightFlight> create(const StraightFlightParams& params);
  const Forest& forest() const { return forest_; }
  const StraightFlightParams& params() const { return params_; }
  // Frame k (0-based): the body at start + k * speed / rate along +x, with its rendered disparity.
  CameraFrame frame(int k) const;

 private:
  StraightFlight(const StraightFlightParams& params, Forest forest)
      : params_(params), forest_(std::move(forest)) {}
  StraightFlightParams params_;
  Forest forest_;
};

}  // namespace scrollgrid::sim
