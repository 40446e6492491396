// The stereo service's node: the simulator's stereo pairs, matched out of process, give the same image as
// the simulator's sgbm camera mode at the same pose, close to the true disparity; bad pairs are rejected.

#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/disparity_source.h"
#include "sim/sim_node.h"
#include "stereo/stereo_node.h"

namespace scrollgrid::services {
namespace {

SimNodeConfig sgbmWorld() {
  SimNodeConfig c;
  c.forest.side_m = 20.0;
  c.forest.density_per_m2 = 0.1;
  c.forest.seed = 3;
  c.mission.margin_m = 2.0;
  c.mission.min_clearance_m = 1.0;
  c.camera.mode = sim::DisparityMode::kSgbm;
  return c;
}

msg::StereoPair wire(const msg::StereoPair& m) {
  msg::StereoPair out;
  EXPECT_TRUE(out.ParseFromString(m.SerializeAsString()));
  return out;
}

TEST(Stereo, MatchesLikeTheSimulatorsSgbmModeAndNearTheTruth) {
  const SimNodeConfig world = sgbmWorld();
  SimNode sim = SimNode::create(world).value();
  ASSERT_TRUE(sim.publishesPairs());
  StereoNode stereo = StereoNode::create({}).value();
  const msg::StereoPair pair = sim.renderStereoPair();
  Result<msg::Disparity> d = stereo.onPair(wire(pair));
  ASSERT_TRUE(d.isOk()) << d.status().message();
  EXPECT_EQ(d.value().header().stamp_ns(), pair.header().stamp_ns());
  EXPECT_EQ(d.value().header().seq(), pair.header().seq());
  Result<messages::DisparityData> got = messages::fromProto(d.value());
  ASSERT_TRUE(got.isOk()) << got.status().message();

  // The in-process sgbm camera (same renderer parameters and seed) at the same pose.
  auto source = sim::makeDisparitySource(sim.forest(), world.camera).value();
  const Eigen::Isometry3d pose = sim::cameraPoseFromBody(sim.state().worldTBody());
  const sim::DisparityImage want = source->render(pose);
  ASSERT_EQ(got.value().disparity_px.size(), want.disparity_px.size());
  int differ = 0;
  for (std::size_t i = 0; i < want.disparity_px.size(); ++i) {
    const float a = got.value().disparity_px[i], b = want.disparity_px[i];
    if (std::isnan(a) != std::isnan(b) || (!std::isnan(a) && a != b)) ++differ;
  }
  EXPECT_EQ(differ, 0);

  // Against the truth: most pixels with a true disparity are valid and within half a pixel.
  const std::vector<float> truth = sim::trueDisparity(sim.forest(), got.value().camera, pose);
  int seen = 0, valid = 0, close = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const float a = got.value().disparity_px[i];
    if (std::isnan(truth[i])) continue;
    ++seen;
    if (std::isnan(a)) continue;
    ++valid;
    close += std::abs(a - truth[i]) < 0.5f;
  }
  ASSERT_GT(seen, 1000);
  EXPECT_GT(valid, seen / 2);
  EXPECT_GT(close, valid * 8 / 10);
  EXPECT_EQ(stereo.stats().pairs, 1u);
}

TEST(Stereo, RejectsBadPairsAndKeepsRunning) {
  SimNode sim = SimNode::create(sgbmWorld()).value();
  StereoNode stereo = StereoNode::create({}).value();
  const msg::StereoPair good = sim.renderStereoPair();

  msg::StereoPair short_image = good;
  short_image.mutable_right_u8()->pop_back();
  EXPECT_FALSE(stereo.onPair(short_image).isOk());
  msg::StereoPair nan_focal = good;
  nan_focal.mutable_camera()->set_focal_px(std::nan(""));
  EXPECT_FALSE(stereo.onPair(nan_focal).isOk());
  msg::StereoPair huge = good;
  huge.mutable_camera()->set_width_px(100000);
  EXPECT_FALSE(stereo.onPair(huge).isOk());
  msg::StereoPair no_seq = good;
  no_seq.mutable_header()->set_seq(0);
  EXPECT_FALSE(stereo.onPair(no_seq).isOk());
  msg::StereoPair bulk_missing = good;
  bulk_missing.mutable_bulk()->set_segment("/scrollgrid.0.stereo_pair");
  EXPECT_FALSE(stereo.onPair(bulk_missing).isOk());
  const std::vector<std::uint8_t> odd(17);
  EXPECT_FALSE(stereo.onPair(bulk_missing, &odd).isOk());
  EXPECT_EQ(stereo.stats().invalid, 6u);
  EXPECT_TRUE(stereo.onPair(good).isOk());
}

}  // namespace
}  // namespace scrollgrid::services
