// BM_Scroll/<grid> and BM_OccupancyUpdate/<grid>: one 160x120 disparity frame of a synthetic forest flight
// (ranges up to 20 m, 3 m/s, 20 Hz) on the four grids of the thesis, finest cell 0.15 m.

#include <benchmark/benchmark.h>

#include <map>
#include <string>
#include <vector>

#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/sim/scenario.h"

namespace scrollgrid {
namespace {

constexpr int kWarmupFrames = 20;  // 1 s of flight before timing, so the map holds what a flight sees
constexpr int kTimedFrames = 60;

const std::vector<sim::CameraFrame>& forestFrames() {
  static const std::vector<sim::CameraFrame> frames = [] {
    sim::StraightFlightParams p;
    p.forest.seed = 7;
    sim::StraightFlight flight = sim::StraightFlight::create(p).value();
    std::vector<sim::CameraFrame> out;
    for (int k = 0; k < kWarmupFrames + kTimedFrames; ++k) out.push_back(flight.frame(k));
    return out;
  }();
  return frames;
}

occupancy::OccupancyGrid warmedGrid(const std::string& key) {
  occupancy::OccupancyGrid g = occupancy::OccupancyGrid::create(occupancy::findThesisGrid(key)->options).value();
  for (int k = 0; k < kWarmupFrames; ++k) {
    const sim::CameraFrame& f = forestFrames()[k];
    (void)g.scrollTo(f.body_position_m).value();
    (void)g.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera}).value();
  }
  return g;
}

void BM_OccupancyUpdate(benchmark::State& state, const std::string& key) {
  const auto& frames = forestFrames();
  occupancy::OccupancyGrid g = warmedGrid(key);
  int k = kWarmupFrames;
  long long rays = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (k == static_cast<int>(frames.size())) {
      g = warmedGrid(key);
      k = kWarmupFrames;
    }
    const sim::CameraFrame& f = frames[k++];
    (void)g.scrollTo(f.body_position_m).value();
    state.ResumeTiming();
    const occupancy::UpdateReport r = g.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera}).value();
    rays += r.rays;
    benchmark::DoNotOptimize(r.cells_updated);
  }
  state.counters["rays"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kAvgIterations);
}

void BM_Scroll(benchmark::State& state, const std::string& key) {
  occupancy::OccupancyGrid g = warmedGrid(key);
  grid::Point3 p = forestFrames()[kWarmupFrames - 1].body_position_m;
  const double step_m = 3.0 / 20.0;  // 3 m/s at 20 Hz
  for (auto _ : state) {
    p.x() += step_m;
    benchmark::DoNotOptimize(g.scrollTo(p).value().rescued);
  }
}

const int kRegistered = [] {
  for (const occupancy::GridSpec& s : occupancy::thesisGrids()) {
    benchmark::RegisterBenchmark(("BM_Scroll/" + s.key).c_str(), BM_Scroll, s.key)
        ->Unit(benchmark::kMillisecond)->UseRealTime();
    benchmark::RegisterBenchmark(("BM_OccupancyUpdate/" + s.key).c_str(), BM_OccupancyUpdate, s.key)
        ->Unit(benchmark::kMillisecond)->UseRealTime();
  }
  return 0;
}();

}  // namespace
}  // namespace scrollgrid
