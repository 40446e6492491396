#include "scrollgrid/flight/trials.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/planning/corridor_search.h"
#include "scrollgrid/sim/world.h"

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

constexpr const char* kRunsHeader =
    "run,map,velocity_m_s,forest,trial,forest_seed,mission_seed,outcome,success,time_s,path_length_m,"
    "squared_jerk_m2_s5,min_clearance_m,min_tree_clearance_m,ticks,fallback_ticks,resets,scroll_ms,"
    "occupancy_ms,edt_ms,plan_ms,start_x_m,start_y_m,goal_x_m,goal_y_m,passage";
constexpr const char* kPathsHeader = "run,time_s,x_m,y_m,z_m";

// What makes two invocations the same campaign (campaign.txt): everything that decides a run's result
// or the set of runs.
std::string campaignText(const TrialsConfig& c) {
  std::ostringstream o;
  o << "maps";
  for (const std::string& m : c.maps) o << ' ' << m;
  o << "\nvelocities_m_s";
  for (double v : c.velocities_m_s) o << ' ' << velocityKey(v);
  const FlightConfig& f = c.flight;
  o << "\nforests " << c.forests;
  for (const std::string& w : c.worlds) o << "\nworld " << w;
  o << "\ntrees " << sim::toString(f.forest.trees) << "\ntrials " << c.trials << "\ndensity_per_m2 "
    << jsonNumber(c.density_per_m2) << "\nseed " << c.seed << "\ncamera " << sim::toString(f.camera.mode)
    << "\nplanner " << f.planner << "\ncamera_rate_hz " << jsonNumber(f.camera_rate_hz) << "\nplan_rate_hz "
    << jsonNumber(f.plan_rate_hz) << "\nreference_speed_fraction " << jsonNumber(f.reference_speed_fraction)
    << "\ndelay_plans " << (f.delay_plans ? 1 : 0) << "\nrobot_radius_m "
    << jsonNumber(f.monitor.robot_radius_m) << "\n";
  if (f.yaw_along_velocity) o << "yaw velocity\n";  // only then: older campaigns stay the same campaign
  if (f.max_hit_range_m > 0.0) o << "max_hit_range_m " << jsonNumber(f.max_hit_range_m) << "\n";
  if (f.disparity_min_support > 0) o << "disparity_min_support " << f.disparity_min_support << "\n";
  if (f.hit_guard) o << "hit_guard 1\n";
  return o.str();
}

// The campaign's runs in their fixed order, seeds set, not flown.
std::vector<TrialRun> plannedRuns(const TrialsConfig& config) {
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
  return runs;
}

// The columns of runs.csv that name a run (map to mission_seed), as written.
std::string runKey(std::size_t index, const TrialRun& r) {
  char line[512];
  std::snprintf(line, sizeof line, "%zu,%s,%g,%d,%d,%llu,%llu", index, r.map.c_str(), r.velocity_m_s,
                r.forest, r.trial, static_cast<unsigned long long>(r.forest_seed),
                static_cast<unsigned long long>(r.mission_seed));
  return line;
}

std::string runRow(std::size_t index, const TrialRun& r, bool passage) {
  const FlightResult& f = r.result;
  char line[1024];
  std::snprintf(line, sizeof line,
                ",%s,%d,%.3f,%.3f,%.4f,%.4f,%.4f,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%d\n",
                std::string(sim::toString(f.run.outcome)).c_str(), f.success() ? 1 : 0, f.run.outcome_time_s,
                f.run.path_length_m, f.squared_jerk_m2_s5, f.run.min_clearance_m, f.run.min_tree_clearance_m,
                f.ticks, f.fallback_ticks, f.resets, f.times.scroll_ms, f.times.occupancy_ms, f.times.edt_ms,
                f.times.plan_ms, f.mission.start_m.x(), f.mission.start_m.y(), f.mission.goal_m.x(),
                f.mission.goal_m.y(), passage ? 1 : 0);
  return runKey(index, r) + line;
}

// Positions at 4 Hz.
std::string pathRows(std::size_t index, const TrialRun& r, double camera_rate_hz) {
  std::string out;
  const FlightResult& f = r.result;
  const double frame_period_s = 1.0 / camera_rate_hz;
  const std::size_t every = std::max<std::size_t>(1, static_cast<std::size_t>(camera_rate_hz / 4.0));
  char line[160];
  for (std::size_t k = 0; k < f.path_m.size(); k += every) {
    std::snprintf(line, sizeof line, "%zu,%.2f,%.3f,%.3f,%.3f\n", index, k * frame_period_s, f.path_m[k].x(),
                  f.path_m[k].y(), f.path_m[k].z());
    out += line;
  }
  return out;
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1) {
    out.push_back(line.substr(start, comma - start));
  }
  out.push_back(line.substr(start));
  return out;
}

// The complete lines of a file (a last line without its newline was cut short and is left out).
std::vector<std::string> completeLines(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string all = text.str();
  std::vector<std::string> lines;
  std::size_t start = 0;
  for (std::size_t nl; (nl = all.find('\n', start)) != std::string::npos; start = nl + 1) {
    lines.push_back(all.substr(start, nl - start));
  }
  return lines;
}

// Leading run index of a CSV line, or -1.
long long leadingIndex(const std::string& line) {
  long long v = 0;
  std::size_t i = 0;
  for (; i < line.size() && line[i] >= '0' && line[i] <= '9'; ++i) v = v * 10 + (line[i] - '0');
  return i > 0 && i < line.size() && line[i] == ',' ? v : -1;
}

Status replaceFile(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << content;
    if (!out.flush()) return Status::invalid("trials: cannot write " + tmp.string());
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Status::invalid("trials: cannot replace " + path.string() + ": " + ec.message());
  return Status::ok();
}

// A row of runs.csv read back: which run it is, its outcome and squared jerk (the rest of its values
// stay in the row), and its line's passage. Errors name `where` (file and line) when the row is not
// one of `planned`'s runs as written by runRow.
struct RowRun {
  std::size_t index = 0;
  TrialRun run;
  bool passage = false;
};
Result<RowRun> parseRunRow(const std::string& line, const std::vector<TrialRun>& planned,
                           const std::string& where) {
  static const std::size_t columns = splitCsv(kRunsHeader).size();
  const std::vector<std::string> f = splitCsv(line);
  const long long index = leadingIndex(line);
  if (f.size() != columns || index < 0 || static_cast<std::size_t>(index) >= planned.size()) {
    return Status::invalid("trials: " + where + " is not a run of this campaign");
  }
  RowRun out;
  out.index = static_cast<std::size_t>(index);
  out.run = planned[out.index];
  if (line.rfind(runKey(out.index, out.run) + ",", 0) != 0) {
    return Status::invalid("trials: " + where + " names another run than run " + std::to_string(index) +
                           " of this campaign");
  }
  bool known = false;
  for (sim::RunOutcome o :
       {sim::RunOutcome::kSuccess, sim::RunOutcome::kCollision, sim::RunOutcome::kTimeout}) {
    if (f[7] == sim::toString(o)) {
      out.run.result.run.outcome = o;
      known = true;
    }
  }
  char* end = nullptr;
  out.run.result.squared_jerk_m2_s5 = std::strtod(f[11].c_str(), &end);
  if (!known || end == f[11].c_str() || (f.back() != "0" && f.back() != "1")) {
    return Status::invalid("trials: " + where + " has a bad outcome, jerk or passage");
  }
  out.passage = f.back() == "1";
  return out;
}

// The flight config of a run of the campaign (its forest, map, velocity and seeds).
FlightConfig flightOf(const TrialsConfig& config, const TrialRun& r) {
  FlightConfig fc = config.flight;
  fc.map = r.map;
  fc.max_velocity_m_s = r.velocity_m_s;
  fc.forest.density_per_m2 = config.density_per_m2;
  fc.forest.seed = r.forest_seed;
  if (!config.worlds.empty()) fc.world = config.worlds[static_cast<std::size_t>(r.forest)];
  fc.mission.seed = r.mission_seed;
  fc.camera.seed = mix(r.mission_seed ^ 0x5EEDull);
  return fc;
}

// The forest a run of the campaign flies through.
Result<sim::Forest> forestOf(const TrialsConfig& config, const TrialRun& r) {
  return makeForest(flightOf(config, r));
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
  if (!worlds.empty() && static_cast<std::size_t>(forests) != worlds.size())
    return Status::invalid("trials: with world files, forests is their number");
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

Result<std::vector<TrialRun>> runTrials(const TrialsConfig& config, const TrialsProgress& progress,
                                        TrialsJournal* journal) {
  if (Status s = config.validate(); !s) return s;
  std::vector<TrialRun> runs = plannedRuns(config);
  std::vector<std::size_t> to_fly;
  int done = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (journal != nullptr && journal->resumed().count(i)) {
      runs[i] = journal->resumed().at(i);
      ++done;
    } else {
      to_fly.push_back(i);
    }
  }

  // Flown forest by forest (every map and velocity of a line in turn), so that the runs finished when
  // a long campaign is interrupted are a balanced sample of all maps and velocities.
  std::stable_sort(to_fly.begin(), to_fly.end(), [&](std::size_t a, std::size_t b) {
    return std::pair(runs[a].forest, runs[a].trial) < std::pair(runs[b].forest, runs[b].trial);
  });
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  Status failure;
  const auto worker = [&] {
    for (std::size_t n = next++; n < to_fly.size(); n = next++) {
      TrialRun& r = runs[to_fly[n]];
      Result<FlightResult> flown = fly(flightOf(config, r));
      Status appended = Status::ok();
      if (flown) {
        r.result = std::move(flown).value();
        if (journal != nullptr) {
          appended = journal->append(to_fly[n], r);
          // The journal holds the path; the campaign's summary needs the outcome and jerk only.
          r.result.path_m = {};
          r.result.extents = {};
          r.result.tick_log = {};
        }
      }
      std::lock_guard<std::mutex> lock(mutex);
      if (!flown || !appended) {
        if (failure.isOk()) {
          failure = Status::invalid("trials: map " + r.map + ", forest " + std::to_string(r.forest) +
                                    ", trial " + std::to_string(r.trial) + ": " +
                                    (flown ? appended.message() : flown.status().message()));
        }
        next = to_fly.size();
        return;
      }
      ++done;
      if (progress) progress(done, static_cast<int>(runs.size()), r);
    }
  };
  std::vector<std::thread> pool;
  const int jobs = std::min<int>(config.jobs, static_cast<int>(to_fly.size()));
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (std::thread& th : pool) th.join();
  if (!failure) return failure;
  return runs;
}

Result<std::unique_ptr<TrialsJournal>> TrialsJournal::open(const std::string& dir, const TrialsConfig& config,
                                                           bool resume) {
  namespace fs = std::filesystem;
  if (Status s = config.validate(); !s) return s;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "forests", ec);
  if (ec) return Status::invalid("trials: cannot create " + dir + ": " + ec.message());
  std::unique_ptr<TrialsJournal> j(new TrialsJournal(dir, config));
  const fs::path campaign = fs::path(dir) / "campaign.txt";
  const std::string text = campaignText(config);
  if (resume && fs::exists(fs::path(dir) / "runs.csv")) {
    std::ifstream in(campaign);
    std::ostringstream had;
    had << in.rdbuf();
    if (had.str() != text) {
      return Status::invalid("trials: " + dir + " holds another campaign (" + campaign.string() +
                             "); resume it with the options it was started with, or use another --out");
    }
    if (Status s = j->readBack(); !s) return s;
  } else {
    if (Status s = replaceFile(fs::path(dir) / "runs.csv", std::string(kRunsHeader) + "\n"); !s) return s;
    if (Status s = replaceFile(fs::path(dir) / "paths.csv", std::string(kPathsHeader) + "\n"); !s) return s;
    if (Status s = replaceFile(campaign, text); !s) return s;
  }
  j->runs_csv_.open(fs::path(dir) / "runs.csv", std::ios::binary | std::ios::app);
  j->paths_csv_.open(fs::path(dir) / "paths.csv", std::ios::binary | std::ios::app);
  if (!j->runs_csv_ || !j->paths_csv_) return Status::invalid("trials: cannot append to the files in " + dir);
  return j;
}

Status TrialsJournal::readBack() {
  namespace fs = std::filesystem;
  const std::vector<TrialRun> planned = plannedRuns(config_);
  const fs::path runs_path = fs::path(dir_) / "runs.csv";
  const std::vector<std::string> lines = completeLines(runs_path);
  if (lines.empty() || lines[0] != kRunsHeader) {
    return Status::invalid("trials: " + runs_path.string() + " does not start with the runs header");
  }
  std::string kept = std::string(kRunsHeader) + "\n";
  for (std::size_t n = 1; n < lines.size(); ++n) {
    Result<RowRun> row =
        parseRunRow(lines[n], planned, runs_path.string() + " line " + std::to_string(n + 1));
    if (!row) return row.status();
    if (resumed_.count(row.value().index)) continue;  // a duplicate: the first one stands
    RowRun& r = row.value();
    r.run.resumed = true;
    passage_[{r.run.forest, r.run.trial}] = r.passage;
    if (Status s = keepForest(r.run); !s) return s;
    resumed_.emplace(r.index, std::move(r.run));
    kept += lines[n] + "\n";
  }
  if (Status s = replaceFile(runs_path, kept); !s) return s;

  // Path rows of runs that have no row (cut off between the two writes) go; they are flown again.
  const fs::path paths_path = fs::path(dir_) / "paths.csv";
  std::ifstream in(paths_path, std::ios::binary);
  const fs::path tmp = paths_path.string() + ".tmp";
  std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
  out << kPathsHeader << "\n";
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline: cut short
    const long long index = leadingIndex(line);
    if (index >= 0 && resumed_.count(static_cast<std::size_t>(index))) out << line << "\n";
  }
  if (!out.flush()) return Status::invalid("trials: cannot write " + tmp.string());
  out.close();
  std::error_code ec;
  fs::rename(tmp, paths_path, ec);
  if (ec) return Status::invalid("trials: cannot replace " + paths_path.string() + ": " + ec.message());
  return Status::ok();
}

Result<bool> TrialsJournal::passageOf(const TrialRun& r) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = passage_.find({r.forest, r.trial}); it != passage_.end()) return it->second;
  }
  // Whether any vehicle could fly the line within the planner's band of heights (sim::hasPassage: `no`
  // is certain), which tells impossible lines from planner failures.
  Result<sim::Forest> forest = forestOf(config_, r);
  if (!forest) return forest.status();
  sim::PassageParams pp;
  pp.radius_m = config_.flight.monitor.robot_radius_m;
  pp.z_lo_m = pp.radius_m;
  pp.z_hi_m = r.result.mission.start_m.z() + planning::SearchOptions{}.vertical_margin_m;
  Result<bool> p = sim::hasPassage(forest.value(), r.result.mission, pp);
  if (!p) return p.status();
  std::lock_guard<std::mutex> lock(mutex_);
  passage_[{r.forest, r.trial}] = p.value();
  return p.value();
}

Status TrialsJournal::keepForest(const TrialRun& r) {
  if (forests_kept_.count(r.forest)) return Status::ok();
  Result<sim::Forest> forest = forestOf(config_, r);
  if (!forest) return forest.status();
  std::ostringstream trees;
  writeTreesCsv(trees, forest.value());
  const std::filesystem::path path =
      std::filesystem::path(dir_) / "forests" / ("forest_" + std::to_string(r.forest) + ".csv");
  if (Status s = replaceFile(path, trees.str()); !s) return s;
  // Its cut at flight altitude, for the path plots of mesh and OctoMap forests.
  std::ostringstream section;
  writeSectionCsv(section, forest.value(), config_.flight.mission.altitude_m);
  std::filesystem::path section_path = path;
  section_path.replace_filename("forest_" + std::to_string(r.forest) + "_section.csv");
  if (Status s = replaceFile(section_path, section.str()); !s) return s;
  // And as a Gazebo world, so that the forest opens in Gazebo (the world files flown are already such).
  if (config_.worlds.empty()) {
    std::filesystem::path world = path;
    if (Status s = sim::saveWorld(world.replace_extension(".world").string(), forest.value()); !s) return s;
  }
  forests_kept_.insert(r.forest);
  return Status::ok();
}

Status TrialsJournal::append(std::size_t index, const TrialRun& run) {
  Result<bool> passage = passageOf(run);
  if (!passage) return passage.status();
  const std::string paths = pathRows(index, run, config_.flight.camera_rate_hz);
  const std::string row = runRow(index, run, passage.value());
  std::lock_guard<std::mutex> lock(mutex_);
  if (Status s = keepForest(run); !s) return s;
  // The path first: a kill between the two leaves path rows without a run row, which resuming drops.
  paths_csv_ << paths;
  paths_csv_.flush();
  runs_csv_ << row;
  runs_csv_.flush();
  if (!paths_csv_ || !runs_csv_) return Status::invalid("trials: writing into " + dir_ + " failed");
  return Status::ok();
}

Status TrialsJournal::finish() {
  namespace fs = std::filesystem;
  const std::string& dir = dir_;
  const TrialsConfig& config = config_;
  std::lock_guard<std::mutex> lock(mutex_);
  runs_csv_.close();
  paths_csv_.close();
  // runs.csv in run order (rows were appended as runs finished); the summary is over its values, so a
  // resumed campaign's equals an uninterrupted one's.
  const fs::path runs_path = fs::path(dir) / "runs.csv";
  const std::vector<std::string> lines = completeLines(runs_path);
  if (lines.empty()) return Status::invalid("trials: " + runs_path.string() + " is empty");
  const std::vector<TrialRun> planned = plannedRuns(config);
  std::vector<std::optional<TrialRun>> by_index(planned.size());
  std::vector<const std::string*> row_of(planned.size(), nullptr);
  for (std::size_t n = 1; n < lines.size(); ++n) {
    Result<RowRun> row =
        parseRunRow(lines[n], planned, runs_path.string() + " line " + std::to_string(n + 1));
    if (!row) return row.status();
    if (by_index[row.value().index]) continue;  // a duplicate: the first one stands
    row_of[row.value().index] = &lines[n];
    by_index[row.value().index] = std::move(row.value().run);
  }
  std::string sorted = std::string(kRunsHeader) + "\n";
  std::vector<TrialRun> runs;
  for (std::size_t i = 0; i < planned.size(); ++i) {
    if (!by_index[i]) {
      return Status::invalid("trials: " + runs_path.string() + " lacks run " + std::to_string(i) +
                             " of the campaign's " + std::to_string(planned.size()));
    }
    sorted += *row_of[i] + "\n";
    runs.push_back(std::move(*by_index[i]));
  }
  if (Status s = replaceFile(runs_path, sorted); !s) return s;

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

Status writeTrials(const std::string& dir, const TrialsConfig& config, const std::vector<TrialRun>& runs) {
  Result<std::unique_ptr<TrialsJournal>> journal = TrialsJournal::open(dir, config, false);
  if (!journal) return journal.status();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (Status s = journal.value()->append(i, runs[i]); !s) return s;
  }
  return journal.value()->finish();
}

}  // namespace scrollgrid::flight
