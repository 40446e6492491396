// BM_EdtBatch/<grid>, BM_EdtIncremental/<grid> and BM_EdtQuery/<grid> on the four thesis grids (finest
// 0.15 m), with the occupancy of the synthetic forest flight (3 m/s, 20 Hz, ranges up to 20 m).
// Incremental: one camera frame of changes (its scroll and flipped cells) per iteration; on one thread,
// and (BM_EdtIncrementalThreads/<grid>/2) with two threads sharing each pass.
// ZScroll: the frame of a vehicle that climbs or sinks through a finest cell boundary (the grid scrolls
// one cell along z, up and down in turn), without new measurements: the pipeline's heaviest frames.
// Patch: exporting and applying one frame's distance patch (services/edt -> planner).
// Query: the planner's pattern, 13 control points x 10 samples per segment, distance and gradient.

#include <algorithm>
#include <array>
#include <chrono>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/sim/scenario.h"
#include "support/forest_flight.h"

namespace scrollgrid {
namespace {

using test::kWarmupFrames;

// The uniform grids run the baseline of REFERENCE.md (plain Felzenszwalb-Huttenlocher over every line,
// sparse = false); BM_EdtBatchSparse/<uniform> shows them with our truncation skipping too.
edt::MultiresEdt makeEdt(const occupancy::OccupancyGrid& g, bool incremental, bool sparse = true,
                         int threads = 1) {
  edt::EdtOptions opt;
  opt.incremental = incremental;
  opt.sparse_batch = sparse;
  opt.threads = threads;
  return edt::MultiresEdt::create(g.geometry().config(), opt).value();
}

void BM_EdtBatch(benchmark::State& state, const std::string& key, bool sparse) {
  const occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  edt::MultiresEdt sut = makeEdt(g, false, sparse);  // in place, one float grid
  std::array<double, 3> pass_ms{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(sut.computeBatch(g).isOk());
    for (int i = 0; i < 3; ++i) pass_ms[i] += sut.lastStats().pass_ms[i];
  }
  state.counters["bytes"] = static_cast<double>(sut.allocatedBytes());
  state.counters["vertices"] = static_cast<double>(sut.lastStats().vertices);
  state.counters["lines"] = static_cast<double>(sut.lastStats().lines);
  const char* names[3] = {"z_ms", "x_ms", "y_ms"};
  const char* vertex_names[3] = {"z_vertices", "x_vertices", "y_vertices"};
  for (int i = 0; i < 3; ++i) {
    state.counters[names[i]] = benchmark::Counter(pass_ms[i], benchmark::Counter::kAvgIterations);
    state.counters[vertex_names[i]] = static_cast<double>(sut.lastStats().pass_vertices[i]);
  }
}

// The flight replayed one camera frame at a time: next() scrolls the grid to the frame's pose and
// integrates its disparity, and returns the delta; after the last frame the grid starts over from the
// warmed state and restart() runs (the transform's batch).
struct FlightReplay {
  FlightReplay(const std::string& grid_key, occupancy::OccupancyGrid& g) : key(grid_key), grid(g) {}
  const std::string& key;
  occupancy::OccupancyGrid& grid;
  int k = kWarmupFrames;
  edt::MapDelta delta;
  template <class Restart>
  const edt::MapDelta& next(Restart&& restart) {
    const auto& frames = test::forestFlightFrames();
    if (k == static_cast<int>(frames.size())) {
      grid = test::warmedForestGrid(key);
      restart();
      k = kWarmupFrames;
    }
    const sim::CameraFrame& f = frames[k++];
    delta.clear();
    delta.addScroll(grid.scrollTo(f.body_position_m).value());
    delta.addUpdate(grid.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera}).value());
    return delta;
  }
};

void BM_EdtIncremental(benchmark::State& state, const std::string& key, int threads) {
  occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  edt::MultiresEdt sut = makeEdt(g, true, true, threads);
  (void)sut.computeBatch(g);
  FlightReplay replay(key, g);
  long long vertices = 0, flips = 0, lines = 0;
  std::array<double, 3> pass_ms{};
  std::array<long long, 3> pass_vertices{};
  std::vector<double> frame_ms;  // per frame, for the tail: p50, p99 and max over all timed frames
  for (auto _ : state) {
    state.PauseTiming();
    const edt::MapDelta& delta = replay.next([&] { (void)sut.computeBatch(g); });
    flips += static_cast<long long>(delta.changes.size());
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    auto mask = sut.update(g, delta);
    benchmark::DoNotOptimize(mask.isOk());
    frame_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    vertices += sut.lastStats().vertices;
    lines += sut.lastStats().lines;
    for (int i = 0; i < 3; ++i) {
      pass_ms[i] += sut.lastStats().pass_ms[i];
      pass_vertices[i] += sut.lastStats().pass_vertices[i];
    }
  }
  const char* names[3] = {"z_ms", "x_ms", "y_ms"};
  const char* vertex_names[3] = {"z_vertices", "x_vertices", "y_vertices"};
  for (int i = 0; i < 3; ++i) {
    state.counters[names[i]] = benchmark::Counter(pass_ms[i], benchmark::Counter::kAvgIterations);
    state.counters[vertex_names[i]] =
        benchmark::Counter(static_cast<double>(pass_vertices[i]), benchmark::Counter::kAvgIterations);
  }
  state.counters["flips"] =
      benchmark::Counter(static_cast<double>(flips), benchmark::Counter::kAvgIterations);
  state.counters["vertices"] =
      benchmark::Counter(static_cast<double>(vertices), benchmark::Counter::kAvgIterations);
  state.counters["lines"] =
      benchmark::Counter(static_cast<double>(lines), benchmark::Counter::kAvgIterations);
  state.counters["bytes"] = static_cast<double>(sut.allocatedBytes());
  std::sort(frame_ms.begin(), frame_ms.end());
  auto quantile = [&](double q) { return frame_ms[static_cast<std::size_t>(q * (frame_ms.size() - 1))]; };
  state.counters["frame_p50_ms"] = quantile(0.5);
  state.counters["frame_p99_ms"] = quantile(0.99);
  state.counters["frame_max_ms"] = frame_ms.back();
}

// One finest cell up, then back down: each iteration is one z scroll of level 0 (and of a coarser level
// whenever the robot's cell crosses that level's cell boundary) on the warmed forest map.
void BM_EdtZScroll(benchmark::State& state, const std::string& key) {
  occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  edt::MultiresEdt sut = makeEdt(g, true);
  (void)sut.computeBatch(g);
  const grid::Point3 p = test::forestFlightFrames()[kWarmupFrames - 1].body_position_m;
  const grid::Point3 up = p + grid::Point3(0.0, 0.0, g.geometry().finestCellM());
  std::array<double, 3> pass_ms{};
  long long k = 0, blocks = 0;
  edt::MapDelta delta;
  for (auto _ : state) {
    state.PauseTiming();
    delta.clear();
    delta.addScroll(g.scrollTo(k++ % 2 == 0 ? up : p).value());
    state.ResumeTiming();
    const edt::ChangeMask mask = sut.update(g, delta).value();
    blocks += static_cast<long long>(mask.changedBlocks());
    for (int i = 0; i < 3; ++i) pass_ms[i] += sut.lastStats().pass_ms[i];
  }
  const char* names[3] = {"z_ms", "x_ms", "y_ms"};
  for (int i = 0; i < 3; ++i)
    state.counters[names[i]] = benchmark::Counter(pass_ms[i], benchmark::Counter::kAvgIterations);
  state.counters["blocks"] =
      benchmark::Counter(static_cast<double>(blocks), benchmark::Counter::kAvgIterations);
  state.counters["vertices"] = static_cast<double>(sut.lastStats().vertices);
}

// The distance patch of one frame's update, as the edt service sends it and the planner applies it:
// exportPatch, then importPatch into a copy kept from patches since the batch.
void BM_EdtPatch(benchmark::State& state, const std::string& key) {
  occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  edt::MultiresEdt sut = makeEdt(g, true);
  edt::MultiresEdt copy = makeEdt(g, false);
  auto restart = [&] {
    (void)sut.computeBatch(g);
    (void)copy.importState(sut.exportState());
  };
  restart();
  FlightReplay replay(key, g);
  long long cells = 0, blocks = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const edt::ChangeMask mask = sut.update(g, replay.next(restart)).value();
    blocks += static_cast<long long>(mask.changedBlocks());
    state.ResumeTiming();
    const std::vector<float> patch = sut.exportPatch(mask);
    benchmark::DoNotOptimize(copy.importPatch(g.geometry().offsets(), mask, patch).isOk());
    cells += static_cast<long long>(patch.size());
  }
  state.counters["cells"] =
      benchmark::Counter(static_cast<double>(cells), benchmark::Counter::kAvgIterations);
  state.counters["blocks"] =
      benchmark::Counter(static_cast<double>(blocks), benchmark::Counter::kAvgIterations);
}

// 13 control points, 10 samples per segment: 130 distance + gradient queries along the path ahead.
void BM_EdtQuery(benchmark::State& state, const std::string& key) {
  const occupancy::OccupancyGrid g = test::warmedForestGrid(key);
  edt::MultiresEdt sut = makeEdt(g, false);
  (void)sut.computeBatch(g);
  const grid::Point3 start = test::forestFlightFrames()[kWarmupFrames - 1].body_position_m;
  std::vector<grid::Point3> pts;
  for (int i = 0; i < 130; ++i) {
    const double s = i / 129.0;
    pts.push_back(start + grid::Point3(6.0 * s, 1.5 * std::sin(3.0 * s), 0.3 * std::cos(5.0 * s)));
  }
  std::vector<double> d(pts.size());
  std::vector<Eigen::Vector3d> grad(pts.size());
  for (auto _ : state) {
    sut.distancesAt(pts, d, grad);
    benchmark::DoNotOptimize(d.data());
    benchmark::DoNotOptimize(grad.data());
  }
  state.counters["points"] = static_cast<double>(pts.size());
}

const int kRegistered = [] {
  for (const occupancy::GridSpec& s : occupancy::thesisGrids()) {
    const bool uniform = s.options.grid.num_levels == 1;
    benchmark::RegisterBenchmark(("BM_EdtBatch/" + s.key).c_str(), BM_EdtBatch, s.key, !uniform)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    if (uniform) {
      benchmark::RegisterBenchmark(("BM_EdtBatchSparse/" + s.key).c_str(), BM_EdtBatch, s.key, true)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("BM_EdtIncremental/" + s.key).c_str(), BM_EdtIncremental, s.key, 1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
    if (!uniform) {  // the edt service's setting (deploy/config): two threads share each pass
      benchmark::RegisterBenchmark(("BM_EdtIncrementalThreads/" + s.key + "/2").c_str(), BM_EdtIncremental,
                                   s.key, 2)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
    if (!uniform) {
      benchmark::RegisterBenchmark(("BM_EdtZScroll/" + s.key).c_str(), BM_EdtZScroll, s.key)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
      benchmark::RegisterBenchmark(("BM_EdtPatch/" + s.key).c_str(), BM_EdtPatch, s.key)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime();
    }
    benchmark::RegisterBenchmark(("BM_EdtQuery/" + s.key).c_str(), BM_EdtQuery, s.key)
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime();
  }
  return 0;
}();

}  // namespace
}  // namespace scrollgrid
