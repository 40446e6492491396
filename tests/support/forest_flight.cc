#include "support/forest_flight.h"

#include "scrollgrid/occupancy/grid_specs.h"

namespace scrollgrid::test {

const std::vector<sim::CameraFrame>& forestFlightFrames() {
  static const std::vector<sim::CameraFrame> frames = [] {
    sim::StraightFlightParams p;
    p.forest.seed = 7;
    p.forest.trees = sim::TreeKind::kCone;  // the scene of every recorded grid, EDT and planner benchmark
    const sim::StraightFlight flight = sim::StraightFlight::create(p).value();
    std::vector<sim::CameraFrame> out;
    for (int k = 0; k < kWarmupFrames + kTimedFrames; ++k) out.push_back(flight.frame(k));
    return out;
  }();
  return frames;
}

occupancy::OccupancyGrid warmedForestGrid(const std::string& key, bool hit_guard) {
  occupancy::OccupancyGridOptions options = occupancy::findThesisGrid(key)->options;
  options.hit_guard = hit_guard;
  occupancy::OccupancyGrid g = occupancy::OccupancyGrid::create(options).value();
  for (int k = 0; k < kWarmupFrames; ++k) {
    const sim::CameraFrame& f = forestFlightFrames()[k];
    (void)g.scrollTo(f.body_position_m).value();
    (void)g.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera}).value();
  }
  return g;
}

}  // namespace scrollgrid::test
