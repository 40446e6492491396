// BM_CastRay/<caster>: one image's worth of rays (160x120 = 19200, seeded) cast from the centre of a
// 64x64x32 L=3 grid with 0.15 m finest cells, with a visitor that writes a flag per visited cell and one
// for the end cell, as an occupancy update does. Rays fill an 80 x 60 deg frustum (the thesis sensor's
// field of view) with ranges uniform in [0.5, 20] m, so some are clipped by the outer window in z.

#include "scrollgrid/occupancy/raycast.h"

#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "scrollgrid/grid/geometry.h"
#include "support/random.h"

namespace scrollgrid {
namespace {

constexpr int kImageWidthPx = 160;
constexpr int kImageHeightPx = 120;
constexpr double kHorizontalFovRad = 80.0 * M_PI / 180.0;
constexpr double kVerticalFovRad = 60.0 * M_PI / 180.0;
constexpr double kMinRangeM = 0.5;
constexpr double kMaxRangeM = 20.0;

grid::Geometry benchGeometry() {
  grid::GridConfig config;
  config.dims_cells = grid::Index3(64, 64, 32);
  config.num_levels = 3;
  config.finest_cell_m = 0.15;
  return grid::Geometry::create(config).value();
}

std::vector<grid::Point3> benchEnds(const grid::Point3& origin_m) {
  std::mt19937_64 rng = test::seededRng(0xbe4c);
  std::uniform_real_distribution<double> range_m(kMinRangeM, kMaxRangeM);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  std::vector<grid::Point3> ends;
  ends.reserve(kImageWidthPx * kImageHeightPx);
  for (int v = 0; v < kImageHeightPx; ++v) {
    for (int u = 0; u < kImageWidthPx; ++u) {
      const double yaw = ((u + 0.5 + jitter(rng)) / kImageWidthPx - 0.5) * kHorizontalFovRad;
      const double pitch = ((v + 0.5 + jitter(rng)) / kImageHeightPx - 0.5) * kVerticalFovRad;
      const grid::Point3 dir(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                             std::sin(pitch));
      ends.push_back(origin_m + dir * range_m(rng));
    }
  }
  return ends;
}

void BM_CastRay(benchmark::State& state, occupancy::RayCaster caster) {
  const grid::Geometry geometry = benchGeometry();
  const grid::Point3 origin_m = geometry.cellCentreM(0, geometry.centreCell());
  const std::vector<grid::Point3> ends = benchEnds(origin_m);
  std::vector<std::uint8_t> flags(geometry.totalCells(), 0);
  long long visits = 0;
  for (auto _ : state) {
    for (const grid::Point3& end_m : ends) {
      int end_level = 0;
      grid::Index3 end_cell;
      const bool hit = occupancy::castRay(
          geometry, caster, origin_m, end_m,
          [&](int level, const grid::Index3& cell) {
            flags[geometry.levelIndex(level, cell)] = 1;
            ++visits;
          },
          &end_level, &end_cell);
      if (hit) flags[geometry.levelIndex(end_level, end_cell)] = 2;
    }
    benchmark::DoNotOptimize(flags.data());
    benchmark::ClobberMemory();
  }
  state.counters["rays"] = static_cast<double>(ends.size());
  state.counters["visits_per_ray"] = static_cast<double>(visits) / (static_cast<double>(state.iterations()) *
                                                                    static_cast<double>(ends.size()));
}

BENCHMARK_CAPTURE(BM_CastRay, finest_bresenham, occupancy::RayCaster::kFinestBresenham)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CastRay, multires_bresenham, occupancy::RayCaster::kMultiresBresenham)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CastRay, multires_voxel_traversal, occupancy::RayCaster::kMultiresVoxelTraversal)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace scrollgrid
