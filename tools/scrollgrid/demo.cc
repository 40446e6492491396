// `scrollgrid demo`: a vehicle flies straight through a synthetic forest; per step the grid scrolls and
// integrates a 160x120 disparity image. Prints what each level holds and how long each step took.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "scrollgrid/grid/box.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/occupancy/occupancy_grid.h"
#include "scrollgrid/sim/scenario.h"

namespace scrollgrid::tools {
namespace {

struct DemoOptions {
  std::string grid = "multires64x32L3";
  std::string caster = "finest_bresenham";
  int frames = 200;
  int print_every = 20;
  double speed_m_s = 3.0;
  double density = 0.1;
  std::uint64_t seed = 1;
  sim::TreeKind trees = sim::TreeKind::kMesh;
};

struct LevelCounts {
  long long free = 0, unknown = 0, occupied = 0;
};

std::vector<LevelCounts> countActive(const occupancy::OccupancyGrid& g) {
  const grid::Geometry& geo = g.geometry();
  std::vector<LevelCounts> out(static_cast<std::size_t>(geo.numLevels()));
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (!geo.isActive(l, v)) return;
      switch (g.state(l, v)) {
        case occupancy::CellState::kFree:
          ++out[l].free;
          break;
        case occupancy::CellState::kUnknown:
          ++out[l].unknown;
          break;
        case occupancy::CellState::kOccupied:
          ++out[l].occupied;
          break;
      }
    });
  }
  return out;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

int runDemo(const DemoOptions& o) {
  std::optional<occupancy::GridSpec> spec = occupancy::findThesisGrid(o.grid);
  if (!spec) {
    std::fprintf(stderr, "demo: unknown grid '%s' (uniform64, uniform256, multires64L3, multires64x32L3)\n",
                 o.grid.c_str());
    return 2;
  }
  Result<occupancy::RayCaster> caster = occupancy::parseRayCaster(o.caster);
  if (!caster) {
    std::fprintf(stderr, "demo: %s\n", caster.status().message().c_str());
    return 2;
  }
  spec->options.caster = caster.value();
  Result<occupancy::OccupancyGrid> made = occupancy::OccupancyGrid::create(spec->options);
  sim::StraightFlightParams fp;
  fp.speed_m_s = o.speed_m_s;
  fp.forest.density_per_m2 = o.density;
  fp.forest.seed = o.seed;
  fp.forest.trees = o.trees;
  Result<sim::StraightFlight> flight = sim::StraightFlight::create(fp);
  if (!made || !flight) {
    std::fprintf(stderr, "demo: %s%s\n", made.status().message().c_str(), flight.status().message().c_str());
    return 2;
  }
  occupancy::OccupancyGrid& g = made.value();
  const grid::Geometry& geo = g.geometry();
  std::printf("ScrollGrid demo: %s (%d level%s of %dx%dx%d, finest %.2f m), %s ray casting\n",
              spec->label.c_str(), geo.numLevels(), geo.numLevels() > 1 ? "s" : "", geo.dims().x(),
              geo.dims().y(), geo.dims().z(), geo.finestCellM(), o.caster.c_str());
  std::printf(
      "forest: %zu trees on %.0f m x %.0f m, flight at %.1f m altitude, %.1f m/s, %d frames at %.0f Hz\n\n",
      flight.value().forest().trees().size(), fp.forest.side_m, fp.forest.side_m, fp.altitude_m, fp.speed_m_s,
      o.frames, fp.frame_rate_hz);
  std::printf("%6s %8s %10s %10s %8s %8s  per level: occupied/free/unknown active cells\n", "frame", "x m",
              "scroll ms", "update ms", "rays", "flipped");

  using Clock = std::chrono::steady_clock;
  std::vector<double> scroll_ms, update_ms;
  long long rescued = 0;
  for (int k = 0; k < o.frames; ++k) {
    const sim::CameraFrame f = flight.value().frame(k);
    const auto t0 = Clock::now();
    Result<occupancy::ScrollReport> s = g.scrollTo(f.body_position_m);
    const auto t1 = Clock::now();
    Result<occupancy::UpdateReport> u = g.integrateDisparity({f.disparity_px, f.camera, f.world_T_camera});
    const auto t2 = Clock::now();
    if (!s || !u) {
      std::fprintf(stderr, "demo: frame %d: %s%s\n", k, s.status().message().c_str(),
                   u.status().message().c_str());
      return 1;
    }
    rescued += s.value().rescued;
    scroll_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    update_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    if (k % o.print_every == 0 || k == o.frames - 1) {
      std::printf("%6d %8.2f %10.3f %10.3f %8d %8zu ", k, f.body_position_m.x(), scroll_ms.back(),
                  update_ms.back(), u.value().rays, u.value().flipped.size());
      const std::vector<LevelCounts> counts = countActive(g);
      for (std::size_t l = 0; l < counts.size(); ++l) {
        std::printf("  L%zu %lld/%lld/%lld", l, counts[l].occupied, counts[l].free, counts[l].unknown);
      }
      std::printf("\n");
    }
  }
  std::printf(
      "\nmedian per frame: scroll %.3f ms, occupancy update %.3f ms (%d frames); rescued transfers: %lld\n",
      median(scroll_ms), median(update_ms), o.frames, rescued);
  std::printf("grid memory allocated: %.3f MB\n", g.allocatedBytes() / 1e6);
  return 0;
}

}  // namespace

void addDemoCommand(CLI::App& app, std::function<int()>* run) {
  static DemoOptions o;
  auto* cmd =
      app.add_subcommand("demo", "Fly straight through a synthetic forest and print the grid per level");
  cmd->add_option("--grid", o.grid, "uniform64 | uniform256 | multires64L3 | multires64x32L3")
      ->capture_default_str();
  cmd->add_option("--caster", o.caster, "finest_bresenham | multires_bresenham | multires_voxel_traversal")
      ->capture_default_str();
  cmd->add_option("--frames", o.frames, "Frames to fly (20 Hz)")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--print-every", o.print_every, "Print a row every N frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--speed", o.speed_m_s, "Speed in m/s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--density", o.density, "Trees per square metre")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", o.seed, "Forest seed")->capture_default_str();
  addTreesOption(cmd, &o.trees);
  cmd->callback([run] { *run = [] { return runDemo(o); }; });
}

}  // namespace scrollgrid::tools
