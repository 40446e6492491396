// The services' nodes chained in one process through serialized messages (services/chain): sim ->
// mapper -> edt -> planner -> sim at the pipeline's rates (camera 20 Hz, EDT 10 Hz coalescing two
// deltas, planner 2 Hz). The EDT's mirror and distances are compared with a batch EDT of the mapper's
// grid, with and without lost messages.

#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "chain_checks.h"

namespace scrollgrid::services {
namespace {

transport::FaultSpec dropAll() {
  transport::FaultSpec s;
  s.drop = 1.0;
  return s;
}

TEST(Pipeline, FliesToTheGoalWithTheEdtAtItsOwnRate) {
  NodeChain p = NodeChain::create(smallChain(0.03, 2)).value();
  const ChainReport& r = p.run();
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << sim::toString(r.outcome);
  EXPECT_EQ(p.edt().mirrorStats().gaps, 0u);
  EXPECT_EQ(p.edt().stats().invalid, 0u);
  EXPECT_EQ(p.mapper().stats().invalid, 0u);
  EXPECT_EQ(r.rejected, 0u);
  EXPECT_GT(p.edt().stats().updates, 10u);
  EXPECT_EQ(p.edt().stats().batches, 1u);  // only the first run; the rest incremental
  EXPECT_TRUE(r.resync_s.empty());
  (void)p.edt().update();
  expectMirrorsMapper(p);
}

// The safe planner as the pipeline's planner: its occupancy mirror kept from the map deltas and
// keyframes, the camera turned along the flight (sim yaw_along_velocity), in the chain's default forest.
// It reaches the goal, its mirror in sync and equal to the mapper's grid.
TEST(Pipeline, SafePlannerFliesToTheGoalOnItsOccupancyMirror) {
  ChainConfig c = smallChain(0.03, 2);
  c.planner.planner = "safe";
  c.sim.yaw_along_velocity = true;
  NodeChain p = NodeChain::create(c).value();
  const ChainReport& r = p.run();
  const Eigen::Vector3d at = p.sim().state().position_m;
  std::printf(
      "[ flight   ] safe: %s after %.1f s at (%.1f, %.1f, %.1f), %.1f m from the goal, %llu of %llu ticks "
      "braking, %llu out of sync, clearance %.2f m\n",
      std::string(sim::toString(r.outcome)).c_str(), r.time_s, at.x(), at.y(), at.z(),
      (p.sim().mission().goal_m - at).norm(), static_cast<unsigned long long>(r.fallback_ticks),
      static_cast<unsigned long long>(r.ticks),
      static_cast<unsigned long long>(p.planner().stats().unsynced_ticks),
      p.sim().metrics().min_tree_clearance_m);
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << sim::toString(r.outcome);
  EXPECT_EQ(r.rejected, 0u);
  ASSERT_TRUE(p.planner().needsOccupancy());
  EXPECT_TRUE(p.planner().occupancySynced());
  EXPECT_EQ(p.planner().occupancy()->stats().gaps, 0u);
  EXPECT_EQ(p.planner().occupancy()->stats().keyframes, 1u);
  EXPECT_EQ(stateDifferences(p.planner().occupancy()->grid(), p.mapper().grid()), 0);
}

// Successive forests in one clock (the soak's world): each starts where the vehicle ended the last one,
// the planner gets each new goal, and the mapper, EDT and planner carry on without a resync. With the
// guided planner, as the soak: ewok hovers in a local minimum in front of a tree of the third forest.
TEST(Pipeline, SuccessiveForestsAreFlownInOneClock) {
  ChainConfig c = smallChain(0.03, 2);
  c.planner.planner = "guided";
  c.sim.forests = 3;
  c.timeout_s = 300.0;
  NodeChain p = NodeChain::create(c).value();
  const ChainReport& r = p.run();
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << sim::toString(r.outcome);
  const std::vector<ForestRun>& runs = p.sim().forestRuns();
  ASSERT_EQ(runs.size(), 3u);
  for (std::size_t k = 0; k < runs.size(); ++k) {
    SCOPED_TRACE(k);
    EXPECT_EQ(runs[k].seed, 2 + k);
    EXPECT_EQ(runs[k].metrics.outcome, sim::RunOutcome::kSuccess);
    if (k == 0) continue;
    // The next forest starts where the last one was decided: within the goal tolerance of its goal.
    EXPECT_NEAR(runs[k].start_s, runs[k - 1].start_s + runs[k - 1].metrics.outcome_time_s, 0.1);
    EXPECT_LT((runs[k].mission.start_m - runs[k - 1].mission.goal_m).head<2>().norm(), 0.5);
    EXPECT_GT(runs[k].mission.goal_m.x(), runs[k - 1].mission.goal_m.x() + 10.0);
  }
  EXPECT_EQ(p.sim().goalSeq(), 4u);
  EXPECT_EQ(p.edt().mirrorStats().gaps, 0u);
  EXPECT_EQ(p.edt().stats().batches, 1u);
  EXPECT_EQ(r.rejected, 0u);
  (void)p.edt().update();
  expectMirrorsMapper(p);
}

// flight_time_s ends the run in the middle of a forest: decided forests count, the cut one is recorded.
TEST(Pipeline, FlightTimeEndsARunOfSuccessiveForests) {
  ChainConfig c = smallChain(0.03, 2);
  c.sim.forests = 100;
  c.sim.flight_time_s = 30.0;
  c.timeout_s = 300.0;
  NodeChain p = NodeChain::create(c).value();
  const ChainReport& r = p.run();
  EXPECT_NEAR(r.time_s, 30.0, 0.1);
  const std::vector<ForestRun>& runs = p.sim().forestRuns();
  ASSERT_GE(runs.size(), 2u);
  EXPECT_EQ(runs.back().metrics.outcome, sim::RunOutcome::kInProgress);
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess);
}

TEST(Pipeline, PlannerFollowsPatchesAndCatchesUpAfterALostUpdate) {
  ChainConfig c = smallChain(0.05, 3);
  c.faults["edt_update"] = dropAll();  // the update of frame 40 is lost: the patches after it have no base
  c.faults_from_s = 2.0;
  c.faults_until_s = 2.01;
  NodeChain p = NodeChain::create(c).value();
  bool caught_up = false;
  while (p.frame() < 20 * 6) {
    const int k = p.frame();
    p.step();
    if (k % 2 != 0) continue;
    if (k > 40 && p.planner().behind()) {
      EXPECT_GT(p.planner().stats().skipped_patches, 0u);
    }
    if (k != 40 && !p.planner().behind() && k % 10 == 0) {
      SCOPED_TRACE("step " + std::to_string(k));
      expectPlannerHasTheField(p);
    }
    if (k > 40 && !p.planner().behind()) caught_up = true;
  }
  EXPECT_EQ(p.report().injected.at("edt_update").dropped, 1u);
  EXPECT_GT(p.planner().stats().patches, 20u);  // most updates travel as patches
  EXPECT_GT(p.planner().stats().skipped_patches, 0u);
  EXPECT_TRUE(caught_up);
  EXPECT_LT(p.edt().stats().patch_cells / std::max<std::uint64_t>(p.edt().stats().patches, 1),
            p.edt().edt().geometry().totalCells() / 4);
  EXPECT_FALSE(p.planner().behind());
  expectPlannerHasTheField(p);
}

// A scroll sent ahead of its image's observations (mapper.scroll_ahead): the EDT runs it at once but
// publishes nothing until the observations are in; then one update, stamped with the image, carries
// both runs' changes under the next edt_seq, and the planner's copy stays equal to the field.
TEST(Pipeline, EdtHoldsARunOnAScrollSentAheadUntilItsImageIsIn) {
  NodeChain p = NodeChain::create(smallChain(0.05, 3)).value();
  while (p.frame() < 40) p.step();  // flying: the grid scrolls every few frames
  double t = p.timeS();
  const std::uint64_t held_before = p.edt().stats().held;
  int holds = 0;
  for (int frame = 0; frame < 60 && holds < 5; ++frame) {
    t += 0.05;
    p.sim().advanceTo(t);
    const msg::Disparity d = p.sim().renderDisparity();
    std::optional<msg::MapDelta> ahead;
    Result<MapperOutput> out = p.mapper().onDisparity(d, nullptr, [&](const msg::MapDelta& m) { ahead = m; });
    ASSERT_TRUE(out.isOk()) << out.status().message();
    EXPECT_FALSE(out.value().delta.scroll_ahead());
    EXPECT_EQ(out.value().delta.scrolls_size(), 0);
    const std::uint64_t published = p.edt().stats().published;
    if (ahead) {
      ++holds;
      EXPECT_TRUE(ahead->scroll_ahead());
      EXPECT_GT(ahead->scrolls_size(), 0);
      EXPECT_EQ(ahead->delta_seq() + 1, out.value().delta.delta_seq());
      ASSERT_TRUE(p.edt().onDelta(*ahead).isOk());
      EXPECT_TRUE(p.edt().awaitingObservations());
      EXPECT_FALSE(p.edt().update().has_value());
      EXPECT_EQ(p.edt().stats().published, published);
    }
    ASSERT_TRUE(p.edt().onDelta(out.value().delta).isOk());
    EXPECT_FALSE(p.edt().awaitingObservations());
    std::optional<msg::EdtUpdate> u = p.edt().update();
    if (ahead) {
      ASSERT_TRUE(u.has_value());  // a held run always goes out with its image
    }
    if (!u) continue;  // nothing changed in this image
    EXPECT_EQ(u->header().stamp_ns(), d.header().stamp_ns());
    EXPECT_EQ(u->edt_seq(), published + 1);
    ASSERT_TRUE(p.planner().onEdtUpdate(*u).isOk());
    expectPlannerHasTheField(p);
  }
  EXPECT_EQ(holds, 5);
  EXPECT_EQ(p.edt().stats().held, held_before + holds);
  // An image whose observations change nothing (no valid pixel) after a scroll: the held run goes out.
  bool blank_held = false;
  for (int frame = 0; frame < 60 && !blank_held; ++frame) {
    t += 0.05;
    p.sim().advanceTo(t);
    msg::Disparity d = p.sim().renderDisparity();
    ASSERT_GT(d.disparity_px_size(), 0);
    for (float& x : *d.mutable_disparity_px()) x = 0.0f;  // invalid: no ray
    std::optional<msg::MapDelta> ahead;
    Result<MapperOutput> out = p.mapper().onDisparity(d, nullptr, [&](const msg::MapDelta& m) { ahead = m; });
    ASSERT_TRUE(out.isOk()) << out.status().message();
    EXPECT_EQ(out.value().delta.change_level_size(), 0);
    if (!ahead) {  // no scroll: nothing changed at all
      ASSERT_TRUE(p.edt().onDelta(out.value().delta).isOk());
      EXPECT_FALSE(p.edt().update().has_value());
      continue;
    }
    ASSERT_TRUE(p.edt().onDelta(*ahead).isOk());
    EXPECT_FALSE(p.edt().update().has_value());
    ASSERT_TRUE(p.edt().onDelta(out.value().delta).isOk());
    std::optional<msg::EdtUpdate> u = p.edt().update();
    ASSERT_TRUE(u.has_value());
    EXPECT_EQ(u->header().stamp_ns(), d.header().stamp_ns());
    ASSERT_TRUE(p.planner().onEdtUpdate(*u).isOk());
    expectPlannerHasTheField(p);
    blank_held = true;
  }
  EXPECT_TRUE(blank_held);
  EXPECT_EQ(p.planner().stats().skipped_patches, 0u);
  expectMirrorsMapper(p);
}

// With the EDT and the planner on every frame (as deploy/config/latency.yaml), scrolls sent ahead change
// when the EDT works, not what the planner gets: the deterministic chain flies the same with and without.
TEST(Pipeline, ScrollsSentAheadDoNotChangeTheFlight) {
  ChainReport reports[2];
  for (bool ahead : {true, false}) {
    ChainConfig c = smallChain(0.05, 3);
    c.mapper.scroll_ahead = ahead;
    c.edt_every = 1;
    c.planner_every = 1;
    c.timeout_s = 25.0;
    NodeChain p = NodeChain::create(c).value();
    reports[ahead] = p.run();
    EXPECT_EQ(p.edt().stats().held > 0, ahead);
    EXPECT_TRUE(p.checkSync().ok());
  }
  EXPECT_EQ(reports[0].outcome, reports[1].outcome);
  EXPECT_EQ(reports[0].time_s, reports[1].time_s);
  EXPECT_EQ(reports[0].ticks, reports[1].ticks);
  EXPECT_EQ(reports[0].fallback_ticks, reports[1].fallback_ticks);
}

// The chain with and without scrolls sent ahead: the same checks hold, held runs only with them.
TEST(Pipeline, PlannerKeepsTheFieldWithAndWithoutScrollsSentAhead) {
  for (bool ahead : {true, false}) {
    SCOPED_TRACE(ahead);
    ChainConfig c = smallChain(0.05, 3);
    c.mapper.scroll_ahead = ahead;
    NodeChain p = NodeChain::create(c).value();
    while (p.frame() < 20 * 5) {
      p.step();
      if (p.frame() % 20 == 1) expectPlannerHasTheField(p);
    }
    EXPECT_EQ(p.edt().stats().held > 0, ahead);
    EXPECT_EQ(p.planner().stats().skipped_patches, 0u);
    EXPECT_EQ(p.edt().mirrorStats().gaps, 0u);
    (void)p.edt().update();
    expectMirrorsMapper(p);
  }
}

// A vertical deadband (mapper.vertical_deadband_m, as deploy/config/*.yaml) scrolls the grid along z
// less often; the EDT's mirror and the planner's field still follow the mapper's grid exactly.
// deploy/config/latency.yaml's flight in the deterministic chain (forest seed 1, guided planner on every
// field). The guided planner used to take the cheapest clear candidate even when it broke the dynamic
// limits while another clear one kept them; such a swerve at 2.4 m/s (v_max 1.5) became the path that
// braking then followed into a tree at 35.3 s. It now prefers a candidate within the limits.
TEST(Pipeline, GuidedPlannerFliesTheLatencyForestToTheGoal) {
  ChainConfig c;
  c.sim.forest.seed = 1;
  c.sim.forest.density_per_m2 = 0.05;
  c.sim.forest.side_m = 30.0;
  c.sim.max_velocity_m_s = 1.5;
  c.sim.camera.mode = sim::DisparityMode::kNoisy;
  c.planner.planner = "guided";
  c.planner.max_velocity_m_s = 1.5;
  c.planner.deterministic = true;
  c.mapper.vertical_deadband_m = 0.45;
  c.edt_every = 1;
  c.planner_every = 1;
  c.timeout_s = 80.0;
  NodeChain p = NodeChain::create(c).value();
  const ChainReport& r = p.run();
  EXPECT_EQ(r.outcome, sim::RunOutcome::kSuccess) << "after " << r.time_s << " s";
}

TEST(Pipeline, VerticalDeadbandScrollsLessAlongZAndTheFieldFollows) {
  std::uint64_t vertical[2] = {0, 0};
  for (int with : {0, 1}) {
    SCOPED_TRACE(with);
    ChainConfig c = smallChain(0.05, 3);
    c.mapper.vertical_deadband_m = with ? 0.45 : 0.0;
    NodeChain p = NodeChain::create(c).value();
    while (p.frame() < 20 * 8) {
      p.step();
      if (p.frame() % 20 == 1) expectPlannerHasTheField(p);
    }
    vertical[with] = p.mapper().stats().vertical_scrolls;
    EXPECT_GT(p.mapper().stats().scrolls, 20u);
    EXPECT_EQ(p.planner().stats().skipped_patches, 0u);
    (void)p.edt().update();
    expectMirrorsMapper(p);
  }
  EXPECT_LT(vertical[1], vertical[0]) << vertical[1] << " against " << vertical[0];
}

TEST(Pipeline, MapperRejectsAVerticalDeadbandBeyondAQuarterOfTheHeight) {
  MapperConfig c;
  c.vertical_deadband_m = 1.3;  // multires64x32L3@0.15: 32 x 0.15 m / 4 = 1.2 m
  EXPECT_FALSE(MapperNode::create(c).isOk());
  c.vertical_deadband_m = -0.1;
  EXPECT_FALSE(MapperNode::create(c).isOk());
  c.vertical_deadband_m = 1.2;
  EXPECT_TRUE(MapperNode::create(c).isOk());
}

TEST(Pipeline, MapperTakesTheDepthFilterAndRejectsBadValues) {
  MapperConfig c;
  c.max_hit_range_m = 8.0;
  c.disparity_min_support = 2;
  c.hit_guard = true;
  Result<MapperNode> node = MapperNode::create(c);
  ASSERT_TRUE(node.isOk()) << node.status().message();
  EXPECT_EQ(node.value().grid().options().max_hit_range_m, 8.0);
  EXPECT_EQ(node.value().grid().options().disparity_min_support, 2);
  EXPECT_TRUE(node.value().grid().options().hit_guard);
  c.max_hit_range_m = -1.0;
  EXPECT_FALSE(MapperNode::create(c).isOk());
  c.max_hit_range_m = 8.0;
  c.disparity_min_support = 9;
  EXPECT_FALSE(MapperNode::create(c).isOk());
}

TEST(Pipeline, EdtResynchronisesAfterLostDeltas) {
  ChainConfig c = smallChain(0.05, 4);
  c.faults["map_delta"].drop = 0.3;  // 30 % of deltas lost for 6 s
  c.faults["map_delta"].seed = 5;
  c.faults_from_s = 1.0;
  c.faults_until_s = 7.0;
  NodeChain p = NodeChain::create(c).value();
  std::uint64_t last_gaps = 0;
  bool compared_after_resync = false;
  while (p.frame() < 20 * 12) {
    p.step();
    // In sync again after gaps: the mirror and the distances equal the mapper's.
    if (p.timeS() >= 7.0 && !p.edt().needsKeyframe() && p.edt().mirrorStats().gaps > last_gaps) {
      (void)p.edt().update();
      expectMirrorsMapper(p);
      compared_after_resync = true;
      last_gaps = p.edt().mirrorStats().gaps;
    }
  }
  EXPECT_GT(p.report().injected.at("map_delta").dropped, 10u);
  EXPECT_GT(p.edt().mirrorStats().gaps, 0u);
  EXPECT_GT(p.edt().mirrorStats().keyframes, 1u);
  EXPECT_FALSE(p.report().resync_s.empty());
  EXPECT_TRUE(compared_after_resync);
  ASSERT_FALSE(p.edt().needsKeyframe());
  (void)p.edt().update();
  expectMirrorsMapper(p);
}

TEST(Pipeline, EdtFollowsARestartedMapper) {
  NodeChain p = NodeChain::create(smallChain(0.05, 6)).value();
  while (p.frame() < 20 * 8) {
    if (p.frame() == 80) {  // the mapper process dies and a new one starts with an empty grid and a new epoch
      MapperConfig c;
      c.epoch = 2;
      p.replaceMapper(MapperNode::create(c).value());
    }
    p.step();
  }
  EXPECT_EQ(p.edt().mirrorStats().restarts, 1u);
  ASSERT_FALSE(p.edt().needsKeyframe());
  (void)p.edt().update();
  expectMirrorsMapper(p);
}

TEST(Pipeline, NodesRejectBadMessagesAndKeepRunning) {
  NodeChain p = NodeChain::create(smallChain(0.0, 1)).value();
  p.sim().advanceTo(0.0);
  msg::Disparity d = p.sim().renderDisparity();
  ASSERT_TRUE(p.mapper().onDisparity(d).isOk());
  msg::Disparity dup = d;  // the same sequence number again
  EXPECT_FALSE(p.mapper().onDisparity(dup).isOk());
  msg::Disparity bad = p.sim().renderDisparity();
  bad.mutable_disparity_px()->RemoveLast();
  EXPECT_FALSE(p.mapper().onDisparity(bad).isOk());
  EXPECT_EQ(p.mapper().stats().invalid, 2u);
  EXPECT_TRUE(p.mapper().onDisparity(p.sim().renderDisparity()).isOk());  // still running
  EXPECT_EQ(p.mapper().stats().dropped, 1u);                              // the bad one's number was skipped

  msg::MapDelta wrong;
  EXPECT_FALSE(p.edt().onDelta(wrong).isOk());
  EXPECT_EQ(p.edt().stats().invalid, 1u);
  msg::Trajectory t;
  EXPECT_FALSE(p.sim().onTrajectory(t).isOk());
  msg::EdtUpdate u;
  EXPECT_FALSE(p.planner().onEdtUpdate(u).isOk());
  PlannerNodeConfig pc;
  PlannerNode fresh = PlannerNode::create(pc).value();
  EXPECT_FALSE(fresh.tick().has_value());  // no odometry or goal yet
}

}  // namespace
}  // namespace scrollgrid::services
