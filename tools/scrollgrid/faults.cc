// scrollgrid faults: flights of the chained nodes (services/chain) with faults on one link at a time,
// over several forests; prints a table per link and fault (success, collisions, EDT resynchronisation,
// ticks in the fallback, and whether the EDT and planner were in sync one keyframe period after the
// faults stopped). docs/results/reliability.md has its output.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "chain/node_chain.h"
#include "commands.h"

namespace scrollgrid::tools {
namespace {

struct FaultsOptions {
  int forests = 5;
  std::uint64_t seed = 1;
  double side_m = 20.0, density = 0.03;
  sim::TreeKind trees = sim::TreeKind::kMesh;
  std::string planner = "guided";
  std::vector<std::string> links = {"disparity", "map_delta", "edt_update", "trajectory"};
  std::vector<std::string> modes = {"drop10", "drop30", "drop50", "burst10"};
  double from_s = 2.0, until_s = 8.0;
  int jobs = 2;
};

// "drop30": 30 % independent drops; "burst10": bursts of 10 starting with probability 0.05; "none":
// no faults (the baseline of the same flights).
Result<transport::FaultSpec> modeSpec(const std::string& mode) {
  transport::FaultSpec s;
  if (mode == "none") return s;
  if (mode.rfind("drop", 0) == 0) {
    s.drop = std::atof(mode.c_str() + 4) / 100.0;
  } else if (mode.rfind("burst", 0) == 0) {
    s.drop = 0.05;
    s.burst = std::atoi(mode.c_str() + 5);
  } else {
    return Status::invalid("faults: unknown mode " + mode + " (dropNN or burstN)");
  }
  if (Status v = s.validate(); !v || !s.active()) return Status::invalid("faults: bad mode " + mode);
  return s;
}

struct Flight {
  std::size_t cell;  // (link, mode) index
  int forest;
  services::ChainReport report;
  bool checked = false;
  services::SyncCheck sync;
};

struct Cell {
  std::string link, mode;
  int flights = 0, successes = 0, collisions = 0, in_sync = 0;
  double dropped = 0, resyncs = 0, resync_sum = 0, resync_max = 0, ticks = 0, fallback_ticks = 0;
};

int runFaults(const FaultsOptions& o) {
  struct Faulted {
    std::string link, mode;
    transport::FaultSpec spec;
  };
  std::vector<Faulted> cells;
  for (const std::string& link : o.links)
    for (const std::string& mode : o.modes) {
      Result<transport::FaultSpec> s = modeSpec(mode);
      if (!s) {
        std::fprintf(stderr, "%s\n", s.status().message().c_str());
        return 2;
      }
      cells.push_back({link, mode, s.value()});
    }
  std::vector<Flight> flights;
  for (std::size_t c = 0; c < cells.size(); ++c)
    for (int f = 0; f < o.forests; ++f) flights.push_back({c, f, {}, false, {}});
  std::fprintf(
      stderr,
      "faults: %zu flights (%zu links x %zu modes x %d forests), planner %s, faults from %.1f to %.1f s\n",
      flights.size(), o.links.size(), o.modes.size(), o.forests, o.planner.c_str(), o.from_s, o.until_s);
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  int done = 0;
  std::string failure;
  const auto started = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (std::size_t i = next++; i < flights.size(); i = next++) {
      Flight& fl = flights[i];
      const Faulted& cell = cells[fl.cell];
      services::ChainConfig c;
      c.sim.forest.side_m = o.side_m;
      c.sim.forest.density_per_m2 = o.density;
      c.sim.forest.seed = o.seed + static_cast<std::uint64_t>(fl.forest);
      c.sim.forest.trees = o.trees;
      c.sim.mission.margin_m = 2.0;
      c.sim.mission.min_clearance_m = 1.0;
      c.sim.camera.mode = sim::DisparityMode::kNoisy;
      c.planner.planner = o.planner;
      c.planner.deterministic = true;
      transport::FaultSpec spec = cell.spec;
      spec.seed = o.seed * 1000 + static_cast<std::uint64_t>(fl.forest);
      c.faults[cell.link] = spec;
      c.faults_from_s = o.from_s;
      c.faults_until_s = o.until_s;
      Result<services::NodeChain> chain = services::NodeChain::create(c);
      if (!chain) {
        std::lock_guard<std::mutex> lock(mutex);
        failure = chain.status().message();
        return;
      }
      services::NodeChain& p = chain.value();
      const double check_s = o.until_s + c.mapper.keyframe_every / c.camera_hz;
      while (p.step() == sim::RunOutcome::kInProgress && p.timeS() <= c.timeout_s) {
        if (!fl.checked && p.timeS() >= check_s && p.frame() % c.edt_every == 1) {
          fl.checked = true;
          fl.sync = p.checkSync();
        }
      }
      fl.report = p.report();
      std::lock_guard<std::mutex> lock(mutex);
      ++done;
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      std::fprintf(stderr, "[%zu/%zu] %-22s forest seed %llu: %s after %.1f s (%.0f s elapsed)\n",
                   static_cast<std::size_t>(done), flights.size(), (cell.link + " " + cell.mode).c_str(),
                   static_cast<unsigned long long>(o.seed + static_cast<std::uint64_t>(fl.forest)),
                   std::string(sim::toString(fl.report.outcome)).c_str(), fl.report.time_s, elapsed);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::max(1, o.jobs); ++j) threads.emplace_back(worker);
  for (std::thread& t : threads) t.join();
  if (!failure.empty()) {
    std::fprintf(stderr, "faults: %s\n", failure.c_str());
    return 1;
  }
  std::vector<Cell> table(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c) {
    table[c].link = cells[c].link;
    table[c].mode = cells[c].mode;
  }
  for (const Flight& fl : flights) {
    Cell& c = table[fl.cell];
    const services::ChainReport& r = fl.report;
    ++c.flights;
    c.successes += r.outcome == sim::RunOutcome::kSuccess ? 1 : 0;
    c.collisions += r.outcome == sim::RunOutcome::kCollision ? 1 : 0;
    c.in_sync += fl.checked && fl.sync.ok() ? 1 : 0;
    for (const auto& [link, counters] : r.injected) c.dropped += static_cast<double>(counters.dropped);
    c.resyncs += static_cast<double>(r.resync_s.size());
    for (double s : r.resync_s) {
      c.resync_sum += s;
      c.resync_max = std::max(c.resync_max, s);
    }
    c.ticks += static_cast<double>(r.ticks);
    c.fallback_ticks += static_cast<double>(r.fallback_ticks);
  }
  std::printf(
      "| link | faults | flights | success | collisions | dropped per flight | EDT resyncs per flight | "
      "resync mean / max (s) | fallback ticks per flight (of ticks) | in sync 1 s after |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  int collisions = 0, out_of_sync = 0;
  for (const Cell& c : table) {
    const double n = std::max(1, c.flights);
    std::printf("| %s | %s | %d | %.0f %% | %d | %.1f | %.1f | %.2f / %.2f | %.1f (%.0f) | %d of %d |\n",
                c.link.c_str(), c.mode.c_str(), c.flights, 100.0 * c.successes / n, c.collisions,
                c.dropped / n, c.resyncs / n, c.resyncs > 0 ? c.resync_sum / c.resyncs : 0.0, c.resync_max,
                c.fallback_ticks / n, c.ticks / n, c.in_sync, c.flights);
    collisions += c.collisions;
    out_of_sync += c.flights - c.in_sync;
  }
  std::printf("\n%d collisions, %d flights not in sync one keyframe period after the faults\n", collisions,
              out_of_sync);
  return collisions == 0 && out_of_sync == 0 ? 0 : 1;
}

}  // namespace

void addFaultsCommand(CLI::App& app, std::function<int()>* run) {
  auto o = std::make_shared<FaultsOptions>();
  CLI::App* cmd =
      app.add_subcommand("faults", "In-process flights with dropped messages on each link (a table)");
  cmd->add_option("--forests", o->forests, "Forests per link and fault")->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "Seed of the forests and of the faults");
  addTreesOption(cmd, &o->trees);
  cmd->add_option("--side", o->side_m, "Forest side (m)")->check(CLI::Range(10.0, 100.0));
  cmd->add_option("--density", o->density, "Trees per m^2")->check(CLI::Range(0.0, 0.2));
  cmd->add_option("--planner", o->planner, "ewok | guided | safe");
  cmd->add_option("--links", o->links, "Links to fault, one at a time")->delimiter(',');
  cmd->add_option("--modes", o->modes, "dropNN (NN %), burstN (bursts of N) or none")->delimiter(',');
  cmd->add_option("--from", o->from_s, "Faults start (s of flight)");
  cmd->add_option("--until", o->until_s, "Faults stop (s of flight)");
  cmd->add_option("--jobs", o->jobs, "Flights in parallel")->check(CLI::Range(1, 64));
  cmd->callback([run, o] { *run = [o] { return runFaults(*o); }; });
}

}  // namespace scrollgrid::tools
