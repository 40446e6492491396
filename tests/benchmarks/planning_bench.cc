// BM_PlanOptimize/<grid> (faithful ewok planner) and BM_PlanOptimizeBetter/<grid> (guided planner): one
// full replanning tick (checks, optimisation, clearance check, commit) replayed from snapshots of a
// closed-loop flight through a forest patch (0.1 trees/m^2, radii 0.2-0.7 m, reference 1.5 m/s).
//
// Until the EDT adapter exists these run on the analytic forest field of tests/support (exact distances,
// truncated at 1 m), seen through each grid's outer extent around the vehicle (outside: the truncation
// distance): uniform64 +-4.8 m, uniform256 and multires64L3 +-19.2 m, multires64x32L3 +-19.2 m in x, y and
// +-9.6 m in z. The resolution of the grids is not modelled; they are to run on the real distance
// field of each grid.
//
// Counters: median_ms / p90_ms / max_ms of the tick itself (steady clock), evals (objective evaluations per
// tick), fallback (fraction of ticks that braked).

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "scrollgrid/planning/ewok_planner.h"
#include "scrollgrid/planning/guided_planner.h"
#include "support/analytic_fields.h"
#include "support/planning_harness.h"

namespace scrollgrid {
namespace {

constexpr int kSnapshotTicks = 60;

Eigen::Vector3d gridHalfExtentM(const std::string& key) {
  if (key == "uniform64") return Eigen::Vector3d::Constant(4.8);
  if (key == "multires64x32L3") return Eigen::Vector3d(19.2, 19.2, 9.6);
  return Eigen::Vector3d::Constant(19.2);  // uniform256, multires64L3
}

const test::AnalyticField& forest() {
  static const test::AnalyticField f = [] {
    test::ForestPatchParams p;
    p.x0_m = 2.0;
    p.x1_m = 48.0;
    p.y0_m = -10.0;
    p.y1_m = 10.0;
    p.density_per_m2 = 0.1;
    p.keep_clear_m = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(50.0, 0.0)};
    p.seed = 7;
    return test::makeForestPatch(p);
  }();
  return f;
}

test::FlightParams flightFor(const std::string& key) {
  test::FlightParams p;
  p.start_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  p.goal_m = Eigen::Vector3d(50.0, 0.0, 1.0);
  p.map_half_extent_m = gridHalfExtentM(key);
  return p;
}

// Snapshots per (planner, grid), recorded once.
const std::vector<test::TickSnapshot>& snapshots(bool guided, const std::string& key) {
  static std::map<std::pair<bool, std::string>, std::vector<test::TickSnapshot>> cache;
  auto it = cache.find({guided, key});
  if (it == cache.end()) {
    std::unique_ptr<planning::Planner> fresh;
    if (guided) {
      fresh = std::make_unique<planning::GuidedPlanner>(planning::GuidedPlanner::create().value());
    } else {
      fresh = std::make_unique<planning::EwokPlanner>(planning::EwokPlanner::create().value());
    }
    it = cache
             .emplace(std::make_pair(guided, key),
                      test::recordTicks(*fresh, forest(), flightFor(key), kSnapshotTicks))
             .first;
  }
  return it->second;
}

void runTicks(benchmark::State& state, bool guided, const std::string& key) {
  const std::vector<test::TickSnapshot>& snaps = snapshots(guided, key);
  const test::FlightParams params = flightFor(key);
  const planning::LineReference reference =
      planning::LineReference::create(params.start_m, params.goal_m, params.speed_m_s, 0.0).value();
  test::MapView view(forest());
  std::vector<double> ms;
  long long evals = 0, fallbacks = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const test::TickSnapshot& s = snaps[k++ % snaps.size()];
    std::unique_ptr<planning::Planner> sut = s.planner->clone();
    view.setWindow(s.map_centre_m, params.map_half_extent_m);
    view.setStampS(s.state.time_s);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    Result<planning::TickReport> r = sut->tick(s.state, view, reference);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r.isOk());
    state.PauseTiming();
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (r.isOk()) {
      evals += r.value().evaluations;
      fallbacks += r.value().braking();
    }
    sut.reset();
    state.ResumeTiming();
  }
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return ms.empty() ? 0.0 : ms[static_cast<std::size_t>(q * (ms.size() - 1))];
  };
  state.counters["median_ms"] = at(0.5);
  state.counters["p90_ms"] = at(0.9);
  state.counters["max_ms"] = ms.empty() ? 0.0 : ms.back();
  state.counters["evals"] = ms.empty() ? 0.0 : static_cast<double>(evals) / ms.size();
  state.counters["fallback"] = ms.empty() ? 0.0 : static_cast<double>(fallbacks) / ms.size();
  state.counters["ticks"] = static_cast<double>(snaps.size());
}

void BM_PlanOptimize(benchmark::State& state, const std::string& key) { runTicks(state, false, key); }
void BM_PlanOptimizeBetter(benchmark::State& state, const std::string& key) { runTicks(state, true, key); }

BENCHMARK_CAPTURE(BM_PlanOptimize, uniform64, std::string("uniform64"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimize, uniform256, std::string("uniform256"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimize, multires64L3, std::string("multires64L3"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimize, multires64x32L3, std::string("multires64x32L3"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimizeBetter, uniform64, std::string("uniform64"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimizeBetter, uniform256, std::string("uniform256"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimizeBetter, multires64L3, std::string("multires64L3"))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanOptimizeBetter, multires64x32L3, std::string("multires64x32L3"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scrollgrid
