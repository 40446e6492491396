#include "scrollgrid/flight/trials.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/planning/corridor_search.h"

namespace scrollgrid::flight {
namespace {

// SplitMix64 finaliser: independent seeds for (campaign seed, forest, trial).
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::string velocityKey(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string jsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string summaryJson(const MapSummary& s) {
  std::ostringstream o;
  o << "\"runs\": " << s.runs << ", \"successes\": " << s.successes
    << ", \"success_rate\": " << jsonNumber(s.successRate()) << ", \"mean_jerk\": " << jsonNumber(s.mean_jerk)
    << ", \"stdev_jerk\": " << jsonNumber(s.stdev_jerk);
  return o.str();
}

}  // namespace

Status TrialsConfig::validate() const {
  if (maps.empty()) return Status::invalid("trials: no maps");
  std::set<std::string> seen;
  for (const std::string& m : maps) {
    if (Result<occupancy::GridSpec> spec = occupancy::parseGridSpec(m); !spec) return spec.status();
    if (!seen.insert(m).second) return Status::invalid("trials: map '" + m + "' given twice");
  }
  if (forests < 1 || trials < 1) return Status::invalid("trials: forests and trials must be at least 1");
  if (velocities_m_s.empty()) return Status::invalid("trials: no velocities");
  for (double v : velocities_m_s) {
    if (!std::isfinite(v) || v <= 0.0 || v > 20.0)
      return Status::invalid("trials: velocities must be in (0, 20] m/s");
  }
  if (!std::isfinite(density_per_m2) || density_per_m2 < 0.0 || density_per_m2 > 1.0) {
    return Status::invalid("trials: density must be in [0, 1] trees/m^2");
  }
  if (jobs < 1 || jobs > 256) return Status::invalid("trials: jobs must be in [1, 256]");
  return flight.validate();
}

MapSummary summarise(const std::vector<const TrialRun*>& runs) {
  MapSummary s;
  s.runs = static_cast<int>(runs.size());
  double sum = 0.0;
  for (const TrialRun* r : runs) {
    if (!r->result.success()) continue;
    ++s.successes;
    sum += r->result.squared_jerk_m2_s5;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.mean_jerk = s.successes > 0 ? sum / s.successes : nan;
  if (s.successes < 2) {
    s.stdev_jerk = nan;
    return s;
  }
  double sq = 0.0;
  for (const TrialRun* r : runs) {
    if (r->result.success()) sq += std::pow(r->result.squared_jerk_m2_s5 - s.mean_jerk, 2);
  }
  s.stdev_jerk = std::sqrt(sq / (s.successes - 1));
  return s;
}

Result<std::vector<TrialRun>> runTrials(const TrialsConfig& config, const TrialsProgress& progress) {
  if (Status s = config.validate(); !s) return s;
  std::vector<TrialRun> runs;
  for (const std::string& map : config.maps) {
    for (double v : config.velocities_m_s) {
      for (int f = 0; f < config.forests; ++f) {
        for (int t = 0; t < config.trials; ++t) {
          TrialRun r;
          r.map = map;
          r.velocity_m_s = v;
          r.forest = f;
          r.trial = t;
          r.forest_seed = mix(config.seed ^ mix(static_cast<std::uint64_t>(f)));
          r.mission_seed = mix(r.forest_seed ^ mix(static_cast<std::uint64_t>(t) + 1000003ull));
          runs.push_back(std::move(r));
        }
      }
    }
  }

  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  int done = 0;
  Status failure;
  const auto worker = [&] {
    for (std::size_t i = next++; i < runs.size(); i = next++) {
      TrialRun& r = runs[i];
      FlightConfig fc = config.flight;
      fc.map = r.map;
      fc.max_velocity_m_s = r.velocity_m_s;
      fc.forest.density_per_m2 = config.density_per_m2;
      fc.forest.seed = r.forest_seed;
      fc.mission.seed = r.mission_seed;
      fc.camera.seed = mix(r.mission_seed ^ 0x5EEDull);
      Result<FlightResult> flown = fly(fc);
      std::lock_guard<std::mutex> lock(mutex);
      if (!flown) {
        if (failure.isOk()) {
          failure = Status::invalid("trials: map " + r.map + ", forest " + std::to_string(r.forest) +
                                    ", trial " + std::to_string(r.trial) + ": " + flown.status().message());
        }
        next = runs.size();
        return;
      }
      r.result = std::move(flown).value();
      ++done;
      if (progress) progress(done, static_cast<int>(runs.size()), r);
    }
  };
  std::vector<std::thread> pool;
  const int jobs = std::min<int>(config.jobs, static_cast<int>(runs.size()));
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (std::thread& th : pool) th.join();
  if (!failure) return failure;
  return runs;
}

Status writeTrials(const std::string& dir, const TrialsConfig& config, const std::vector<TrialRun>& runs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "forests", ec);
  if (ec) return Status::invalid("trials: cannot create " + dir + ": " + ec.message());

  // The forests, and per line whether any vehicle could fly it within the planner's band of heights
  // (sim::hasPassage: `no` is certain), which tells impossible lines from planner failures.
  std::map<int, sim::Forest> forests;
  for (const TrialRun& r : runs) {
    if (forests.count(r.forest)) continue;
    sim::ForestParams fp = config.flight.forest;
    fp.density_per_m2 = config.density_per_m2;
    fp.seed = r.forest_seed;
    Result<sim::Forest> forest = sim::Forest::generate(fp);
    if (!forest) return forest.status();
    forests.emplace(r.forest, std::move(forest).value());
  }
  std::map<std::pair<int, int>, bool> passage;
  for (const TrialRun& r : runs) {
    if (passage.count({r.forest, r.trial})) continue;
    sim::PassageParams pp;
    pp.radius_m = config.flight.monitor.robot_radius_m;
    pp.z_lo_m = pp.radius_m;
    pp.z_hi_m = r.result.mission.start_m.z() + planning::SearchOptions{}.vertical_margin_m;
    Result<bool> p = sim::hasPassage(forests.at(r.forest), r.result.mission, pp);
    if (!p) return p.status();
    passage[{r.forest, r.trial}] = p.value();
  }

  std::ofstream csv(fs::path(dir) / "runs.csv");
  std::ofstream paths(fs::path(dir) / "paths.csv");
  if (!csv || !paths) return Status::invalid("trials: cannot write into " + dir);
  csv << "run,map,velocity_m_s,forest,trial,forest_seed,mission_seed,outcome,success,time_s,path_length_m,"
         "squared_jerk_m2_s5,min_clearance_m,min_tree_clearance_m,ticks,fallback_ticks,resets,scroll_ms,"
         "occupancy_ms,edt_ms,plan_ms,start_x_m,start_y_m,goal_x_m,goal_y_m,passage\n";
  paths << "run,time_s,x_m,y_m,z_m\n";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const TrialRun& r = runs[i];
    const FlightResult& f = r.result;
    char line[1024];
    std::snprintf(
        line, sizeof line,
        "%zu,%s,%g,%d,%d,%llu,%llu,%s,%d,%.3f,%.3f,%.4f,%.4f,%.4f,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,"
        "%.3f,%.3f,%d\n",
        i, r.map.c_str(), r.velocity_m_s, r.forest, r.trial, static_cast<unsigned long long>(r.forest_seed),
        static_cast<unsigned long long>(r.mission_seed), std::string(sim::toString(f.run.outcome)).c_str(),
        f.success() ? 1 : 0, f.run.outcome_time_s, f.run.path_length_m, f.squared_jerk_m2_s5,
        f.run.min_clearance_m, f.run.min_tree_clearance_m, f.ticks, f.fallback_ticks, f.resets,
        f.times.scroll_ms, f.times.occupancy_ms, f.times.edt_ms, f.times.plan_ms, f.mission.start_m.x(),
        f.mission.start_m.y(), f.mission.goal_m.x(), f.mission.goal_m.y(),
        passage.at({r.forest, r.trial}) ? 1 : 0);
    csv << line;
    const double frame_period_s = 1.0 / config.flight.camera_rate_hz;
    const std::size_t every =
        std::max<std::size_t>(1, static_cast<std::size_t>(config.flight.camera_rate_hz / 4.0));
    for (std::size_t k = 0; k < f.path_m.size(); k += every) {
      std::snprintf(line, sizeof line, "%zu,%.2f,%.3f,%.3f,%.3f\n", i, k * frame_period_s, f.path_m[k].x(),
                    f.path_m[k].y(), f.path_m[k].z());
      paths << line;
    }
  }

  for (const auto& [f, forest] : forests) {
    std::ofstream trees(fs::path(dir) / "forests" / ("forest_" + std::to_string(f) + ".csv"));
    writeTreesCsv(trees, forest);
  }

  std::ofstream json(fs::path(dir) / "summary.json");
  if (!json) return Status::invalid("trials: cannot write summary.json into " + dir);
  json << "{\n  \"maps\": {\n";
  for (std::size_t mi = 0; mi < config.maps.size(); ++mi) {
    const std::string& map = config.maps[mi];
    std::vector<const TrialRun*> of_map;
    std::map<double, std::vector<const TrialRun*>> by_v;
    for (const TrialRun& r : runs) {
      if (r.map != map) continue;
      of_map.push_back(&r);
      by_v[r.velocity_m_s].push_back(&r);
    }
    json << "    " << jsonString(map) << ": {" << summaryJson(summarise(of_map))
         << ",\n      \"by_velocity\": {";
    bool first = true;
    for (const auto& [v, list] : by_v) {
      json << (first ? "\n" : ",\n") << "        " << jsonString(velocityKey(v)) << ": {"
           << summaryJson(summarise(list)) << "}";
      first = false;
    }
    json << "\n      }\n    }" << (mi + 1 < config.maps.size() ? "," : "") << "\n";
  }
  const FlightConfig& fc = config.flight;
  json << "  },\n  \"config\": {\"forests\": " << config.forests << ", \"trials\": " << config.trials
       << ", \"density_per_m2\": " << jsonNumber(config.density_per_m2) << ", \"seed\": " << config.seed
       << ", \"camera\": " << jsonString(std::string(sim::toString(fc.camera.mode)))
       << ", \"planner\": " << jsonString(fc.planner)
       << ", \"camera_rate_hz\": " << jsonNumber(fc.camera_rate_hz)
       << ", \"plan_rate_hz\": " << jsonNumber(fc.plan_rate_hz)
       << ", \"reference_speed_fraction\": " << jsonNumber(fc.reference_speed_fraction)
       << ", \"delay_plans\": " << (fc.delay_plans ? "true" : "false")
       << ", \"robot_radius_m\": " << jsonNumber(fc.monitor.robot_radius_m) << "}\n}\n";
  if (!json) return Status::invalid("trials: writing summary.json failed");
  return Status::ok();
}

}  // namespace scrollgrid::flight
