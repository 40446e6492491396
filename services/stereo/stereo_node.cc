#include "stereo_node.h"

#include <utility>

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/disparity_source.h"
#include "scrollgrid/sim/stereo_renderer.h"

namespace scrollgrid::services {
namespace {

sim::StereoPair simPair(messages::StereoPairData&& d) {
  sim::StereoPair p;
  p.camera.width_px = d.width_px;
  p.camera.height_px = d.height_px;
  p.camera.focal_px = d.focal_px;
  p.camera.cx_px = d.cx_px;
  p.camera.cy_px = d.cy_px;
  p.baseline_m = d.baseline_m;
  p.world_T_left = d.world_T_left;
  p.left = sim::GreyImage{d.width_px, d.height_px, std::move(d.left_u8)};
  p.right = sim::GreyImage{d.width_px, d.height_px, std::move(d.right_u8)};
  return p;
}

}  // namespace

Status StereoNodeConfig::validate() const {
  if (Status s = sgbm.validate(); !s) return s;
  if (!(min_valid_fraction > 0.0) || min_valid_fraction > 1.0)
    return Status::invalid("stereo: min_valid_fraction must be in (0, 1]");
  return Status::ok();
}

Result<StereoNode> StereoNode::create(const StereoNodeConfig& config) {
  if (Status s = config.validate(); !s) return s;
  return StereoNode(config);
}

Result<msg::Disparity> StereoNode::onPair(const msg::StereoPair& message,
                                          const std::vector<std::uint8_t>* bulk) {
  Result<messages::StereoPairData> decoded = messages::fromProto(message, bulk);
  if (!decoded) {
    ++stats_.invalid;
    stats_.last_error = decoded.status().message();
    return decoded.status();
  }
  const sim::StereoPair pair = simPair(std::move(decoded).value());
  const std::vector<float> full = sim::sgbmDisparity(pair, config_.sgbm);
  messages::DisparityData d;
  d.disparity_px = sim::thesisImageFromSgbm(full, pair.camera, config_.min_valid_fraction,
                                            config_.mask_outside_sensor_fov);
  d.camera = sim::thesisDisparityCamera();
  d.camera.baseline_m = pair.baseline_m;
  d.world_T_camera = pair.world_T_left;
  msg::Disparity out;
  *out.mutable_header() = message.header();
  out.mutable_header()->set_source("stereo");
  messages::toProto(d, &out);
  ++stats_.pairs;
  return out;
}

}  // namespace scrollgrid::services
