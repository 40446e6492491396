// BM_Scroll/<grid> and BM_OccupancyUpdate/<grid>: one 160x120 disparity frame of a synthetic forest flight
// (ranges up to 20 m, 3 m/s, 20 Hz) on the four grids of the thesis, finest cell 0.15 m;
// BM_OccupancyUpdate/<grid>/hit_guard the same with OccupancyGridOptions::hit_guard (the safe planner's).

#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/sim/scenario.h"
#include "support/forest_flight.h"

namespace scrollgrid {
namespace {

using test::kWarmupFrames;

void BM_OccupancyUpdate(benchmark::State& state, const std::string& key, bool hit_guard) {
  const auto& frames = test::forestFlightFrames();
  occupancy::OccupancyGrid g = test::warmedForestGrid(key, hit_guard);
  int k = kWarmupFrames;
  long long rays = 0;
  for (auto _ : state) {
    state.PauseTiming();
    if (k == static_cast<int>(frames.size())) {
      g = test::warmedForestGrid(key, hit_guard);
      k = kWarmupFrames;
    }
    const sim::CameraFrame& f = frames[k++];
    (void)g.scrollTo(f.body_position_m).value();
    state.ResumeTiming();
    const occupancy::UpdateReport r =
        g.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera}).value();
    rays += r.rays;
    benchmark::DoNotOptimize(r.cells_updated);
  }
  state.counters["rays"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kAvgIterations);
}

void BM_Scroll(benchmark::State& state, const std::string& key) {
  occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  grid::Point3 p = test::forestFlightFrames()[kWarmupFrames - 1].body_position_m;
  const double step_m = 3.0 / 20.0;  // 3 m/s at 20 Hz
  for (auto _ : state) {
    p.x() += step_m;
    benchmark::DoNotOptimize(g.scrollTo(p).value().rescued);
  }
}

const int kRegistered = [] {
  for (const occupancy::GridSpec& s : occupancy::thesisGrids()) {
    benchmark::RegisterBenchmark(("BM_Scroll/" + s.key).c_str(), BM_Scroll, s.key)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    for (const bool guard : {false, true}) {
      benchmark::RegisterBenchmark(("BM_OccupancyUpdate/" + s.key + (guard ? "/hit_guard" : "")).c_str(),
                                   BM_OccupancyUpdate, s.key, guard)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
  }
  return 0;
}();

}  // namespace
}  // namespace scrollgrid
