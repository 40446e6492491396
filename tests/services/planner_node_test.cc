// The planner service's node (services/planner/planner_node.h): the velocity limit of the goal and the
// configuration, the EDT's epoch, which keeps a restarted EDT's patches off the previous one's field, and
// the safe planner's occupancy mirror, which it uses only while in sync with the mapper.

#include "planner/planner_node.h"

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "chain_checks.h"
#include "edt/edt_node.h"
#include "mapper/mapper_node.h"
#include "scrollgrid/grid/box.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/planning/planner.h"
#include "sim/sim_node.h"

namespace scrollgrid::services {
namespace {

double plannerLimit(const PlannerNode& node) {
  return dynamic_cast<const planning::RecedingHorizonPlanner&>(node.planner())
      .options()
      .cost.max_velocity_m_s;
}

msg::Goal goalAt(double max_velocity_m_s, std::uint64_t seq) {
  msg::Goal g;
  messages::fillHeader(g.mutable_header(), 1000, seq, "world", "test");
  messages::toProto(messages::GoalData{{0.0, 0.0, 1.0}, {20.0, 0.0, 1.0}, 0.75, max_velocity_m_s, 0.0}, &g);
  return g;
}

TEST(PlannerNode, TheGoalsVelocityLimitReachesThePlannerUpToTheConfiguredOne) {
  for (const char* planner : {"ewok", "guided"}) {
    SCOPED_TRACE(planner);
    PlannerNodeConfig c;
    c.planner = planner;
    c.max_velocity_m_s = 2.5;
    c.deterministic = true;
    PlannerNode sut = PlannerNode::create(c).value();
    EXPECT_EQ(plannerLimit(sut), 2.5);
    ASSERT_TRUE(sut.onGoal(goalAt(1.0, 1)).isOk());
    EXPECT_EQ(plannerLimit(sut), 1.0);  // the operator asked for 1 m/s
    ASSERT_TRUE(sut.onGoal(goalAt(4.0, 2)).isOk());
    EXPECT_EQ(plannerLimit(sut), 2.5);  // never above the vehicle's limit
    ASSERT_TRUE(sut.onGoal(goalAt(1.5, 3)).isOk());
    // Invalid limits are rejected, counted, and the last limit stays.
    const std::uint64_t invalid = sut.stats().invalid;
    for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(), 25.0}) {
      EXPECT_FALSE(sut.onGoal(goalAt(bad, 4)).isOk()) << bad;
      EXPECT_EQ(plannerLimit(sut), 1.5) << bad;
    }
    EXPECT_EQ(sut.stats().invalid, invalid + 4);
  }
}

// The configured limit is the planner's before any goal, and a bad one is refused at creation.
TEST(PlannerNode, RefusesAnInvalidConfiguredVelocityLimit) {
  PlannerNodeConfig c;
  for (double bad : {0.0, -2.0, 21.0, std::numeric_limits<double>::quiet_NaN()}) {
    c.max_velocity_m_s = bad;
    EXPECT_FALSE(PlannerNode::create(c).isOk()) << bad;
  }
}

// The sim, the mapper and EDTs run by hand, so that the EDT can be restarted between two updates.
class EdtRestart {
 public:
  EdtRestart() : sim_(SimNode::create(smallWorld(0.05, 3)).value()), mapper_(MapperNode::create({}).value()) {
    PlannerNodeConfig pc;
    pc.deterministic = true;
    sut_.emplace(PlannerNode::create(pc).value());
    EXPECT_TRUE(sut_->onGoal(sim_.goal(0)).isOk());
  }
  PlannerNode& sut() { return *sut_; }

  // One camera frame for the given EDTs (their updates every second frame, returned), with the planner
  // ticking every tenth so that the vehicle flies and the map changes.
  std::vector<msg::EdtUpdate> frame(const std::vector<EdtNode*>& edts) {
    const double t = frame_ / 20.0;
    sim_.advanceTo(t);
    EXPECT_TRUE(sut_->onOdometry(sim_.odometry()).isOk());
    Result<MapperOutput> out = mapper_.onDisparity(sim_.renderDisparity());
    EXPECT_TRUE(out.isOk()) << out.status().message();
    bool keyframe = out.value().keyframe_due;
    for (EdtNode* e : edts) {
      EXPECT_TRUE(e->onDelta(out.value().delta).isOk());
      keyframe = keyframe || e->needsKeyframe();
    }
    if (keyframe) {
      const msg::MapKeyframe k = mapper_.keyframe(out.value().delta.header().stamp_ns());
      for (EdtNode* e : edts) EXPECT_TRUE(e->onKeyframe(k).isOk());
    }
    std::vector<msg::EdtUpdate> updates;
    if (frame_ % 2 == 0) {
      for (EdtNode* e : edts) {
        if (std::optional<msg::EdtUpdate> u = e->update()) updates.push_back(*u);
      }
    }
    if (frame_ % 10 == 0) {
      if (std::optional<msg::Trajectory> tr = sut_->tick()) {
        EXPECT_TRUE(sim_.onTrajectory(*tr).isOk());
      }
    }
    ++frame_;
    return updates;
  }

 private:
  SimNode sim_;
  MapperNode mapper_;
  std::optional<PlannerNode> sut_;
  int frame_ = 0;
};

// Cells of the planner's copy that differ from an EDT's distances.
long long differences(const PlannerNode& planner, const EdtNode& edt) {
  const grid::Geometry& geo = edt.edt().geometry();
  long long n = 0;
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (geo.isActive(l, v) && std::abs(planner.field().distanceM(l, v) - edt.edt().distanceM(l, v)) > 1e-6)
        ++n;
    });
  }
  return n;
}

// The first EDT's full field and a patch reach the planner; then it dies, and the restarted one's full
// field and first patch are lost. Its next patch has the sequence number the planner expects, but it was
// made on the new EDT's field: it is skipped, and the planner asks for a full field, which it then takes.
TEST(PlannerNode, APatchOfARestartedEdtIsNotAppliedToThePreviousOnesField) {
  EdtRestart chain;
  PlannerNode& sut = chain.sut();
  EdtNodeConfig ec;
  ec.epoch = 100;
  EdtNode first = EdtNode::create(ec).value();
  for (int k = 0; k < 200 && sut.stats().patches == 0; ++k) {
    for (const msg::EdtUpdate& u : chain.frame({&first})) ASSERT_TRUE(sut.onEdtUpdate(u).isOk());
  }
  ASSERT_EQ(sut.stats().patches, 1u);
  ASSERT_EQ(sut.edtEpoch(), 100u);
  ASSERT_FALSE(sut.needsFullField());
  const std::uint64_t seq = sut.edtSeq();

  ec.epoch = 200;
  EdtNode second = EdtNode::create(ec).value();
  std::optional<msg::EdtUpdate> next;
  for (int k = 0; k < 200 && !next; ++k) {
    for (const msg::EdtUpdate& u : chain.frame({&second})) {
      if (u.edt_seq() == seq + 1) next = u;  // those before are lost
    }
  }
  ASSERT_TRUE(next.has_value());
  ASSERT_TRUE(next->patch());
  ASSERT_EQ(next->edt_epoch(), 200u);
  ASSERT_TRUE(sut.onEdtUpdate(*next).isOk());
  EXPECT_EQ(sut.stats().patches, 1u);
  EXPECT_EQ(sut.stats().skipped_patches, 1u);
  EXPECT_TRUE(sut.behind());
  EXPECT_TRUE(sut.needsFullField());
  EXPECT_EQ(sut.edtSeq(), seq);
  EXPECT_EQ(sut.edtEpoch(), 100u);

  // The planner's request makes the new EDT send all distances: up to date again, on the new epoch.
  second.requestFullField();
  bool applied = false;
  for (int k = 0; k < 200 && !applied; ++k) {
    for (const msg::EdtUpdate& u : chain.frame({&second})) {
      ASSERT_TRUE(sut.onEdtUpdate(u).isOk());
      applied = !u.patch();
    }
  }
  ASSERT_TRUE(applied);
  EXPECT_FALSE(sut.behind());
  EXPECT_EQ(sut.edtEpoch(), 200u);
  EXPECT_EQ(differences(sut, second), 0);
}

// The sim, the mapper, an EDT and a safe planner run by hand, so that map deltas and keyframes can be kept
// from the planner's mirror while the EDT gets all of them.
class SafeRig {
 public:
  SafeRig()
      : sim_(SimNode::create(world()).value()),
        mapper_(MapperNode::create({}).value()),
        edt_(EdtNode::create({}).value()) {
    PlannerNodeConfig pc;
    pc.planner = "safe";
    pc.deterministic = true;
    planner_.emplace(PlannerNode::create(pc).value());
    EXPECT_TRUE(planner_->onGoal(sim_.goal(0)).isOk());
  }
  static SimNodeConfig world() {
    SimNodeConfig c = smallWorld(0.03, 2);
    c.yaw_along_velocity = true;
    return c;
  }
  PlannerNode& planner() { return *planner_; }
  const MapperNode& mapper() const { return mapper_; }
  SimNode& sim() { return sim_; }
  int frameIndex() const { return frame_; }
  // Of the trajectories since the last call: how many there were and how many braked.
  std::pair<int, int> takeTicks() { return {std::exchange(ticks_, 0), std::exchange(braking_, 0)}; }

  // One camera frame (EDT every second, replanning every tenth). The planner gets the delta unless
  // drop_delta, and a keyframe only when keyframes_to_planner.
  void frame(bool drop_delta = false, bool keyframes_to_planner = true) {
    sim_.advanceTo(frame_ / 20.0);
    EXPECT_TRUE(planner_->onOdometry(sim_.odometry()).isOk());
    Result<MapperOutput> out = mapper_.onDisparity(sim_.renderDisparity());
    ASSERT_TRUE(out.isOk()) << out.status().message();
    EXPECT_TRUE(edt_.onDelta(out.value().delta).isOk());
    if (!drop_delta) {
      EXPECT_TRUE(planner_->onMapDelta(out.value().delta).isOk());
    }
    if (out.value().keyframe_due || edt_.needsKeyframe()) {
      const msg::MapKeyframe k = mapper_.keyframe(out.value().delta.header().stamp_ns());
      EXPECT_TRUE(edt_.onKeyframe(k).isOk());
      if (keyframes_to_planner) {
        EXPECT_TRUE(planner_->onMapKeyframe(k).isOk());
      }
    }
    if (frame_ % 2 == 0) {
      if (planner_->needsFullField()) edt_.requestFullField();
      if (std::optional<msg::EdtUpdate> u = edt_.update()) {
        EXPECT_TRUE(planner_->onEdtUpdate(*u).isOk());
      }
    }
    if (frame_ % 10 == 0) {
      if (std::optional<msg::Trajectory> tr = planner_->tick()) {
        ++ticks_;
        if (tr->fallback() != "none") ++braking_;
        EXPECT_TRUE(sim_.onTrajectory(*tr).isOk());
      }
    }
    ++frame_;
  }

 private:
  SimNode sim_;
  MapperNode mapper_;
  EdtNode edt_;
  std::optional<PlannerNode> planner_;
  int frame_ = 0, ticks_ = 0, braking_ = 0;
};

// Only the safe planner keeps a mirror; the others ignore map messages.
TEST(PlannerNode, OnlyAPlannerWithASafeStopMirrorsTheOccupancy) {
  for (const char* planner : {"ewok", "guided", "safe"}) {
    PlannerNodeConfig c;
    c.planner = planner;
    EXPECT_EQ(PlannerNode::create(c).value().needsOccupancy(), std::string(planner) == "safe") << planner;
  }
}

// The mirror follows the deltas from the first keyframe on, equal to the mapper's grid; a lost delta takes
// it out of sync until the next keyframe, after which it equals the mapper's grid again. Bad messages are
// refused and counted, and change nothing.
TEST(PlannerNode, OccupancyMirrorFollowsDeltasAndResynchronisesAfterAGap) {
  SafeRig rig;
  PlannerNode& sut = rig.planner();
  ASSERT_TRUE(sut.needsOccupancy());
  while (!sut.occupancySynced() && rig.frameIndex() < 40) rig.frame();
  ASSERT_TRUE(sut.occupancySynced());
  EXPECT_EQ(sut.occupancy()->stats().keyframes, 1u);
  while (rig.frameIndex() < 50) rig.frame();
  EXPECT_EQ(stateDifferences(sut.occupancy()->grid(), rig.mapper().grid()), 0);
  EXPECT_GT(sut.occupancy()->stats().deltas, 20u);

  // Invalid deltas and keyframes: refused, counted, the mirror still in sync and equal.
  msg::MapDelta bad_delta;
  {
    MapperNode probe = MapperNode::create({}).value();
    msg::Disparity image = rig.sim().renderDisparity();
    bad_delta = probe.onDisparity(image).value().delta;
    msg::MapKeyframe bad_key = probe.keyframe(image.header().stamp_ns());
    bad_key.mutable_cells()->pop_back();
    const std::uint64_t invalid = sut.stats().invalid;
    EXPECT_FALSE(sut.onMapKeyframe(bad_key).isOk());
    EXPECT_EQ(sut.stats().invalid, invalid + 1);
  }
  bad_delta.mutable_config()->set_finest_cell_m(std::numeric_limits<double>::quiet_NaN());
  const std::uint64_t invalid = sut.stats().invalid;
  EXPECT_FALSE(sut.onMapDelta(bad_delta).isOk());
  EXPECT_EQ(sut.stats().invalid, invalid + 1);
  EXPECT_EQ(sut.occupancy()->stats().invalid, 2u);
  EXPECT_TRUE(sut.occupancySynced());

  rig.frame(/*drop_delta=*/true);
  rig.frame();  // the next delta shows the gap
  EXPECT_FALSE(sut.occupancySynced());
  EXPECT_EQ(sut.occupancy()->stats().gaps, 1u);
  const int lost_at = rig.frameIndex();
  while (!sut.occupancySynced() && rig.frameIndex() < lost_at + 40) rig.frame();
  ASSERT_TRUE(sut.occupancySynced());
  EXPECT_LE(rig.frameIndex() - lost_at, 20);  // the next periodic keyframe (one a second)
  EXPECT_EQ(sut.occupancy()->stats().keyframes, 2u);
  EXPECT_EQ(stateDifferences(sut.occupancy()->grid(), rig.mapper().grid()), 0);
  rig.frame();
  EXPECT_EQ(stateDifferences(sut.occupancy()->grid(), rig.mapper().grid()), 0);
}

// Without a mirror in sync nothing counts as seen free, not even the take-off volume: the safe planner
// brakes on every tick and the vehicle stays at the start while the keyframes are kept from the planner;
// once the mirror is in sync it flies. A gap later in the flight brakes it again until the next keyframe.
TEST(PlannerNode, SafePlannerCommitsMotionOnlyWhileItsOccupancyMirrorIsInSync) {
  SafeRig rig;
  PlannerNode& sut = rig.planner();
  const Eigen::Vector3d start = rig.sim().state().position_m;
  while (rig.frameIndex() < 80) rig.frame(false, /*keyframes_to_planner=*/false);  // 4 s
  auto [ticks, braking] = rig.takeTicks();
  EXPECT_FALSE(sut.occupancySynced());
  EXPECT_EQ(ticks, 8);
  EXPECT_EQ(braking, ticks);
  EXPECT_EQ(sut.stats().unsynced_ticks, 8u);
  EXPECT_LT((rig.sim().state().position_m - start).norm(), 0.05);

  while (rig.frameIndex() < 240) rig.frame();  // 8 s more, keyframes delivered
  std::tie(ticks, braking) = rig.takeTicks();
  EXPECT_TRUE(sut.occupancySynced());
  EXPECT_EQ(sut.stats().unsynced_ticks, 10u);  // and the ticks at 4 and 4.5 s, before the keyframe at 5 s
  // Motion committed (how far it gets is the planner's business: the pipeline's flight tests).
  EXPECT_LT(braking, ticks);
  const Eigen::Vector3d flying = rig.sim().state().position_m;
  EXPECT_GT((flying - start).norm(), 1.0);

  // A lost delta and no keyframe: every tick brakes, counted.
  rig.frame(/*drop_delta=*/true, false);
  rig.frame(false, false);  // its delta shows the gap
  ASSERT_FALSE(sut.occupancySynced());
  while (rig.frameIndex() % 10 != 1) rig.frame(false, false);  // up to the first tick out of sync
  (void)rig.takeTicks();
  const std::uint64_t unsynced = sut.stats().unsynced_ticks;
  for (int k = 0; k < 40; ++k) rig.frame(false, false);
  std::tie(ticks, braking) = rig.takeTicks();
  EXPECT_EQ(ticks, 4);
  EXPECT_EQ(braking, ticks);
  EXPECT_EQ(sut.stats().unsynced_ticks, unsynced + 4);
}

}  // namespace
}  // namespace scrollgrid::services
