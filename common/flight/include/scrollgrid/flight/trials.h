#pragma once
// Campaigns of flights (thesis 5.4, Table 5.3): every map x velocity x forest x trial, run in parallel,
// written as one CSV row per run, the flown paths, the forests, and summary.json (docs/FLIGHT.md).
// Forest f and trial t are the same for every map and velocity (paired comparisons); results depend
// on the seed only, not on the number of jobs.

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/flight/flight.h"

namespace scrollgrid::flight {

struct TrialsConfig {
  std::vector<std::string> maps{"uniform64@0.15", "uniform64@0.3", "multires64x32L3@0.15"};
  int forests = 5;
  // World files to fly instead of generated forests (sim/world.h): forest f is worlds[f], and forests is
  // their number.
  std::vector<std::string> worlds;
  int trials = 2;  // start-goal lines per forest
  std::vector<double> velocities_m_s{1.0, 1.5, 2.0, 2.5, 3.0};
  double density_per_m2 = 0.1;
  std::uint64_t seed = 1;
  int jobs = 2;
  FlightConfig flight;  // everything else (camera mode, planner, rates); map, velocity, seeds are set per run

  Status validate() const;
};

// One run of the campaign.
struct TrialRun {
  std::string map;  // the spec string as given
  double velocity_m_s = 0.0;
  int forest = 0;
  int trial = 0;
  std::uint64_t forest_seed = 0;
  std::uint64_t mission_seed = 0;
  FlightResult result;   // of a resumed run (TrialsJournal), only the outcome and the squared jerk
  bool resumed = false;  // read back from an earlier, interrupted invocation of the campaign
};

struct MapSummary {
  int runs = 0;
  int successes = 0;
  double mean_jerk = 0.0;   // over successful runs, m^2/s^5 (NaN when none)
  double stdev_jerk = 0.0;  // sample standard deviation over successful runs (NaN below two)
  double successRate() const { return runs > 0 ? static_cast<double>(successes) / runs : 0.0; }
};
MapSummary summarise(const std::vector<const TrialRun*>& runs);

// Called after each run with (runs done, runs in all, the run); resumed runs count as done.
using TrialsProgress = std::function<void(int done, int total, const TrialRun& run)>;

// A campaign streamed into a directory: each run's row of runs.csv and its rows of paths.csv are appended
// (and flushed) as the run finishes, so a campaign that stops (killed, machine lost) resumes where it
// stopped. finish() then sorts runs.csv into run order and writes summary.json from it.
class TrialsJournal {
 public:
  // Creates dir. Without resume, starts runs.csv and paths.csv afresh. With resume, reads the runs
  // finished there: dir/campaign.txt must describe the same campaign (else an error naming both); a row
  // cut short by a kill is dropped, and so are path rows of runs without a row (they are flown again).
  static Result<std::unique_ptr<TrialsJournal>> open(const std::string& dir, const TrialsConfig& config,
                                                     bool resume);
  // The runs read back on resume, by run index (outcome and squared jerk; their rows stay as written).
  const std::map<std::size_t, TrialRun>& resumed() const { return resumed_; }
  // Appends a finished run, and writes dir/forests/forest_<f>.csv (its trees), forest_<f>_section.csv (their
  // cut at flight altitude) and forest_<f>.world (a Gazebo world of generated forests) with its forest's
  // first run, so that an unfinished campaign can be plotted. Thread-safe.
  Status append(std::size_t index, const TrialRun& run);
  // Once every run is in: runs.csv in run order and dir/summary.json over the values in runs.csv. Errors
  // when runs are missing.
  Status finish();

 private:
  TrialsJournal(std::string dir, TrialsConfig config) : dir_(std::move(dir)), config_(std::move(config)) {}
  Status readBack();
  Result<bool> passageOf(const TrialRun& run);
  // Writes dir/forests/forest_<f>.csv for the run's forest unless written already; under mutex_, or
  // before any run is appended.
  Status keepForest(const TrialRun& run);

  std::string dir_;
  TrialsConfig config_;
  std::map<std::size_t, TrialRun> resumed_;
  std::mutex mutex_;
  std::ofstream runs_csv_, paths_csv_;
  std::map<std::pair<int, int>, bool> passage_;  // per (forest, trial)
  std::set<int> forests_kept_;                   // forests whose trees are in dir/forests
};

// The runs of the campaign in a fixed order (map, velocity, forest, trial), flown forest by forest;
// errors if any flight fails to set up (bad configuration), not when it collides. With a journal, its
// resumed runs are not flown again and every new run is appended to it as it finishes.
Result<std::vector<TrialRun>> runTrials(const TrialsConfig& config, const TrialsProgress& progress = {},
                                        TrialsJournal* journal = nullptr);

// The whole campaign's files at once (a journal opened afresh, every run appended, finished):
// dir/runs.csv, dir/paths.csv (positions at 4 Hz, grouped by run), dir/forests/forest_<f>.csv (trees) and
// dir/summary.json: {"maps": {<spec>: {runs, success_rate, mean_jerk, stdev_jerk, by_velocity: {<v>:
// {...}}}}, plus the configuration}.
Status writeTrials(const std::string& dir, const TrialsConfig& config, const std::vector<TrialRun>& runs);

}  // namespace scrollgrid::flight
