// `scrollgrid trials`: the planning campaign of thesis 5.4 (Table 5.3, Fig. 5.3-5.8), every map x velocity
// x forest x trial in parallel with a progress bar; writes runs.csv, paths.csv, forests/ and
// summary.json into --out (trials.h), then prints the summary per map and velocity. Runs are written as
// they finish, so an interrupted campaign goes on with --resume.
// `tools/plot_results.py trials DIR` turns the directory into the figures.

#include "scrollgrid/flight/trials.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <unistd.h>
#include <vector>

#include "commands.h"
#include "scrollgrid/sim/world.h"

namespace scrollgrid::tools {
namespace {

struct TrialsOptions {
  flight::TrialsConfig config;
  std::string camera = "noisy";
  std::string yaw = "auto";
  DepthFilterChoice depth_filter;
  std::string plan_rate = "auto";
  std::string out = "results/trials";
  bool resume = false;
};

std::string clock(double s) {
  char buf[32];
  const long long t = std::llround(s);
  std::snprintf(buf, sizeof buf, "%lld:%02lld", t / 60, t % 60);
  return buf;
}

int runTrialsCommand(TrialsOptions& o) {
  Result<sim::DisparityMode> mode = sim::parseDisparityMode(o.camera);
  if (!mode) {
    std::fprintf(stderr, "trials: %s\n", mode.status().message().c_str());
    return 2;
  }
  o.config.flight.camera.mode = mode.value();
  o.config.flight.yaw_along_velocity = yawAlongVelocity(o.yaw, o.config.flight.planner);
  applyDepthFilter(o.depth_filter, &o.config.flight);
  applyPlanRate(o.plan_rate, &o.config.flight);
  if (!o.config.worlds.empty()) o.config.forests = static_cast<int>(o.config.worlds.size());
  // Every world file is read before anything is flown: a bad one is refused whole.
  for (const std::string& w : o.config.worlds) {
    if (Result<sim::Forest> f = sim::loadWorld(w); !f) {
      std::fprintf(stderr, "trials: %s\n", f.status().message().c_str());
      return 2;
    }
  }
  if (Status s = o.config.validate(); !s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 2;
  }
  const flight::TrialsConfig& c = o.config;
  const int total = static_cast<int>(c.maps.size() * c.velocities_m_s.size()) * c.forests * c.trials;
  std::fprintf(stderr,
               "trials: %d runs (%zu maps x %zu velocities x %d forests x %d trials), %s camera, planner %s, "
               "%d jobs\n",
               total, c.maps.size(), c.velocities_m_s.size(), c.forests, c.trials, o.camera.c_str(),
               c.flight.planner.c_str(), c.jobs);
  Result<std::unique_ptr<flight::TrialsJournal>> journal = flight::TrialsJournal::open(o.out, c, o.resume);
  if (!journal) {
    std::fprintf(stderr, "%s\n", journal.status().message().c_str());
    return 1;
  }
  const int resumed = static_cast<int>(journal.value()->resumed().size());
  int successes = 0;
  for (const auto& [index, run] : journal.value()->resumed()) successes += run.result.success() ? 1 : 0;
  if (o.resume) {
    std::fprintf(stderr, "trials: resuming %s: %d of %d runs done, %d successes\n", o.out.c_str(), resumed,
                 total, successes);
  }
  const bool tty = isatty(fileno(stderr)) != 0;
  const auto started = std::chrono::steady_clock::now();
  const auto progress = [&](int done, int all, const flight::TrialRun& run) {
    successes += run.result.success() ? 1 : 0;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    const int flown = done - resumed;  // in this invocation: what the rate is measured on
    const double eta = flown > 0 ? elapsed * (all - done) / flown : 0.0;
    constexpr int kWidth = 30;
    const int filled = kWidth * done / all;
    if (tty || done == all || done % std::max(1, all / 20) == 0) {
      std::fprintf(stderr, "%s[%s%s] %d/%d runs, %d successes, elapsed %s, eta %s%s", tty ? "\r" : "",
                   std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), done, all,
                   successes, clock(elapsed).c_str(), clock(eta).c_str(), tty && done < all ? "" : "\n");
    }
  };
  Result<std::vector<flight::TrialRun>> runs = flight::runTrials(c, progress, journal.value().get());
  if (!runs) {
    std::fprintf(stderr, "\n%s\n(the finished runs are kept in %s: add --resume to go on)\n",
                 runs.status().message().c_str(), o.out.c_str());
    return 1;
  }
  if (Status s = journal.value()->finish(); !s) {
    std::fprintf(stderr, "%s\n", s.message().c_str());
    return 1;
  }
  std::printf(
      "| map | max velocity m/s | runs | success rate | mean J m^2/s^5 | stdev J "
      "|\n|---|---|---|---|---|---|\n");
  for (const std::string& map : c.maps) {
    std::map<double, std::vector<const flight::TrialRun*>> by_v;
    std::vector<const flight::TrialRun*> all;
    for (const flight::TrialRun& r : runs.value()) {
      if (r.map != map) continue;
      by_v[r.velocity_m_s].push_back(&r);
      all.push_back(&r);
    }
    const auto row = [&](const std::string& v, const std::vector<const flight::TrialRun*>& list) {
      const flight::MapSummary s = flight::summarise(list);
      std::printf("| %s | %s | %d | %.3f | %.1f | %.1f |\n", map.c_str(), v.c_str(), s.runs, s.successRate(),
                  s.mean_jerk, s.stdev_jerk);
    };
    for (const auto& [v, list] : by_v) {
      char key[32];
      std::snprintf(key, sizeof key, "%g", v);
      row(key, list);
    }
    row("all", all);
  }
  std::printf("\nwrote %s/summary.json, runs.csv, paths.csv, forests/\n", o.out.c_str());
  return 0;
}

}  // namespace

void addTrialsCommand(CLI::App& app, std::function<int()>* run) {
  static TrialsOptions o;
  flight::TrialsConfig& c = o.config;
  auto* cmd =
      app.add_subcommand("trials", "Planning campaign over maps, velocities, forests and trials (Table 5.3)");
  cmd->add_option("--maps", c.maps, "Map specs, comma separated (key[@cell_m])")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--forests", c.forests, "Forests")->capture_default_str()->check(CLI::Range(1, 100000));
  cmd->add_option("--trials", c.trials, "Start-goal lines per forest")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--velocities", c.velocities_m_s, "Maximum velocities, m/s, comma separated")
      ->delimiter(',')
      ->capture_default_str();
  cmd->add_option("--density", c.density_per_m2, "Trees per square metre")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", c.seed, "Campaign seed (forests, lines, camera noise)")->capture_default_str();
  addTreesOption(cmd, &c.flight.forest.trees);
  cmd->add_option("--world", c.worlds,
                  "World files to fly instead of generated forests (.world, .sdf, .bt), comma separated; "
                  "--trials lines across each")
      ->delimiter(',');
  cmd->add_option("--camera", o.camera, "sgbm | noisy | ideal")->capture_default_str();
  cmd->add_option("--planner", c.flight.planner, "ewok | guided | safe")->capture_default_str();
  cmd->add_option("--jobs", c.jobs, "Flights run in parallel")
      ->capture_default_str()
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--delay-plans", c.flight.delay_plans, "Commit each plan after its measured compute time");
  addYawOption(cmd, &o.yaw);
  addDepthFilterOption(cmd, &o.depth_filter);
  addPlanRateOption(cmd, &o.plan_rate);
  cmd->add_option("--robot-radius", c.flight.monitor.robot_radius_m,
                  "Collision radius of the outcome, m (REFERENCE.md: 0.35; report 0.25 and 0.5 too)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  cmd->add_option("--out", o.out, "Output directory")->capture_default_str();
  cmd->add_flag(
      "--resume", o.resume,
      "Go on with the campaign in --out (runs are written as they finish) instead of starting afresh");
  cmd->callback([run] { *run = [] { return runTrialsCommand(o); }; });
}

}  // namespace scrollgrid::tools
