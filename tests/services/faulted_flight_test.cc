// Flights of the chained nodes (services/chain) with faults injected on one link at a time: random drops
// of 10, 30 and 50 % and bursts of 10 on disparity, map_delta, edt_update and trajectory, from 2 s to
// 8 s of the flight. The vehicle must not collide; once the faults stop, within one keyframe period (1 s)
// the EDT is in sync and its distances equal a batch EDT of the mapper's grid, and the planner holds the
// EDT's field. Each flight prints its success, the EDT's times to resynchronise and the replanning ticks
// spent in the fallback (`scrollgrid faults` runs the same flights over more forests).

#include <algorithm>
#include <cstdio>
#include <numeric>
#include <string>
#include <tuple>

#include <gtest/gtest.h>

#include "chain_checks.h"

namespace scrollgrid::services {
namespace {

constexpr double kFaultsFrom = 2.0, kFaultsUntil = 8.0;

struct Mode {
  const char* name;
  double drop;
  int burst;
};
constexpr Mode kModes[] = {{"drop10", 0.1, 1}, {"drop30", 0.3, 1}, {"drop50", 0.5, 1}, {"burst10", 0.05, 10}};
constexpr const char* kLinks[] = {"disparity", "map_delta", "edt_update", "trajectory"};

ChainConfig faultedChain(const std::string& link, const Mode& mode, std::uint64_t seed) {
  ChainConfig c = smallChain(0.03, 2);
  c.planner.planner = "guided";
  transport::FaultSpec& f = c.faults[link];
  f.drop = mode.drop;
  f.burst = mode.burst;
  f.seed = seed;
  c.faults_from_s = kFaultsFrom;
  c.faults_until_s = kFaultsUntil;
  return c;
}

std::string describe(const ChainReport& r) {
  double mean = 0.0, worst = 0.0;
  if (!r.resync_s.empty()) {
    mean =
        std::accumulate(r.resync_s.begin(), r.resync_s.end(), 0.0) / static_cast<double>(r.resync_s.size());
    worst = *std::max_element(r.resync_s.begin(), r.resync_s.end());
  }
  std::uint64_t dropped = 0;
  for (const auto& [link, c] : r.injected) dropped += c.dropped;
  char line[256];
  std::snprintf(line, sizeof(line),
                "%s after %.1f s; %llu dropped; %zu resyncs (mean %.2f s, max %.2f s); %llu of %llu ticks in "
                "the fallback",
                std::string(sim::toString(r.outcome)).c_str(), r.time_s,
                static_cast<unsigned long long>(dropped), r.resync_s.size(), mean, worst,
                static_cast<unsigned long long>(r.fallback_ticks), static_cast<unsigned long long>(r.ticks));
  return line;
}

class FaultedFlight : public ::testing::TestWithParam<std::tuple<const char*, Mode>> {};

TEST_P(FaultedFlight, KeepsFlyingAndIsInSyncOneKeyframePeriodAfterTheFaults) {
  const auto& [link, mode] = GetParam();
  const ChainConfig c = faultedChain(link, mode, 11);
  NodeChain p = NodeChain::create(c).value();
  const double keyframe_period_s = c.mapper.keyframe_every / c.camera_hz;
  bool checked = false;
  while (p.step() == sim::RunOutcome::kInProgress && p.timeS() < 120.0) {
    // The first EDT run at least one keyframe period after the faults stopped.
    if (!checked && p.timeS() >= kFaultsUntil + keyframe_period_s && p.frame() % 2 == 1) {
      checked = true;
      SCOPED_TRACE(std::string(link) + " " + mode.name);
      EXPECT_FALSE(p.edt().needsKeyframe());
      expectMirrorsMapper(p);
      EXPECT_FALSE(p.planner().behind());
      expectPlannerHasTheField(p);
    }
  }
  const ChainReport& r = p.report();
  std::printf("[ flight   ] %-10s %-8s %s\n", link, mode.name, describe(r).c_str());
  RecordProperty("outcome", std::string(sim::toString(r.outcome)));
  RecordProperty("fallback_ticks", static_cast<int>(r.fallback_ticks));
  EXPECT_TRUE(checked) << "the flight ended before the check";
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << describe(r);
  EXPECT_GT(r.injected.at(link).dropped, 0u);
  if (std::string(link) == "map_delta") {
    EXPECT_FALSE(r.resync_s.empty());  // gaps were noticed and ended by keyframes
    for (double s : r.resync_s) EXPECT_LE(s, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Links, FaultedFlight,
                         ::testing::Combine(::testing::ValuesIn(kLinks), ::testing::ValuesIn(kModes)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param)) + "_" + std::get<1>(info.param).name;
                         });

// A planner swap (the supervisor stops one planner process and starts another) while deltas and EDT
// updates are being dropped: the new planner has no field until the EDT sends it a full one, and the
// vehicle reaches the goal.
TEST(FaultedFlight, PlannerSwapUnderFaultsKeepsTheVehicleSafe) {
  ChainConfig c = smallChain(0.03, 2);
  c.planner.planner = "ewok";
  c.faults["map_delta"].drop = 0.3;
  c.faults["edt_update"].drop = 0.3;
  c.faults_from_s = 1.0;
  c.faults_until_s = 10.0;
  NodeChain p = NodeChain::create(c).value();
  while (p.step() == sim::RunOutcome::kInProgress && p.timeS() < 120.0) {
    if (p.frame() == 100) {  // 5 s: swap to the guided planner
      PlannerNodeConfig pc = c.planner;
      pc.planner = "guided";
      PlannerNode next = PlannerNode::create(pc).value();
      ASSERT_TRUE(next.onGoal(p.sim().goal(0)).isOk());
      p.replacePlanner(std::move(next));
    }
  }
  const ChainReport& r = p.report();
  std::printf("[ flight   ] swap       faults   %s\n", describe(r).c_str());
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << describe(r);
  EXPECT_GT(r.full_field_requests, 0u);
  EXPECT_EQ(p.planner().planner().name(), "guided");
  // The new planner started from a full field (asked for on its first tick), then followed patches.
  EXPECT_GT(p.planner().stats().fields - p.planner().stats().patches, 0u);
  EXPECT_GT(p.planner().stats().patches, 0u);
}

// The safe planner's occupancy mirror under lost map deltas (30 % from 2 s to 8 s, the same losses as
// the EDT's): it loses sync on the gaps, brakes meanwhile, resynchronises from the keyframes, and the
// vehicle reaches the goal with the mirror equal to the mapper's grid.
TEST(FaultedFlight, SafePlannerMirrorResynchronisesAfterLostDeltas) {
  ChainConfig c = faultedChain("map_delta", kModes[1], 11);
  c.planner.planner = "safe";
  c.sim.yaw_along_velocity = true;
  NodeChain p = NodeChain::create(c).value();
  const ChainReport& r = p.run();
  const MirrorStats& m = p.planner().occupancy()->stats();
  const Eigen::Vector3d at = p.sim().state().position_m;
  std::printf(
      "[ flight   ] safe       map_delta drop30: %s, ended at (%.1f, %.1f, %.1f), %.1f m from the goal; "
      "mirror: %llu gaps, %llu keyframes, %llu ticks out of sync\n",
      describe(r).c_str(), at.x(), at.y(), at.z(), (p.sim().mission().goal_m - at).norm(),
      static_cast<unsigned long long>(m.gaps), static_cast<unsigned long long>(m.keyframes),
      static_cast<unsigned long long>(p.planner().stats().unsynced_ticks));
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << describe(r);
  EXPECT_GT(m.gaps, 0u);
  EXPECT_GT(m.keyframes, 1u);
  EXPECT_TRUE(p.planner().occupancySynced());
  EXPECT_EQ(stateDifferences(p.planner().occupancy()->grid(), p.mapper().grid()), 0);
}

}  // namespace
}  // namespace scrollgrid::services
