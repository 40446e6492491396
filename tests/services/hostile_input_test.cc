// Hostile input at every node: wrong sizes and dimensions, NaN and infinite values, duplicate and
// reordered sequence numbers, stamps from the future, levels the grid does not have. Each message is
// refused with a reason and counted, and the node keeps working: valid messages after it are taken and
// the EDT still mirrors the mapper exactly.

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "chain_checks.h"

namespace scrollgrid::services {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// A chain a few frames into its flight, so every node has state to protect.
NodeChain warmChain() {
  NodeChain p = NodeChain::create(smallChain(0.05, 3)).value();
  while (p.frame() < 30) p.step();
  return p;
}

TEST(HostileInput, MapperRefusesBadImagesAndKeepsMapping) {
  NodeChain p = warmChain();
  MapperNode& m = p.mapper();
  p.sim().advanceTo(p.timeS());
  const msg::Disparity good = p.sim().renderDisparity();
  std::vector<msg::Disparity> bad(7, good);
  bad[0].mutable_disparity_px()->RemoveLast();                                           // wrong size
  bad[1].mutable_camera()->set_width_px(bad[1].camera().width_px() + 1);                 // wrong dimensions
  bad[2].mutable_camera()->set_focal_px(kNaN);                                           // NaN camera model
  bad[3].mutable_world_t_camera()->mutable_position_m()->set_x(kInf);                    // infinite pose
  bad[4].mutable_header()->set_stamp_ns(good.header().stamp_ns() + 3600'000'000'000LL);  // the future
  bad[5].mutable_header()->set_stamp_ns(good.header().stamp_ns() - 1'000'000'000LL);     // the past
  bad[6].mutable_header()->set_frame_id("nowhere");                                      // unknown frame
  bad[6].mutable_header()->set_seq(good.header().seq() + 1);
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const std::uint64_t invalid = m.stats().invalid;
    EXPECT_FALSE(m.onDisparity(bad[i]).isOk()) << i;
    EXPECT_EQ(m.stats().invalid, invalid + 1) << i;
    EXPECT_FALSE(m.stats().last_error.empty());
  }
  EXPECT_TRUE(m.onDisparity(good).isOk());
  EXPECT_FALSE(m.onDisparity(good).isOk());  // the same image again: a duplicate
  // The flight goes on and the EDT still mirrors the mapper.
  while (p.frame() < 60) p.step();
  ASSERT_FALSE(p.edt().needsKeyframe());
  (void)p.edt().update();
  expectMirrorsMapper(p);
}

TEST(HostileInput, EdtRefusesBadDeltasAndKeyframesAndStaysInSync) {
  NodeChain p = warmChain();
  EdtNode& e = p.edt();
  p.sim().advanceTo(p.timeS());
  MapperNode probe = MapperNode::create({}).value();  // makes well-formed messages to damage
  const msg::Disparity image = p.sim().renderDisparity();
  const msg::MapDelta delta = probe.onDisparity(image).value().delta;
  const msg::MapKeyframe key = probe.keyframe(image.header().stamp_ns());
  std::vector<msg::MapDelta> bad(4, delta);
  bad[0].mutable_config()->set_finest_cell_m(kNaN);
  bad[1].add_change_level(99);  // a level we do not have (and the parallel arrays no longer match)
  bad[2].mutable_header()->set_seq(0);
  bad[3].mutable_config()->clear_dims_cells();
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const std::uint64_t invalid = e.stats().invalid;
    EXPECT_FALSE(e.onDelta(bad[i]).isOk()) << i;
    EXPECT_EQ(e.stats().invalid, invalid + 1) << i;
  }
  std::vector<msg::MapKeyframe> bad_keys(3, key);
  bad_keys[0].mutable_cells()->pop_back();  // wrong size
  bad_keys[1].mutable_config()->set_num_levels(7);
  bad_keys[2].mutable_header()->set_frame_id("x");
  for (std::size_t i = 0; i < bad_keys.size(); ++i) {
    const std::uint64_t invalid = e.stats().invalid;
    EXPECT_FALSE(e.onKeyframe(bad_keys[i]).isOk()) << i;
    EXPECT_EQ(e.stats().invalid, invalid + 1) << i;
  }
  // A duplicate of the last delta is ignored and counted, not applied twice.
  const std::uint64_t duplicates = e.mirrorStats().duplicates;
  msg::MapDelta again = delta;
  again.set_delta_seq(e.lastDeltaSeq());
  again.set_mapper_epoch(1);
  EXPECT_TRUE(e.onDelta(again).isOk());
  EXPECT_EQ(e.mirrorStats().duplicates, duplicates + 1);
  while (p.frame() < 60) p.step();
  ASSERT_FALSE(e.needsKeyframe());
  (void)e.update();
  expectMirrorsMapper(p);
}

TEST(HostileInput, PlannerRefusesBadFieldsAndBrakesOnAFieldFromTheFuture) {
  NodeChain p = warmChain();
  PlannerNode& pl = p.planner();
  p.edt().requestFullField();
  std::optional<msg::EdtUpdate> full = p.edt().update();
  ASSERT_TRUE(full.has_value());
  std::vector<msg::EdtUpdate> bad(3, *full);
  bad[0].mutable_distances_m()->RemoveLast();   // wrong size
  bad[1].mutable_distances_m()->Set(7, kNaN);   // NaN distance
  bad[2].mutable_distances_m()->Set(9, -1.0f);  // negative distance
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const std::uint64_t invalid = pl.stats().invalid;
    EXPECT_FALSE(pl.onEdtUpdate(bad[i]).isOk()) << i;
    EXPECT_EQ(pl.stats().invalid, invalid + 1) << i;
  }
  // A field stamped an hour ahead of the odometry is stale: the planner brakes.
  msg::EdtUpdate future = *full;
  future.mutable_header()->set_stamp_ns(full->header().stamp_ns() + 3600'000'000'000LL);
  ASSERT_TRUE(pl.onEdtUpdate(future).isOk());
  const std::uint64_t fallbacks = pl.stats().fallbacks;
  ASSERT_TRUE(pl.tick().has_value());
  EXPECT_EQ(pl.stats().fallbacks, fallbacks + 1);
  EXPECT_EQ(pl.stats().last_fallback, "stale_field");
  msg::Odometry odom = p.sim().odometry();
  odom.mutable_velocity_m_s()->set_y(kNaN);
  EXPECT_FALSE(pl.onOdometry(odom).isOk());
  // Positions beyond 1e6 m (whose cells would not fit an int) are refused; queries there are safe.
  msg::Goal far = p.sim().goal(0);
  far.mutable_goal_m()->set_y(3.3e8);
  EXPECT_FALSE(pl.onGoal(far).isOk());
  EXPECT_DOUBLE_EQ(pl.field().distanceAt(Eigen::Vector3d(0.0, 3.3e8, 1.0)), pl.field().truncationM());
}

TEST(HostileInput, SimulatorRefusesBadTrajectories) {
  NodeChain p = warmChain();
  SimNode& s = p.sim();
  std::optional<msg::Trajectory> t = p.planner().tick();
  ASSERT_TRUE(t.has_value());
  std::vector<msg::Trajectory> bad(5, *t);
  ASSERT_GT(bad[0].control_points_m_size(), 0);
  bad[0].mutable_control_points_m(0)->set_z(kNaN);
  bad[1].mutable_header()->set_stamp_ns(messages::toNs(s.state().time_s + 60.0));  // from the future
  bad[2].set_order(99);
  bad[3].set_start_time_ns(messages::toNs(s.state().time_s + 60.0));  // a spline far in the future
  bad[4].set_dt_s(kNaN);
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const std::uint64_t invalid = s.stats().invalid;
    EXPECT_FALSE(s.onTrajectory(bad[i]).isOk()) << i;
    EXPECT_EQ(s.stats().invalid, invalid + 1) << i;
  }
  EXPECT_TRUE(s.onTrajectory(*t).isOk());
  EXPECT_FALSE(s.onTrajectory(*t).isOk());  // the same sequence number again
}

}  // namespace
}  // namespace scrollgrid::services
