// The services' nodes chained in one process through serialized messages (no transport): sim -> mapper
// -> edt -> planner -> sim, at the pipeline's rates. The EDT's mirror and distances are compared with a
// batch EDT of the mapper's grid, with and without lost deltas.

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "edt/edt_node.h"
#include "mapper/mapper_node.h"
#include "planner/planner_node.h"
#include "scrollgrid/grid/box.h"
#include "sim/sim_node.h"
#include "support/random.h"

namespace scrollgrid::services {
namespace {

// Through the wire format, as a process would receive it.
template <class M>
M wire(const M& m) {
  M out;
  EXPECT_TRUE(out.ParseFromString(m.SerializeAsString()));
  return out;
}

SimNodeConfig smallWorld(double density, std::uint64_t seed) {
  SimNodeConfig c;
  c.forest.side_m = 20.0;
  c.forest.density_per_m2 = density;
  c.forest.seed = seed;
  c.mission.margin_m = 2.0;
  c.mission.min_clearance_m = 1.0;
  c.camera.mode = sim::DisparityMode::kNoisy;
  return c;
}

// Every active cell's state of the mirror equals the mapper's, and the EDT's distances equal a batch EDT
// of the mapper's grid.
void expectMirrorsMapper(const EdtNode& e, const MapperNode& m) {
  const occupancy::OccupancyGrid& a = e.mirror();
  const occupancy::OccupancyGrid& b = m.grid();
  const grid::Geometry& geo = b.geometry();
  for (int l = 0; l < geo.numLevels(); ++l) ASSERT_EQ(a.geometry().offset(l), geo.offset(l)) << l;
  long long differ = 0;
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (geo.isActive(l, v) && a.state(l, v) != b.state(l, v)) ++differ;
    });
  }
  EXPECT_EQ(differ, 0);
  edt::EdtOptions opt;
  opt.incremental = false;
  edt::MultiresEdt batch = edt::MultiresEdt::create(geo.config(), opt).value();
  ASSERT_TRUE(batch.computeBatch(b).isOk());
  double worst = 0.0;
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (geo.isActive(l, v))
        worst = std::max(worst, std::abs(e.edt().distanceM(l, v) - batch.distanceM(l, v)));
    });
  }
  EXPECT_LT(worst, 1e-5);
}

struct Pipeline {
  SimNode sim;
  MapperNode mapper;
  EdtNode edt;
  PlannerNode planner;
};

Pipeline makePipeline(const SimNodeConfig& world, const std::string& planner = "ewok") {
  PlannerNodeConfig pc;
  pc.planner = planner;
  pc.deterministic = true;
  return Pipeline{SimNode::create(world).value(), MapperNode::create({}).value(), EdtNode::create({}).value(),
                  PlannerNode::create(pc).value()};
}

TEST(Pipeline, FliesToTheGoalWithTheEdtAtItsOwnRate) {
  Pipeline p = makePipeline(smallWorld(0.03, 2));
  ASSERT_TRUE(p.planner.onGoal(wire(p.sim.goal(1))).isOk());
  // Camera 20 Hz, EDT 10 Hz (coalescing two deltas), planner 2 Hz.
  sim::RunOutcome outcome = sim::RunOutcome::kInProgress;
  for (int k = 0; outcome == sim::RunOutcome::kInProgress && k < 20 * 120; ++k) {
    outcome = p.sim.advanceTo(k * 0.05);
    ASSERT_TRUE(p.planner.onOdometry(wire(p.sim.odometry())).isOk());
    Result<MapperOutput> out = p.mapper.onDisparity(wire(p.sim.renderDisparity()));
    ASSERT_TRUE(out.isOk()) << out.status().message();
    ASSERT_TRUE(p.edt.onDelta(wire(out.value().delta)).isOk());
    if (out.value().keyframe && p.edt.needsKeyframe())
      ASSERT_TRUE(p.edt.onKeyframe(wire(*out.value().keyframe)).isOk());
    if (k % 2 == 0) {
      if (std::optional<msg::EdtUpdate> u = p.edt.update())
        ASSERT_TRUE(p.planner.onEdtUpdate(wire(*u)).isOk());
    }
    if (k % 10 == 0) {
      std::optional<msg::Trajectory> t = p.planner.tick();
      ASSERT_TRUE(t.has_value());
      ASSERT_TRUE(p.sim.onTrajectory(wire(*t)).isOk());
    }
  }
  EXPECT_EQ(outcome, sim::RunOutcome::kSuccess) << sim::toString(outcome);
  EXPECT_EQ(p.edt.stats().gaps, 0u);
  EXPECT_EQ(p.edt.stats().invalid, 0u);
  EXPECT_EQ(p.mapper.stats().invalid, 0u);
  EXPECT_GT(p.edt.stats().updates, 10u);
  EXPECT_EQ(p.edt.stats().batches, 1u);  // only the first run; the rest incremental
  (void)p.edt.update();
  expectMirrorsMapper(p.edt, p.mapper);
}

TEST(Pipeline, EdtResynchronisesAfterLostDeltas) {
  Pipeline p = makePipeline(smallWorld(0.05, 4));
  ASSERT_TRUE(p.planner.onGoal(wire(p.sim.goal(1))).isOk());
  std::mt19937_64 rng = test::seededRng(5);
  std::bernoulli_distribution drop(0.3);
  int dropped = 0;
  std::uint64_t last_gaps = 0;
  bool compared_after_resync = false;
  for (int k = 0; k < 20 * 12; ++k) {
    p.sim.advanceTo(k * 0.05);
    ASSERT_TRUE(p.planner.onOdometry(wire(p.sim.odometry())).isOk());
    Result<MapperOutput> out = p.mapper.onDisparity(wire(p.sim.renderDisparity()));
    ASSERT_TRUE(out.isOk());
    const bool lose = k > 20 && k < 140 && drop(rng);  // 30 % of deltas lost for 6 s
    if (lose) {
      ++dropped;
    } else {
      ASSERT_TRUE(p.edt.onDelta(wire(out.value().delta)).isOk());
    }
    if (p.edt.needsKeyframe()) p.mapper.requestKeyframe();  // the service sends a KeyframeRequest
    if (out.value().keyframe) ASSERT_TRUE(p.edt.onKeyframe(wire(*out.value().keyframe)).isOk());
    if (k % 2 == 0) {
      if (std::optional<msg::EdtUpdate> u = p.edt.update())
        ASSERT_TRUE(p.planner.onEdtUpdate(wire(*u)).isOk());
    }
    if (k % 10 == 0) {
      if (std::optional<msg::Trajectory> t = p.planner.tick())
        ASSERT_TRUE(p.sim.onTrajectory(wire(*t)).isOk());
    }
    // In sync again after gaps: the mirror and the distances equal the mapper's.
    if (k >= 140 && !p.edt.needsKeyframe() && p.edt.stats().gaps > last_gaps) {
      (void)p.edt.update();
      expectMirrorsMapper(p.edt, p.mapper);
      compared_after_resync = true;
      last_gaps = p.edt.stats().gaps;
    }
  }
  EXPECT_GT(dropped, 10);
  EXPECT_GT(p.edt.stats().gaps, 0u);
  EXPECT_GT(p.edt.stats().keyframes, 1u);
  EXPECT_TRUE(compared_after_resync);
  ASSERT_FALSE(p.edt.needsKeyframe());
  (void)p.edt.update();
  expectMirrorsMapper(p.edt, p.mapper);
}

TEST(Pipeline, EdtFollowsARestartedMapper) {
  Pipeline p = makePipeline(smallWorld(0.05, 6));
  ASSERT_TRUE(p.planner.onGoal(wire(p.sim.goal(1))).isOk());
  for (int k = 0; k < 20 * 8; ++k) {
    if (k == 80) {  // the mapper process dies and a new one starts with an empty grid and a new epoch
      MapperConfig c;
      c.epoch = 2;
      p.mapper = MapperNode::create(c).value();
    }
    p.sim.advanceTo(k * 0.05);
    ASSERT_TRUE(p.planner.onOdometry(wire(p.sim.odometry())).isOk());
    Result<MapperOutput> out = p.mapper.onDisparity(wire(p.sim.renderDisparity()));
    ASSERT_TRUE(out.isOk());
    ASSERT_TRUE(p.edt.onDelta(wire(out.value().delta)).isOk());
    if (out.value().keyframe) ASSERT_TRUE(p.edt.onKeyframe(wire(*out.value().keyframe)).isOk());
    if (k % 2 == 0) {
      if (std::optional<msg::EdtUpdate> u = p.edt.update())
        ASSERT_TRUE(p.planner.onEdtUpdate(wire(*u)).isOk());
    }
    if (k % 10 == 0) {
      if (std::optional<msg::Trajectory> t = p.planner.tick())
        ASSERT_TRUE(p.sim.onTrajectory(wire(*t)).isOk());
    }
  }
  EXPECT_EQ(p.edt.stats().restarts, 1u);
  ASSERT_FALSE(p.edt.needsKeyframe());
  (void)p.edt.update();
  expectMirrorsMapper(p.edt, p.mapper);
}

TEST(Pipeline, NodesRejectBadMessagesAndKeepRunning) {
  Pipeline p = makePipeline(smallWorld(0.0, 1));
  p.sim.advanceTo(0.0);
  msg::Disparity d = p.sim.renderDisparity();
  ASSERT_TRUE(p.mapper.onDisparity(d).isOk());
  msg::Disparity dup = d;  // the same sequence number again
  EXPECT_FALSE(p.mapper.onDisparity(dup).isOk());
  msg::Disparity bad = p.sim.renderDisparity();
  bad.mutable_disparity_px()->RemoveLast();
  EXPECT_FALSE(p.mapper.onDisparity(bad).isOk());
  EXPECT_EQ(p.mapper.stats().invalid, 2u);
  EXPECT_TRUE(p.mapper.onDisparity(p.sim.renderDisparity()).isOk());  // still running
  EXPECT_EQ(p.mapper.stats().dropped, 1u);                            // the bad one's number was skipped

  msg::MapDelta wrong;
  EXPECT_FALSE(p.edt.onDelta(wrong).isOk());
  EXPECT_EQ(p.edt.stats().invalid, 1u);
  msg::Trajectory t;
  EXPECT_FALSE(p.sim.onTrajectory(t).isOk());
  msg::EdtUpdate u;
  EXPECT_FALSE(p.planner.onEdtUpdate(u).isOk());
  EXPECT_FALSE(p.planner.tick().has_value());  // no odometry or goal yet
}

}  // namespace
}  // namespace scrollgrid::services
