#pragma once
// Campaigns of flights (thesis 5.4, Table 5.3): every map x velocity x forest x trial, run in parallel,
// written as one CSV row per run, the flown paths, the forests, and summary.json (docs/FLIGHT.md).
// Forest f and trial t are the same for every map and velocity (paired comparisons); results depend
// on the seed only, not on the number of jobs.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/flight/flight.h"

namespace scrollgrid::flight {

struct TrialsConfig {
  std::vector<std::string> maps{"uniform64@0.15", "uniform64@0.3", "multires64x32L3@0.15"};
  int forests = 5;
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
  FlightResult result;
};

struct MapSummary {
  int runs = 0;
  int successes = 0;
  double mean_jerk = 0.0;   // over successful runs, m^2/s^5 (NaN when none)
  double stdev_jerk = 0.0;  // sample standard deviation over successful runs (NaN below two)
  double successRate() const { return runs > 0 ? static_cast<double>(successes) / runs : 0.0; }
};
MapSummary summarise(const std::vector<const TrialRun*>& runs);

// Called after each run with (runs done, runs in all, the run).
using TrialsProgress = std::function<void(int done, int total, const TrialRun& run)>;

// The runs of the campaign in a fixed order (map, velocity, forest, trial); errors if any flight fails
// to set up (bad configuration), not when it collides.
Result<std::vector<TrialRun>> runTrials(const TrialsConfig& config, const TrialsProgress& progress = {});

// Writes dir/runs.csv, dir/paths.csv (positions at 4 Hz), dir/forests/forest_<f>.csv (trees) and
// dir/summary.json: {"maps": {<spec>: {runs, success_rate, mean_jerk, stdev_jerk, by_velocity: {<v>:
// {...}}}}, plus the configuration}. Creates dir.
Status writeTrials(const std::string& dir, const TrialsConfig& config, const std::vector<TrialRun>& runs);

}  // namespace scrollgrid::flight
