// The in-process flight (flight.h), the EDT adapter (edt/edt_field.h) and campaigns (trials.h).

#include "scrollgrid/flight/flight.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "scrollgrid/edt/edt_field.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/flight/trials.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "support/forest_flight.h"
#include "support/random.h"

namespace scrollgrid {
namespace {

// A short mission: a 20 m square, start and goal 2 m outside it.
flight::FlightConfig shortFlight(double density) {
  flight::FlightConfig c;
  c.forest.side_m = 20.0;
  c.forest.density_per_m2 = density;
  c.forest.seed = 3;
  c.mission.margin_m = 2.0;
  c.mission.min_clearance_m = 1.0;
  c.mission.seed = 5;
  c.camera.mode = sim::DisparityMode::kIdeal;
  c.max_velocity_m_s = 2.0;
  return c;
}

TEST(EdtField, ForwardsTheTransformAndItsStamp) {
  const occupancy::OccupancyGrid g = test::warmedForestGrid("multires64x32L3");
  edt::EdtOptions opt;
  opt.incremental = false;
  edt::MultiresEdt e = edt::MultiresEdt::create(g.geometry().config(), opt).value();
  ASSERT_TRUE(e.computeBatch(g).isOk());
  edt::EdtField field(e);
  EXPECT_TRUE(std::isnan(field.stampS()));
  field.setStampS(4.5);
  EXPECT_EQ(field.stampS(), 4.5);
  EXPECT_EQ(field.truncationM(), e.truncationM());
  std::mt19937_64 rng = test::seededRng(11);
  std::uniform_real_distribution<double> u(-12.0, 12.0);
  const Eigen::Vector3d centre = test::forestFlightFrames()[test::kWarmupFrames - 1].body_position_m;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 500; ++i) pts.push_back(centre + Eigen::Vector3d(u(rng), u(rng), 0.2 * u(rng)));
  std::vector<double> d(pts.size()), d_edt(pts.size());
  std::vector<Eigen::Vector3d> grad(pts.size()), grad_edt(pts.size());
  field.distancesAt(pts, d, grad);
  e.distancesAt(pts, d_edt, grad_edt);
  int below_truncation = 0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector3d g1;
    EXPECT_EQ(field.distanceAt(pts[i], &g1), e.distanceAt(pts[i])) << i;
    EXPECT_EQ(d[i], d_edt[i]);
    EXPECT_EQ(grad[i], grad_edt[i]);
    EXPECT_EQ(g1, grad_edt[i]);
    below_truncation += d[i] < e.truncationM() ? 1 : 0;
  }
  EXPECT_GT(below_truncation, 10);  // the points do see obstacles
}

TEST(Flight, OpenSpaceReachesTheGoalSmoothly) {
  for (const char* planner : {"ewok", "guided"}) {
    flight::FlightConfig c = shortFlight(0.0);
    c.planner = planner;
    Result<flight::FlightResult> r = flight::fly(c);
    ASSERT_TRUE(r.isOk()) << r.status().message();
    const flight::FlightResult& f = r.value();
    EXPECT_EQ(f.run.outcome, sim::RunOutcome::kSuccess) << planner;
    EXPECT_EQ(f.fallback_ticks, 0) << planner;
    EXPECT_EQ(f.resets, 0) << planner;
    // Nearly straight: the path is at most 10 % longer than the mission.
    EXPECT_LT(f.run.path_length_m, 1.1 * f.mission.distanceM()) << planner;
    EXPECT_GT(f.run.path_length_m, f.mission.distanceM() - 1.0) << planner;
    EXPECT_GT(f.squared_jerk_m2_s5, 0.0);
    EXPECT_EQ(f.times.frames, static_cast<int>(f.path_m.size()) - 1);  // the last sample ends the flight
    EXPECT_EQ(f.times.ticks, f.ticks);
    EXPECT_EQ(static_cast<int>(f.extents.size()), f.ticks);
    // Ticks at 2 Hz, frames at 20 Hz.
    EXPECT_NEAR(f.times.frames, 10 * f.ticks, 10);
  }
}

TEST(Flight, SameConfigurationGivesTheSameFlight) {
  flight::FlightConfig c = shortFlight(0.08);
  c.camera.mode = sim::DisparityMode::kNoisy;
  c.planner = "guided";
  const flight::FlightResult a = flight::fly(c).value();
  const flight::FlightResult b = flight::fly(c).value();
  ASSERT_EQ(a.path_m.size(), b.path_m.size());
  for (std::size_t i = 0; i < a.path_m.size(); ++i) ASSERT_EQ(a.path_m[i], b.path_m[i]) << i;
  EXPECT_EQ(a.run.outcome, b.run.outcome);
  EXPECT_EQ(a.squared_jerk_m2_s5, b.squared_jerk_m2_s5);
  // Another camera seed changes the flight.
  c.camera.seed = 99;
  const flight::FlightResult other = flight::fly(c).value();
  bool differs = other.path_m.size() != a.path_m.size();
  for (std::size_t i = 0; !differs && i < a.path_m.size(); ++i) differs = other.path_m[i] != a.path_m[i];
  EXPECT_TRUE(differs);
}

TEST(Flight, ThroughTreesWithoutCollision) {
  // A sparse 20 m forest, ideal depth, the guided planner: the map and the EDT keep it off the trees.
  int successes = 0;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    flight::FlightConfig c = shortFlight(0.05);
    c.planner = "guided";
    c.forest.seed = seed;
    const flight::FlightResult f = flight::fly(c).value();
    EXPECT_NE(f.run.outcome, sim::RunOutcome::kCollision) << "seed " << seed;
    EXPECT_GE(f.run.min_tree_clearance_m, c.monitor.robot_radius_m) << "seed " << seed;
    successes += f.success() ? 1 : 0;
  }
  EXPECT_GE(successes, 3);
}

TEST(Flight, IncrementalAndBatchEdtFlyTheSame) {
  // The incremental EDT equals the batch one, so the flights are identical.
  flight::FlightConfig c = shortFlight(0.08);
  c.edt_mode = flight::EdtMode::kIncremental;
  const flight::FlightResult inc = flight::fly(c).value();
  c.edt_mode = flight::EdtMode::kBatch;
  const flight::FlightResult batch = flight::fly(c).value();
  ASSERT_EQ(inc.path_m.size(), batch.path_m.size());
  for (std::size_t i = 0; i < inc.path_m.size(); ++i) ASSERT_EQ(inc.path_m[i], batch.path_m[i]) << i;
}

TEST(Flight, DelayedPlansStillFly) {
  flight::FlightConfig c = shortFlight(0.0);
  c.delay_plans = true;
  const flight::FlightResult f = flight::fly(c).value();
  EXPECT_EQ(f.run.outcome, sim::RunOutcome::kSuccess);
}

TEST(Flight, BadConfigurationsAreRejected) {
  const auto rejects = [](auto change) {
    flight::FlightConfig c = shortFlight(0.0);
    change(c);
    Result<flight::FlightResult> r = flight::fly(c);
    return !r.isOk() && !r.status().message().empty();
  };
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.map = "uniform65"; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.map = "uniform64@abc"; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.map = "uniform64@0"; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.planner = "nope"; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.max_velocity_m_s = -1.0; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.max_velocity_m_s = std::nan(""); }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.plan_rate_hz = 40.0; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.camera_rate_hz = 0.0; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.reference_speed_fraction = 1.5; }));
  EXPECT_TRUE(rejects([](flight::FlightConfig& c) { c.truncation_m = 0.0; }));
}

// The yaw follows the velocity above 0.3 m/s; while hovering it turns (at most 0.8 rad/s) towards the
// planner's look-at point, and holds when there is none or it is within 0.5 m.
TEST(VelocityYaw, HoversTurningTowardsTheLookAtPoint) {
  flight::VelocityYaw yaw(0.0);
  sim::ReferenceState hover;
  hover.position_m = Eigen::Vector3d(1.0, 2.0, 1.0);
  yaw.steer(&hover, 0.0);
  yaw.steer(&hover, 1.0);
  EXPECT_EQ(hover.yaw_rad, 0.0);                  // no look-at point: holds
  yaw.setLookAt(Eigen::Vector3d(1.0, 7.0, 1.0));  // +y: pi / 2
  yaw.steer(&hover, 1.5);
  EXPECT_NEAR(hover.yaw_rad, 0.4, 1e-9);
  EXPECT_NEAR(hover.yaw_rate_rad_s, 0.8, 1e-9);
  yaw.steer(&hover, 10.0);
  EXPECT_NEAR(hover.yaw_rad, M_PI / 2, 1e-9);
  yaw.setLookAt(Eigen::Vector3d(1.3, 1.7, 3.0));  // within 0.5 m horizontally: holds
  yaw.steer(&hover, 11.0);
  EXPECT_NEAR(hover.yaw_rad, M_PI / 2, 1e-9);
  sim::ReferenceState moving = hover;  // flying along -x: the velocity wins over the look-at point
  moving.velocity_m_s = Eigen::Vector3d(-1.0, 0.0, 0.0);
  yaw.setLookAt(Eigen::Vector3d(1.0, 7.0, 1.0));
  yaw.steer(&moving, 20.0);
  EXPECT_NEAR(std::abs(moving.yaw_rad), M_PI, 1e-9);
}

TEST(GridSpec, ParsesKeysAndResolutions) {
  Result<occupancy::GridSpec> a = occupancy::parseGridSpec("uniform64@0.3");
  ASSERT_TRUE(a.isOk());
  EXPECT_EQ(a.value().key, "uniform64");
  EXPECT_DOUBLE_EQ(a.value().options.grid.finest_cell_m, 0.3);
  Result<occupancy::GridSpec> b = occupancy::parseGridSpec("multires64x32L3");
  ASSERT_TRUE(b.isOk());
  EXPECT_DOUBLE_EQ(b.value().options.grid.finest_cell_m, 0.15);
  EXPECT_EQ(b.value().options.grid.num_levels, 3);
  for (const char* bad :
       {"", "@0.15", "multires", "uniform64@", "uniform64@0.15x", "uniform64@-1", "uniform64@nan"}) {
    EXPECT_FALSE(occupancy::parseGridSpec(bad).isOk()) << bad;
  }
}

TEST(Trials, SummaryStatistics) {
  std::vector<flight::TrialRun> runs(4);
  const double jerks[] = {10.0, 20.0, 30.0, 1000.0};
  for (int i = 0; i < 4; ++i) {
    runs[i].result.run.outcome = i < 3 ? sim::RunOutcome::kSuccess : sim::RunOutcome::kCollision;
    runs[i].result.squared_jerk_m2_s5 = jerks[i];
  }
  std::vector<const flight::TrialRun*> ptrs;
  for (const auto& r : runs) ptrs.push_back(&r);
  const flight::MapSummary s = flight::summarise(ptrs);
  EXPECT_EQ(s.runs, 4);
  EXPECT_EQ(s.successes, 3);
  EXPECT_DOUBLE_EQ(s.successRate(), 0.75);
  EXPECT_DOUBLE_EQ(s.mean_jerk, 20.0);  // failures do not count
  EXPECT_DOUBLE_EQ(s.stdev_jerk, 10.0);
  const flight::MapSummary one = flight::summarise({ptrs[0], ptrs[3]});
  EXPECT_DOUBLE_EQ(one.mean_jerk, 10.0);
  EXPECT_TRUE(std::isnan(one.stdev_jerk));
  EXPECT_TRUE(std::isnan(flight::summarise({ptrs[3]}).mean_jerk));
}

// Two maps x two forests x one line at 1.5 m/s in a 20 m forest.
flight::TrialsConfig smallCampaign(std::uint64_t seed, int jobs) {
  flight::TrialsConfig t;
  t.maps = {"uniform64@0.3", "multires64x32L3@0.15"};
  t.forests = 2;
  t.trials = 1;
  t.velocities_m_s = {1.5};
  t.density_per_m2 = 0.04;
  t.seed = seed;
  t.flight = shortFlight(0.0);
  t.jobs = jobs;
  return t;
}

TEST(Trials, DeterministicWhateverTheJobsAndWrittenOut) {
  flight::TrialsConfig t = smallCampaign(7, 1);
  t.flight.camera.mode = sim::DisparityMode::kNoisy;
  int calls = 0;
  const std::vector<flight::TrialRun> one =
      flight::runTrials(t, [&](int done, int total, const flight::TrialRun&) {
        ++calls;
        EXPECT_LE(done, total);
      }).value();
  EXPECT_EQ(calls, 4);
  t.jobs = 2;
  const std::vector<flight::TrialRun> two = flight::runTrials(t).value();
  ASSERT_EQ(one.size(), 4u);
  ASSERT_EQ(two.size(), 4u);
  for (std::size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].map, two[i].map);
    EXPECT_EQ(one[i].forest_seed, two[i].forest_seed);
    EXPECT_EQ(one[i].result.run.outcome, two[i].result.run.outcome);
    EXPECT_EQ(one[i].result.path_m, two[i].result.path_m);
    EXPECT_EQ(one[i].result.squared_jerk_m2_s5, two[i].result.squared_jerk_m2_s5);
  }
  // Forest f is the same for every map (paired comparisons); forests differ from each other.
  EXPECT_EQ(one[0].forest_seed, one[2].forest_seed);
  EXPECT_NE(one[0].forest_seed, one[1].forest_seed);

  const std::string dir = (std::filesystem::temp_directory_path() / "scrollgrid_trials_test").string();
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(flight::writeTrials(dir, t, one).isOk());
  std::ifstream json(dir + "/summary.json");
  std::stringstream ss;
  ss << json.rdbuf();
  const std::string text = ss.str();
  for (const char* key :
       {"\"maps\"", "\"uniform64@0.3\"", "\"multires64x32L3@0.15\"", "\"runs\": 2", "\"success_rate\"",
        "\"mean_jerk\"", "\"stdev_jerk\"", "\"by_velocity\"", "\"1.5\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  std::ifstream csv(dir + "/runs.csv");
  int lines = 0;
  for (std::string line; std::getline(csv, line);) {
    // The last column says whether the line has a passage (0 or 1).
    const std::string last = line.substr(line.rfind(',') + 1);
    if (lines++ == 0) {
      EXPECT_EQ(last, "passage");
    } else {
      EXPECT_TRUE(last == "0" || last == "1") << line;
    }
  }
  EXPECT_EQ(lines, 5);  // header + 4 runs
  EXPECT_TRUE(std::filesystem::exists(dir + "/forests/forest_1.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir + "/paths.csv"));
  std::filesystem::remove_all(dir);
}

std::string fileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// runs.csv without its wall-clock columns (scroll_ms .. plan_ms, the 18th to 21st).
std::string withoutTimes(const std::string& csv) {
  std::string out;
  std::stringstream ss(csv);
  for (std::string l; std::getline(ss, l);) {
    std::size_t from = 0;
    for (int c = 0; c < 17; ++c) from = l.find(',', from) + 1;
    std::size_t to = from;
    for (int c = 0; c < 4; ++c) to = l.find(',', to) + 1;
    out += l.substr(0, from) + l.substr(to) + "\n";
  }
  return out;
}

std::vector<std::string> sortedLines(const std::string& text) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  std::sort(lines.begin(), lines.end());
  return lines;
}

// A campaign killed part-way (two runs written, a third cut off between its path and its row, a row cut
// short) goes on with the same journal: the result equals the uninterrupted campaign's (runs.csv but for
// its wall-clock times, summary.json byte for byte), and paths.csv holds each run's rows once. Another
// campaign's directory, or a row of another run, is refused.
TEST(Trials, InterruptedCampaignResumesToTheSameResult) {
  const flight::TrialsConfig t = smallCampaign(11, 2);
  namespace fs = std::filesystem;
  const std::string whole = (fs::temp_directory_path() / "scrollgrid_trials_whole").string();
  const std::string cut = (fs::temp_directory_path() / "scrollgrid_trials_cut").string();
  fs::remove_all(whole);
  fs::remove_all(cut);
  auto journal = flight::TrialsJournal::open(whole, t, /*resume=*/false);
  ASSERT_TRUE(journal.isOk()) << journal.status().message();
  const std::vector<flight::TrialRun> runs = flight::runTrials(t, {}, journal.value().get()).value();
  ASSERT_TRUE(journal.value()->finish().isOk());
  EXPECT_TRUE(runs[0].result.path_m.empty());  // the journal holds the paths

  // The interrupted state: runs 2 and 0 finished (in that order), run 3's path written but not its row,
  // run 1's row cut short.
  fs::create_directories(cut);
  fs::copy_file(whole + "/campaign.txt", cut + "/campaign.txt");
  const std::vector<std::string> rows = [&] {
    std::vector<std::string> v;
    std::stringstream ss(fileText(whole + "/runs.csv"));
    for (std::string l; std::getline(ss, l);) v.push_back(l);
    return v;
  }();
  ASSERT_EQ(rows.size(), 5u);
  std::ofstream(cut + "/runs.csv") << rows[0] << "\n"
                                   << rows[3] << "\n"
                                   << rows[1] << "\n"
                                   << rows[2].substr(0, 20);
  {
    std::ofstream paths(cut + "/paths.csv");
    std::stringstream ss(fileText(whole + "/paths.csv"));
    for (std::string l; std::getline(ss, l);) {
      if (l[0] != '1') paths << l << "\n";  // the header, runs 0, 2 and 3
    }
    paths << "1,0.00,1.0";  // and the start of run 1's, cut short
  }
  auto resumed = flight::TrialsJournal::open(cut, t, /*resume=*/true);
  ASSERT_TRUE(resumed.isOk()) << resumed.status().message();
  ASSERT_EQ(resumed.value()->resumed().size(), 2u);
  EXPECT_TRUE(resumed.value()->resumed().count(0) && resumed.value()->resumed().count(2));
  // The trees of each forest are written with its first kept run, so an unfinished campaign can be
  // plotted.
  const auto trees = [](const std::string& dir, int forest) {
    return fileText(dir + "/forests/forest_" + std::to_string(forest) + ".csv");
  };
  for (const int f : {runs[0].forest, runs[2].forest}) {
    EXPECT_FALSE(trees(cut, f).empty()) << "forest " << f;
    EXPECT_EQ(trees(cut, f), trees(whole, f)) << "forest " << f;
  }
  int flown = 0;
  const std::vector<flight::TrialRun> rest = flight::runTrials(
                                                 t,
                                                 [&](int done, int total, const flight::TrialRun& r) {
                                                   ++flown;
                                                   EXPECT_FALSE(r.resumed);
                                                   EXPECT_GT(done, 2);
                                                   EXPECT_EQ(total, 4);
                                                 },
                                                 resumed.value().get())
                                                 .value();
  EXPECT_EQ(flown, 2);
  ASSERT_EQ(rest.size(), 4u);
  ASSERT_TRUE(resumed.value()->finish().isOk());
  EXPECT_EQ(withoutTimes(fileText(cut + "/runs.csv")), withoutTimes(fileText(whole + "/runs.csv")));
  EXPECT_EQ(fileText(cut + "/summary.json"), fileText(whole + "/summary.json"));
  EXPECT_EQ(sortedLines(fileText(cut + "/paths.csv")), sortedLines(fileText(whole + "/paths.csv")));
  for (const flight::TrialRun& r : runs) EXPECT_EQ(trees(cut, r.forest), trees(whole, r.forest));

  flight::TrialsConfig other = t;
  other.seed = 12;
  Result<std::unique_ptr<flight::TrialsJournal>> wrong = flight::TrialsJournal::open(cut, other, true);
  ASSERT_FALSE(wrong.isOk());
  EXPECT_NE(wrong.status().message().find("another campaign"), std::string::npos) << wrong.status().message();
  std::string swapped = rows[0] + "\n" + rows[1] + "\n";
  swapped.replace(swapped.find("\n0,") + 1, 1, "1");  // run 0's row under index 1
  std::ofstream(cut + "/runs.csv") << swapped;
  wrong = flight::TrialsJournal::open(cut, t, true);
  ASSERT_FALSE(wrong.isOk());
  EXPECT_NE(wrong.status().message().find("another run"), std::string::npos) << wrong.status().message();
  fs::remove_all(whole);
  fs::remove_all(cut);
}

TEST(Trials, BadConfigurationsAreRejected) {
  flight::TrialsConfig t;
  t.maps = {"uniform64", "uniform64"};
  EXPECT_FALSE(flight::runTrials(t).isOk());
  t.maps = {"bogus@0.1"};
  EXPECT_FALSE(flight::runTrials(t).isOk());
  t.maps = {"uniform64"};
  t.velocities_m_s = {};
  EXPECT_FALSE(flight::runTrials(t).isOk());
  t.velocities_m_s = {0.0};
  EXPECT_FALSE(flight::runTrials(t).isOk());
  t.velocities_m_s = {1.0};
  t.forests = 0;
  EXPECT_FALSE(flight::runTrials(t).isOk());
}

}  // namespace
}  // namespace scrollgrid
