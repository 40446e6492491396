#include "stereo_node.h"

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/sim/camera.h"
#include "scrollgrid/sim/disparity_source.h"

namespace scrollgrid::services {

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
  Result<sim::StereoPair> pair = messages::fromProto(message, bulk);
  if (!pair) {
    ++stats_.invalid;
    stats_.last_error = pair.status().message();
    return pair.status();
  }
  const std::vector<float> full = sim::sgbmDisparity(pair.value(), config_.sgbm);
  messages::DisparityData d;
  d.disparity_px = sim::thesisImageFromSgbm(full, pair.value().camera, config_.min_valid_fraction,
                                            config_.mask_outside_sensor_fov);
  d.camera = sim::thesisDisparityCamera();
  d.camera.baseline_m = pair.value().baseline_m;
  d.world_T_camera = pair.value().world_T_left;
  msg::Disparity out;
  *out.mutable_header() = message.header();
  out.mutable_header()->set_source("stereo");
  messages::toProto(d, &out);
  ++stats_.pairs;
  return out;
}

}  // namespace scrollgrid::services
