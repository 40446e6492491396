// The planner service's node (services/planner/planner_node.h): the velocity limit of the goal and the
// configuration, and the EDT's epoch, which keeps a restarted EDT's patches off the previous one's field.

#include "planner/planner_node.h"

#include <cmath>
#include <limits>
#include <optional>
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

}  // namespace
}  // namespace scrollgrid::services
