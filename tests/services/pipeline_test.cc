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
#include "support/edt_reference.h"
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

  // Camera frame k (20 Hz): the simulator and the mapper, then the EDT every second frame (10 Hz,
  // coalescing two deltas) and the planner every tenth (2 Hz). lose_delta: the frame's map delta is lost
  // on its way to the EDT, which then asks for a keyframe (the service's KeyframeRequest).
  sim::RunOutcome step(int k, bool lose_delta = false, bool lose_field = false) {
    const sim::RunOutcome outcome = sim.advanceTo(k * 0.05);
    EXPECT_TRUE(planner.onOdometry(wire(sim.odometry())).isOk());
    const msg::Disparity image = wire(sim.renderDisparity());
    Result<MapperOutput> out = mapper.onDisparity(image);
    EXPECT_TRUE(out.isOk()) << out.status().message();
    if (!out) return outcome;
    if (!lose_delta) {
      EXPECT_TRUE(edt.onDelta(wire(out.value().delta)).isOk());
    }
    if (edt.needsKeyframe()) mapper.requestKeyframe();
    if (out.value().keyframe_due) {
      EXPECT_TRUE(edt.onKeyframe(wire(mapper.keyframe(image.header().stamp_ns()))).isOk());
    }
    if (k % 2 == 0) {
      if (planner.needsFullField()) edt.requestFullField();  // the field_request topic
      std::optional<msg::EdtUpdate> u = edt.update();
      if (u && !lose_field) {
        EXPECT_TRUE(planner.onEdtUpdate(wire(*u)).isOk());
      }
    }
    if (k % 10 == 0) {
      std::optional<msg::Trajectory> t = planner.tick();
      EXPECT_TRUE(t.has_value());
      if (t) {
        EXPECT_TRUE(sim.onTrajectory(wire(*t)).isOk());
      }
    }
    return outcome;
  }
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
  for (int k = 0; outcome == sim::RunOutcome::kInProgress && k < 20 * 120; ++k) outcome = p.step(k);
  EXPECT_EQ(outcome, sim::RunOutcome::kSuccess) << sim::toString(outcome);
  EXPECT_EQ(p.edt.stats().gaps, 0u);
  EXPECT_EQ(p.edt.stats().invalid, 0u);
  EXPECT_EQ(p.mapper.stats().invalid, 0u);
  EXPECT_GT(p.edt.stats().updates, 10u);
  EXPECT_EQ(p.edt.stats().batches, 1u);  // only the first run; the rest incremental
  (void)p.edt.update();
  expectMirrorsMapper(p.edt, p.mapper);
}

// The planner's copy of the field equals the EDT's on every active cell.
void expectPlannerHasTheField(const PlannerNode& planner, const EdtNode& edt) {
  int differences = 0;
  test::forEachActiveCell(edt.edt().geometry(), [&](int l, const grid::Index3& v) {
    if (std::abs(planner.field().distanceM(l, v) - edt.edt().distanceM(l, v)) > 1e-6) ++differences;
  });
  EXPECT_EQ(differences, 0);
}

TEST(Pipeline, PlannerFollowsPatchesAndCatchesUpAfterALostUpdate) {
  Pipeline p = makePipeline(smallWorld(0.05, 3));
  ASSERT_TRUE(p.planner.onGoal(wire(p.sim.goal(1))).isOk());
  bool caught_up = false;
  for (int k = 0; k < 20 * 6; ++k) {
    const bool lose = k == 40;  // one EDT update lost: the patches after it have no base
    p.step(k, false, lose);
    if (k % 2 != 0) continue;
    if (k > 40 && p.planner.behind()) {
      EXPECT_GT(p.planner.stats().skipped_patches, 0u);
    }
    if (!lose && !p.planner.behind() && k % 10 == 0) {
      SCOPED_TRACE("step " + std::to_string(k));
      expectPlannerHasTheField(p.planner, p.edt);
    }
    if (k > 40 && !p.planner.behind()) caught_up = true;
  }
  EXPECT_GT(p.planner.stats().patches, 20u);  // most updates travel as patches
  EXPECT_GT(p.planner.stats().skipped_patches, 0u);
  EXPECT_TRUE(caught_up);
  EXPECT_LT(p.edt.stats().patch_cells / std::max<std::uint64_t>(p.edt.stats().patches, 1),
            p.edt.edt().geometry().totalCells() / 4);
  EXPECT_FALSE(p.planner.behind());
  expectPlannerHasTheField(p.planner, p.edt);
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
    const bool lose = k > 20 && k < 140 && drop(rng);  // 30 % of deltas lost for 6 s
    dropped += lose ? 1 : 0;
    p.step(k, lose);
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
    p.step(k);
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
