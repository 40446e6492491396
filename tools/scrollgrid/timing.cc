// `scrollgrid timing`: Table 5.2, the mean milliseconds per step of scrolling, occupancy update, EDT
// update and trajectory optimisation for the four grids of the thesis, from flights through the same
// forests, one after the other on one thread; the thesis's numbers beside.

#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "scrollgrid/flight/flight.h"
#include "scrollgrid/occupancy/grid_specs.h"

namespace scrollgrid::tools {
namespace {

struct TimingOptions {
  flight::FlightConfig config;
  std::string camera = "noisy";
  int forests = 2;
};

struct ThesisRow {
  const char* key;
  const char* numbers;  // scroll / occupancy / EDT / optimisation / total, ms (REFERENCE.md)
};
constexpr ThesisRow kThesis[] = {{"uniform64", "<0.1 / 1.0 / 11.6 / 33.8 / 46.4"},
                                 {"uniform256", "1.6 / 8.2 / 631.3 / 27.8 / 668.9"},
                                 {"multires64L3", "<0.1 / 3.9 / 25.8 / 23.6 / 53.3"},
                                 {"multires64x32L3", "<0.1 / 3.4 / 18.2 / 20.7 / 42.3"}};

int runTiming(TimingOptions& o) {
  Result<sim::DisparityMode> mode = sim::parseDisparityMode(o.camera);
  if (!mode) {
    std::fprintf(stderr, "timing: %s\n", mode.status().message().c_str());
    return 2;
  }
  o.config.camera.mode = mode.value();
  std::printf(
      "Table 5.2: mean ms per step, %d forest%s at %.2f trees/m^2, planner %s, max velocity %.1f m/s, %s "
      "camera; scroll and occupancy per frame (%.0f Hz), EDT and optimisation per tick (%.0f Hz)\n\n",
      o.forests, o.forests > 1 ? "s" : "", o.config.forest.density_per_m2, o.config.planner.c_str(),
      o.config.max_velocity_m_s, o.camera.c_str(), o.config.camera_rate_hz, o.config.plan_rate_hz);
  std::printf(
      "| grid | scrolling | occupancy | EDT | optimisation | total | frames / ticks | outcomes | thesis |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---|---|\n");
  const std::uint64_t seed0 = o.config.forest.seed;
  for (const ThesisRow& row : kThesis) {
    flight::StepTimes sum;
    std::string outcomes;
    for (int f = 0; f < o.forests; ++f) {
      flight::FlightConfig c = o.config;
      c.map = row.key;
      c.forest.seed = seed0 + static_cast<std::uint64_t>(f);
      std::fprintf(stderr, "timing: %s, forest %d/%d ...\n", row.key, f + 1, o.forests);
      Result<flight::FlightResult> r = flight::fly(c);
      if (!r) {
        std::fprintf(stderr, "timing: %s\n", r.status().message().c_str());
        return 1;
      }
      const flight::StepTimes& t = r.value().times;
      sum.scroll_ms += t.scroll_ms * t.frames;
      sum.occupancy_ms += t.occupancy_ms * t.frames;
      sum.edt_ms += t.edt_ms * t.ticks;
      sum.plan_ms += t.plan_ms * t.ticks;
      sum.frames += t.frames;
      sum.ticks += t.ticks;
      outcomes +=
          std::string(outcomes.empty() ? "" : ", ") + std::string(sim::toString(r.value().run.outcome));
    }
    sum.scroll_ms /= std::max(1, sum.frames);
    sum.occupancy_ms /= std::max(1, sum.frames);
    sum.edt_ms /= std::max(1, sum.ticks);
    sum.plan_ms /= std::max(1, sum.ticks);
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %d / %d | %s | %s |\n", row.key, sum.scroll_ms,
                sum.occupancy_ms, sum.edt_ms, sum.plan_ms, sum.totalMs(), sum.frames, sum.ticks,
                outcomes.c_str(), row.numbers);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

void addTimingCommand(CLI::App& app, std::function<int()>* run) {
  static TimingOptions o;
  flight::FlightConfig& c = o.config;
  auto* cmd = app.add_subcommand("timing", "Table 5.2: mean ms per step for the four grids, from flights");
  cmd->add_option("--forests", o.forests, "Forests flown per grid")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", c.forest.seed, "Seed of the first forest")->capture_default_str();
  addTreesOption(cmd, &c.forest.trees);
  cmd->add_option("--density", c.forest.density_per_m2, "Trees per square metre")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--velocity", c.max_velocity_m_s, "Maximum velocity, m/s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--planner", c.planner, "ewok | guided | safe")->capture_default_str();
  cmd->add_option("--camera", o.camera, "sgbm | noisy | ideal")->capture_default_str();
  cmd->callback([run] { *run = [] { return runTiming(o); }; });
}

}  // namespace scrollgrid::tools
