// Core types to and from the pipeline's messages, and the rejection of malformed input.

#include "scrollgrid/messages/codec.h"

#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "scrollgrid/occupancy/grid_specs.h"
#include "support/forest_flight.h"
#include "support/random.h"

namespace scrollgrid::messages {
namespace {

const grid::GridConfig kConfig = occupancy::findThesisGrid("multires64x32L3")->options.grid;

template <class M>
M wireCopy(const M& m) {
  M out;
  EXPECT_TRUE(out.ParseFromString(m.SerializeAsString()));
  return out;
}

template <class M>
void stamp(M* m, const char* frame = "world") {
  fillHeader(m->mutable_header(), 123456789, 7, frame, "test");
}

edt::MapDelta randomDelta(std::uint64_t seed) {
  std::mt19937_64 rng = test::seededRng(seed);
  std::uniform_int_distribution<int> cell(-5000, 5000), level(0, kConfig.num_levels - 1), value(0, 255);
  edt::MapDelta d;
  for (int s = 0; s < 2; ++s) {
    edt::ScrollStep step{};
    for (int l = 0; l < kConfig.num_levels; ++l) {
      step.old_offsets[l] = {cell(rng), cell(rng), cell(rng)};
      step.new_offsets[l] = {cell(rng), cell(rng), cell(rng)};
    }
    d.scrolls.push_back(step);
  }
  for (int i = 0; i < 500; ++i) {
    d.changes.push_back({static_cast<std::int8_t>(level(rng)),
                         {cell(rng), cell(rng), cell(rng)},
                         static_cast<std::uint8_t>(value(rng))});
  }
  return d;
}

TEST(Codec, MapDeltaRoundTrips) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const edt::MapDelta d = randomDelta(seed);
    msg::MapDelta m;
    stamp(&m);
    toProto(kConfig, m.mutable_config());
    toProto(d, kConfig.num_levels, &m);
    msg::MapDelta parsed;
    ASSERT_TRUE(parsed.ParseFromString(m.SerializeAsString()));
    Result<edt::MapDelta> back = fromProto(parsed, kConfig);
    ASSERT_TRUE(back.isOk()) << back.status().message();
    ASSERT_EQ(back.value().scrolls.size(), d.scrolls.size());
    for (std::size_t s = 0; s < d.scrolls.size(); ++s) {
      for (int l = 0; l < kConfig.num_levels; ++l) {
        EXPECT_EQ(back.value().scrolls[s].old_offsets[l], d.scrolls[s].old_offsets[l]);
        EXPECT_EQ(back.value().scrolls[s].new_offsets[l], d.scrolls[s].new_offsets[l]);
      }
    }
    ASSERT_EQ(back.value().changes.size(), d.changes.size());
    for (std::size_t i = 0; i < d.changes.size(); ++i) {
      EXPECT_EQ(back.value().changes[i].level, d.changes[i].level);
      EXPECT_EQ(back.value().changes[i].cell, d.changes[i].cell);
      EXPECT_EQ(back.value().changes[i].value, d.changes[i].value);
    }
  }
}

TEST(Codec, MalformedMapDeltasAreRejected) {
  msg::MapDelta good;
  stamp(&good);
  toProto(kConfig, good.mutable_config());
  toProto(randomDelta(1), kConfig.num_levels, &good);
  ASSERT_TRUE(fromProto(good, kConfig).isOk());
  const auto rejected = [&](auto mutate) {
    msg::MapDelta m = good;
    mutate(m);
    Result<edt::MapDelta> r = fromProto(m, kConfig);
    return !r.isOk() && !r.status().message().empty();
  };
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_header()->set_seq(0); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_header()->set_frame_id("mars"); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_header()->set_stamp_ns(-5); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_config()->set_num_levels(2); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_config()->set_dims_cells(0, 63); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_config()->set_finest_cell_m(std::nan("")); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_config()->clear_dims_cells(); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_scrolls(0)->mutable_old_offsets()->RemoveLast(); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_scrolls(0)->set_new_offsets(0, 1 << 30); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.add_change_level(0); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.set_change_level(3, 3); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_change_xyz()->RemoveLast(); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.mutable_change_value()->pop_back(); }));
  EXPECT_TRUE(rejected([](msg::MapDelta& m) { m.set_change_xyz(5, -(1 << 29)); }));
}

TEST(Codec, KeyframeAndDistanceFrameRoundTrip) {
  const occupancy::OccupancyGrid g = test::warmedForestGrid("multires64x32L3");
  const occupancy::GridState state = g.exportState();
  msg::MapKeyframe k;
  stamp(&k);
  toProto(state, &k);
  Result<occupancy::GridState> back = fromProto(k);
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back.value().cells, state.cells);
  for (int l = 0; l < kConfig.num_levels; ++l) EXPECT_EQ(back.value().offsets[l], state.offsets[l]);
  // From shared memory: the same bytes as a bulk payload.
  msg::MapKeyframe kb = k;
  kb.clear_cells();
  kb.mutable_bulk()->set_segment("/x");
  EXPECT_FALSE(fromProto(kb).isOk());  // bulk named but not read
  EXPECT_TRUE(fromProto(kb, &state.cells).isOk());
  std::vector<std::uint8_t> short_bulk(state.cells.begin(), state.cells.end() - 1);
  EXPECT_FALSE(fromProto(kb, &short_bulk).isOk());
  msg::MapKeyframe bad = k;
  bad.mutable_cells()->pop_back();
  EXPECT_FALSE(fromProto(bad).isOk());

  edt::EdtOptions opt;
  opt.incremental = false;
  edt::MultiresEdt e = edt::MultiresEdt::create(kConfig, opt).value();
  ASSERT_TRUE(e.computeBatch(g).isOk());
  EdtFrame f;
  f.state = e.exportState();
  f.mask.full = true;
  f.mask.coarsest_level = kConfig.num_levels - 1;
  f.mask.dims_cells = kConfig.dims_cells;
  f.mask.coarse_offset = f.state.offsets[kConfig.num_levels - 1];
  f.mask.blocks.assign(static_cast<std::size_t>(kConfig.dims_cells.prod()), 1);
  msg::EdtUpdate u;
  stamp(&u);
  toProto(f, &u);
  Result<EdtFrame> fb = fromProto(u);
  ASSERT_TRUE(fb.isOk()) << fb.status().message();
  EXPECT_EQ(fb.value().state.distances_m, f.state.distances_m);
  EXPECT_EQ(fb.value().mask.blocks, f.mask.blocks);
  // And the EDT accepts the decoded state.
  edt::MultiresEdt mirror = edt::MultiresEdt::create(kConfig, opt).value();
  EXPECT_TRUE(mirror.importState(fb.value().state).isOk());
  msg::EdtUpdate ub = u;
  ub.set_truncation_m(-1.0);
  EXPECT_FALSE(fromProto(ub).isOk());
  ub = u;
  ub.mutable_distances_m()->RemoveLast();
  EXPECT_FALSE(fromProto(ub).isOk());
  ub = u;
  ub.set_coarse_offset(0, ub.coarse_offset(0) + 1);
  EXPECT_FALSE(fromProto(ub).isOk());
  ub = u;
  ub.mutable_changed_blocks()->push_back('\1');
  EXPECT_FALSE(fromProto(ub).isOk());
}

TEST(Codec, DisparityRoundTripsAndRejectsBadImages) {
  const sim::CameraFrame& frame = test::forestFlightFrames()[3];
  DisparityData d{frame.disparity_px, frame.camera, frame.world_T_camera};
  msg::Disparity m;
  stamp(&m, "camera");
  toProto(d, &m);
  Result<DisparityData> back = fromProto(m);
  ASSERT_TRUE(back.isOk()) << back.status().message();
  ASSERT_EQ(back.value().disparity_px.size(), d.disparity_px.size());
  for (std::size_t i = 0; i < d.disparity_px.size(); ++i) {
    const float a = back.value().disparity_px[i], b = d.disparity_px[i];
    EXPECT_TRUE((std::isnan(a) && std::isnan(b)) || a == b);
  }
  EXPECT_TRUE(back.value().world_T_camera.isApprox(d.world_T_camera, 1e-12));
  const auto rejected = [&](auto mutate) {
    msg::Disparity x = m;
    mutate(x);
    return !fromProto(x).isOk();
  };
  EXPECT_TRUE(rejected([](msg::Disparity& x) { x.mutable_disparity_px()->RemoveLast(); }));
  EXPECT_TRUE(
      rejected([](msg::Disparity& x) { x.set_disparity_px(10, std::numeric_limits<float>::infinity()); }));
  EXPECT_TRUE(rejected([](msg::Disparity& x) { x.set_disparity_px(10, -3.0f); }));
  EXPECT_TRUE(rejected([](msg::Disparity& x) { x.mutable_camera()->set_width_px(0); }));
  EXPECT_TRUE(rejected([](msg::Disparity& x) { x.mutable_camera()->set_focal_px(std::nan("")); }));
  EXPECT_TRUE(
      rejected([](msg::Disparity& x) { x.mutable_world_t_camera()->mutable_orientation()->set_w(3.0); }));
  EXPECT_TRUE(
      rejected([](msg::Disparity& x) { x.mutable_world_t_camera()->mutable_position_m()->set_x(INFINITY); }));
  EXPECT_TRUE(rejected([](msg::Disparity& x) { x.clear_world_t_camera(); }));
}

TEST(Codec, TrajectoryAndOdometryRoundTripAndRejectBadValues) {
  TrajectoryUpdate t;
  t.planner = "guided";
  t.reset = true;
  t.start_time_s = 12.5;
  t.order = 6;
  t.dt_s = 0.5;
  for (int i = 0; i < 7; ++i) t.control_points_m.emplace_back(i, 0.5 * i, 1.0);
  msg::Trajectory m;
  stamp(&m);
  toProto(t, &m);
  Result<TrajectoryUpdate> back = fromProto(wireCopy(m));
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back.value().control_points_m, t.control_points_m);
  EXPECT_DOUBLE_EQ(back.value().start_time_s, 12.5);
  EXPECT_EQ(back.value().order, 6);
  EXPECT_EQ(back.value().dt_s, 0.5);
  EXPECT_TRUE(back.value().reset);
  EXPECT_EQ(back.value().planner, "guided");
  EXPECT_FALSE(back.value().look_at_m.has_value());  // optional: absent unless set
  t.look_at_m = Eigen::Vector3d(4.0, -2.0, 1.5);
  msg::Trajectory with_look;
  stamp(&with_look);
  toProto(t, &with_look);
  Result<TrajectoryUpdate> looked = fromProto(wireCopy(with_look));
  ASSERT_TRUE(looked.isOk()) << looked.status().message();
  ASSERT_TRUE(looked.value().look_at_m.has_value());
  EXPECT_EQ(*looked.value().look_at_m, *t.look_at_m);
  with_look.mutable_look_at_m()->set_y(std::nan(""));
  EXPECT_FALSE(fromProto(with_look).isOk());
  const auto rejected = [&](const std::function<void(msg::Trajectory&)>& mutate) {
    msg::Trajectory x = m;
    mutate(x);
    return !fromProto(x).isOk();
  };
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.mutable_control_points_m(2)->set_y(std::nan("")); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.mutable_control_points_m(0)->set_x(INFINITY); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.mutable_control_points_m(6)->set_z(2e6); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_order(40); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_order(1); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_dt_s(0.0); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_dt_s(-0.5); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_dt_s(std::nan("")); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.set_start_time_ns(-1); }));
  // Fewer than `order` points make no segment, with or without reset.
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.mutable_control_points_m()->DeleteSubrange(0, 2); }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) {
    x.set_reset(false);
    x.mutable_control_points_m()->DeleteSubrange(0, 2);
  }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) {
    for (int i = 0; i < 5000; ++i) *x.add_control_points_m() = x.control_points_m(0);
  }));
  EXPECT_TRUE(rejected([](msg::Trajectory& x) { x.mutable_header()->set_seq(0); }));

  OdometryData o;
  o.time_s = 4.0;
  o.position_m = {1.0, 2.0, 3.0};
  o.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()));
  o.velocity_m_s = {0.1, 0.2, 0.3};
  o.angular_velocity_rad_s = {0.0, 0.0, 0.4};
  msg::Odometry om;
  stamp(&om);
  om.mutable_header()->set_stamp_ns(toNs(o.time_s));
  toProto(o, &om);
  Result<OdometryData> ob = fromProto(wireCopy(om));
  ASSERT_TRUE(ob.isOk()) << ob.status().message();
  EXPECT_TRUE(ob.value().position_m.isApprox(o.position_m));
  EXPECT_TRUE(ob.value().velocity_m_s.isApprox(o.velocity_m_s));
  EXPECT_TRUE(ob.value().angular_velocity_rad_s.isApprox(o.angular_velocity_rad_s));
  EXPECT_LT(ob.value().orientation.angularDistance(o.orientation), 1e-12);
  EXPECT_DOUBLE_EQ(ob.value().time_s, 4.0);
  om.mutable_velocity_m_s()->set_z(INFINITY);
  EXPECT_FALSE(fromProto(om).isOk());
}

TEST(Codec, StereoPairRoundTripsAndRejectsBadValues) {
  StereoPairData p;
  p.width_px = 32;
  p.height_px = 20;
  p.focal_px = 30.0;
  p.cx_px = 15.5;
  p.cy_px = 9.5;
  p.baseline_m = 0.11;
  p.world_T_left.translation() = Eigen::Vector3d(1.0, -2.0, 1.5);
  for (int i = 0; i < 32 * 20; ++i) {
    p.left_u8.push_back(static_cast<std::uint8_t>(i));
    p.right_u8.push_back(static_cast<std::uint8_t>(3 * i));
  }
  msg::StereoPair m;
  stamp(&m);
  m.mutable_header()->set_frame_id("camera");
  toProto(p, &m);
  Result<StereoPairData> back = fromProto(wireCopy(m));
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back.value().width_px, 32);
  EXPECT_EQ(back.value().height_px, 20);
  EXPECT_EQ(back.value().focal_px, 30.0);
  EXPECT_EQ(back.value().cx_px, 15.5);
  EXPECT_EQ(back.value().cy_px, 9.5);
  EXPECT_EQ(back.value().baseline_m, 0.11);
  EXPECT_TRUE(back.value().world_T_left.isApprox(p.world_T_left));
  EXPECT_EQ(back.value().left_u8, p.left_u8);
  EXPECT_EQ(back.value().right_u8, p.right_u8);
  // The same pixels from shared memory (left then right).
  msg::StereoPair shared = m;
  shared.clear_left_u8();
  shared.clear_right_u8();
  shared.mutable_bulk()->set_size_bytes(2 * 32 * 20);
  std::vector<std::uint8_t> bulk = p.left_u8;
  bulk.insert(bulk.end(), p.right_u8.begin(), p.right_u8.end());
  Result<StereoPairData> from_bulk = fromProto(shared, &bulk);
  ASSERT_TRUE(from_bulk.isOk()) << from_bulk.status().message();
  EXPECT_EQ(from_bulk.value().right_u8, p.right_u8);
  bulk.pop_back();
  EXPECT_FALSE(fromProto(shared, &bulk).isOk());
  EXPECT_FALSE(fromProto(shared).isOk());
  msg::StereoPair bad = m;
  bad.mutable_camera()->set_baseline_m(0.0);
  EXPECT_FALSE(fromProto(bad).isOk());
  bad = m;
  bad.mutable_right_u8()->pop_back();
  EXPECT_FALSE(fromProto(bad).isOk());
}

TEST(Codec, GoalRoundTripsAndRejectsBadValues) {
  const GoalData g{{-5.0, 12.0, 1.0}, {55.0, 12.0, 1.0}, 1.5, 2.0, 0.25};
  msg::Goal m;
  stamp(&m);
  toProto(g, &m);
  Result<GoalData> back = fromProto(wireCopy(m));
  ASSERT_TRUE(back.isOk()) << back.status().message();
  EXPECT_EQ(back.value().start_m, g.start_m);
  EXPECT_EQ(back.value().goal_m, g.goal_m);
  EXPECT_EQ(back.value().speed_m_s, 1.5);
  EXPECT_EQ(back.value().max_velocity_m_s, 2.0);
  EXPECT_DOUBLE_EQ(back.value().start_time_s, 0.25);
  const auto rejected = [&](auto mutate) {
    msg::Goal x = m;
    mutate(x);
    return !fromProto(x).isOk();
  };
  EXPECT_TRUE(rejected([](msg::Goal& x) { x.clear_goal_m(); }));
  EXPECT_TRUE(rejected([](msg::Goal& x) { x.mutable_start_m()->set_y(std::nan("")); }));
  EXPECT_TRUE(rejected([](msg::Goal& x) { x.set_speed_m_s(0.0); }));
  EXPECT_TRUE(rejected([](msg::Goal& x) { x.set_max_velocity_m_s(INFINITY); }));
  EXPECT_TRUE(rejected([](msg::Goal& x) { x.mutable_header()->set_seq(0); }));
}

TEST(Codec, GarbageBytesNeverCrash) {
  // Random bytes either fail to parse or decode to an error or a valid value: never a crash.
  std::mt19937_64 rng = test::seededRng(77);
  int parsed = 0;
  for (int i = 0; i < 2000; ++i) {
    std::string bytes(rng() % 300, '\0');
    for (char& c : bytes) c = static_cast<char>(rng());
    msg::MapDelta d;
    if (d.ParseFromString(bytes)) {
      ++parsed;
      (void)fromProto(d, kConfig);
    }
    msg::EdtUpdate u;
    if (u.ParseFromString(bytes)) (void)fromProto(u);
    msg::Disparity p;
    if (p.ParseFromString(bytes)) (void)fromProto(p);
    msg::Trajectory t;
    if (t.ParseFromString(bytes)) (void)fromProto(t);
  }
  RecordProperty("parsed", parsed);
}

}  // namespace
}  // namespace scrollgrid::messages
