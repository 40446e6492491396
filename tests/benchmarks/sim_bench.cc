// Simulator camera costs per frame: ray casting, rendering a stereo pair, SGBM, and the three modes; in a
// 50 m forest at 0.1 trees/m^2 of mesh trees (the default) and, where the first argument is 1, of cone
// trees.

#include <benchmark/benchmark.h>

#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/mission.h"
#include "scrollgrid/sim/sgbm.h"
#include "scrollgrid/sim/stereo_renderer.h"

namespace scrollgrid::sim {
namespace {

// 50 m, 0.1 trees/m^2, the same positions for both kinds.
const Forest& benchForest(TreeKind kind = TreeKind::kMesh) {
  static const Forest mesh = Forest::generate(ForestParams{}).value();
  static const Forest cone = [] {
    ForestParams p;
    p.trees = TreeKind::kCone;
    return Forest::generate(p).value();
  }();
  return kind == TreeKind::kMesh ? mesh : cone;
}
TreeKind kindOf(const benchmark::State& state) {
  return state.range(0) == 1 ? TreeKind::kCone : TreeKind::kMesh;
}

// Views along the mission line, 2 m apart.
Eigen::Isometry3d view(int k, TreeKind kind = TreeKind::kMesh) {
  static const Mission m = makeMission(benchForest(), {}).value();
  Point3 p = m.start_m + Point3(2.0 * (k % 25), 0.0, 0.0);
  while (benchForest(kind).clearanceM(p) < 0.6) p.y() += 0.5;
  return cameraPose(p, 0.0);
}

void BM_TrueDisparity160x120(benchmark::State& state) {
  const occupancy::StereoCameraModel cam = thesisDisparityCamera();
  const TreeKind kind = kindOf(state);
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(trueDisparity(benchForest(kind), cam, view(k++, kind)));
  state.SetLabel(std::string(toString(kind)));
}
BENCHMARK(BM_TrueDisparity160x120)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Forest::raycastHit alone on the rays of the 160x120 ideal camera (range f B / min disparity, 42 m) at
// poses along the mission line at 1 m altitude; one iteration is one frame of rays.
void BM_ForestRaycast(benchmark::State& state) {
  const occupancy::StereoCameraModel cam = thesisDisparityCamera();
  const double max_range = cam.focal_px * cam.baseline_m / cam.min_disparity_px;
  std::vector<Point3> dirs;
  for (int v = 0; v < cam.height_px; ++v) {
    for (int u = 0; u < cam.width_px; ++u) {
      dirs.push_back(
          Point3((u - cam.cx_px) / cam.focal_px, (v - cam.cy_px) / cam.focal_px, 1.0).normalized());
    }
  }
  const TreeKind kind = kindOf(state);
  int k = 0, hits = 0;
  for (auto _ : state) {
    const Eigen::Isometry3d pose = view(k++, kind);
    for (const Point3& d : dirs) {
      const std::optional<RayHit> h =
          benchForest(kind).raycastHit(pose.translation(), pose.linear() * d, max_range);
      hits += h.has_value();
      benchmark::DoNotOptimize(h);
    }
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(dirs.size()));
  state.SetLabel(std::string(toString(kind)));
  benchmark::DoNotOptimize(hits);
}
BENCHMARK(BM_ForestRaycast)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// What a flight pays once for its forest: generating a 50 m mesh forest (the models are loaded once per
// process, before) and the first ray, which builds Embree's scene of its triangles.
void BM_MeshForestBuild(benchmark::State& state) {
  (void)benchForest();  // the models, loaded once
  const Point3 d(1.0, 0.0, 0.0);
  std::uint64_t seed = 100;
  for (auto _ : state) {
    ForestParams p;
    p.seed = seed++;
    const Forest forest = Forest::generate(p).value();
    std::optional<RayHit> hit;
    forest.raycastHits(Point3(0.0, 25.0, 1.0), &d, 1, 40.0, &hit);
    benchmark::DoNotOptimize(hit);
  }
}
BENCHMARK(BM_MeshForestBuild)->Unit(benchmark::kMillisecond);

// The clearance query of the run monitor at points along the mission line at 1 m altitude.
void BM_ForestClearance(benchmark::State& state) {
  const TreeKind kind = kindOf(state);
  static const Mission m = makeMission(benchForest(), {}).value();
  int k = 0;
  for (auto _ : state) {
    const Point3 p = m.start_m + Point3(0.05 * (k++ % 1200), 0.0, 0.0);
    benchmark::DoNotOptimize(benchForest(kind).clearanceM(p));
  }
  state.SetLabel(std::string(toString(kind)));
}
BENCHMARK(BM_ForestClearance)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_RenderStereoPair(benchmark::State& state) {
  StereoRenderParams p;
  p.width_px = static_cast<int>(state.range(1));
  const TreeKind kind = kindOf(state);
  StereoRenderer r = StereoRenderer::create(benchForest(kind), p).value();
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(r.render(view(k++, kind)));
  state.SetLabel(std::string(toString(kind)));
}
BENCHMARK(BM_RenderStereoPair)->Args({0, 376})->Args({1, 376})->Args({0, 752})->Unit(benchmark::kMillisecond);

void BM_SgbmMatch(benchmark::State& state) {
  StereoRenderParams p;
  p.width_px = static_cast<int>(state.range(0));
  StereoRenderer r = StereoRenderer::create(benchForest(), p).value();
  const StereoPair pair = r.render(view(3));
  for (auto _ : state) benchmark::DoNotOptimize(sgbmDisparity(pair, SgbmParams{}));
}
BENCHMARK(BM_SgbmMatch)->Arg(376)->Arg(752)->Unit(benchmark::kMillisecond);

void BM_DisparityMode(benchmark::State& state) {
  DisparityCameraConfig cfg;
  cfg.mode = static_cast<DisparityMode>(state.range(0));
  cfg.sgbm_width_px = static_cast<int>(state.range(1));
  std::unique_ptr<DisparitySource> src = makeDisparitySource(benchForest(), cfg).value();
  int k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(src->render(view(k++)));
  state.SetLabel(std::string(toString(cfg.mode)));
}
BENCHMARK(BM_DisparityMode)
    ->Args({static_cast<int>(DisparityMode::kIdeal), 376})
    ->Args({static_cast<int>(DisparityMode::kNoisy), 376})
    ->Args({static_cast<int>(DisparityMode::kSgbm), 376})
    ->Args({static_cast<int>(DisparityMode::kSgbm), 752})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scrollgrid::sim
