// BM_PlanOptimize/<grid> (faithful ewok planner), BM_PlanOptimizeBetter/<grid> (guided planner) and
// BM_PlanSafe/<grid> (the safe planner: route search, safe stop; default time budget): one
// full replanning tick (checks, optimisation, clearance check, commit) on the real distance field of each
// thesis grid: the grid of the synthetic forest flight after its first second (support/forest_flight.h),
// its EDT (truncated at 1 m) seen through edt::EdtField. Ticks are replayed from snapshots of a
// closed-loop flight on that field (perfect tracking, reference 1.5 m/s parallel to the forest flight's
// line, from the free point nearest to the camera's last position).
//
// Counters: median_ms / p90_ms / p99_ms / max_ms of the tick itself (steady clock), evals (objective
// evaluations per tick), fallback (fraction of ticks that braked), ticks (snapshots replayed).

#include <algorithm>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "scrollgrid/edt/edt_field.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/planning/guided_planner.h"
#include "scrollgrid/planning/reference.h"
#include "support/forest_flight.h"
#include "support/planning_harness.h"

namespace scrollgrid {
namespace {

constexpr int kSnapshotTicks = 16;  // 8 s of flight, 12 m: inside every grid's extent but uniform64's

// The grid's distance field and the flight on it, built once per grid.
enum PlannerKind : int { kEwok = 0, kGuided = 1, kSafe = 2 };

std::unique_ptr<planning::Planner> makeKind(PlannerKind kind) {
  if (kind == kSafe)
    return std::make_unique<planning::GuidedPlanner>(
        planning::GuidedPlanner::create(planning::GuidedOptions::safe()).value());
  return test::makePlanner(kind == kGuided);
}

struct Scene {
  occupancy::OccupancyGrid grid;  // what the safe stop reads as seen free
  edt::MultiresEdt edt;
  test::FlightParams flight;
  std::map<int, std::vector<test::TickSnapshot>> snapshots;  // per PlannerKind
};

Scene& scene(const std::string& key) {
  static std::map<std::string, std::unique_ptr<Scene>> cache;
  auto it = cache.find(key);
  if (it == cache.end()) {
    occupancy::OccupancyGrid g = test::warmedForestGrid(key);
    edt::EdtOptions opt;
    opt.incremental = false;
    edt::MultiresEdt e = edt::MultiresEdt::create(g.geometry().config(), opt).value();
    (void)e.computeBatch(g);
    auto s = std::make_unique<Scene>(Scene{std::move(g), std::move(e), {}, {}});
    // Start near the camera's last position, at the nearest point (sideways) with free space around it.
    const Eigen::Vector3d camera_m = test::forestFlightFrames()[test::kWarmupFrames - 1].body_position_m;
    s->flight.start_m = camera_m;
    for (double dy = 0.0; dy < 5.0; dy += 0.15) {
      if (s->edt.distanceAt(camera_m + Eigen::Vector3d(0.0, dy, 0.0)) >= 0.9) {
        s->flight.start_m = camera_m + Eigen::Vector3d(0.0, dy, 0.0);
        break;
      }
      if (s->edt.distanceAt(camera_m - Eigen::Vector3d(0.0, dy, 0.0)) >= 0.9) {
        s->flight.start_m = camera_m - Eigen::Vector3d(0.0, dy, 0.0);
        break;
      }
    }
    s->flight.goal_m = s->flight.start_m + Eigen::Vector3d(40.0, 0.0, 0.0);
    edt::EdtField field(s->edt);
    field.setOccupancy(&s->grid);
    for (PlannerKind kind : {kEwok, kGuided, kSafe}) {
      s->snapshots[kind] = test::recordTicks(*makeKind(kind), field, s->flight, kSnapshotTicks);
    }
    it = cache.emplace(key, std::move(s)).first;
  }
  return *it->second;
}

void runTicks(benchmark::State& state, PlannerKind kind, const std::string& key) {
  Scene& sc = scene(key);
  const std::vector<test::TickSnapshot>& snaps = sc.snapshots.at(kind);
  const planning::LineReference reference =
      planning::LineReference::create(sc.flight.start_m, sc.flight.goal_m, sc.flight.speed_m_s, 0.0).value();
  edt::EdtField field(sc.edt);
  field.setOccupancy(&sc.grid);
  std::vector<double> ms;
  long long evals = 0, fallbacks = 0;
  std::size_t k = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const test::TickSnapshot& s = snaps[k++ % snaps.size()];
    std::unique_ptr<planning::Planner> sut = s.planner->clone();
    field.setStampS(s.state.time_s);
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    Result<planning::TickReport> r = sut->tick(s.state, field, reference);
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
  state.counters["p99_ms"] = at(0.99);
  state.counters["max_ms"] = ms.empty() ? 0.0 : ms.back();
  state.counters["evals"] = ms.empty() ? 0.0 : static_cast<double>(evals) / ms.size();
  state.counters["fallback"] = ms.empty() ? 0.0 : static_cast<double>(fallbacks) / ms.size();
  state.counters["ticks"] = static_cast<double>(snaps.size());
}

void BM_PlanOptimize(benchmark::State& state, const std::string& key) { runTicks(state, kEwok, key); }
void BM_PlanOptimizeBetter(benchmark::State& state, const std::string& key) { runTicks(state, kGuided, key); }
void BM_PlanSafe(benchmark::State& state, const std::string& key) { runTicks(state, kSafe, key); }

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
BENCHMARK_CAPTURE(BM_PlanSafe, uniform64, std::string("uniform64"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PlanSafe, multires64x32L3, std::string("multires64x32L3"))
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scrollgrid
