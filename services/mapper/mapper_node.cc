#include "mapper_node.h"

#include "scrollgrid/occupancy/grid_specs.h"

namespace scrollgrid::services {

Result<occupancy::OccupancyGridOptions> MapperConfig::gridOptions() const {
  Result<occupancy::GridSpec> spec = occupancy::parseGridSpec(map);
  if (!spec) return spec.status();
  occupancy::OccupancyGridOptions options = spec.value().options;
  options.vertical_deadband_m = vertical_deadband_m;
  options.max_hit_range_m = max_hit_range_m;
  options.disparity_min_support = disparity_min_support;
  options.hit_guard = hit_guard;
  return options;
}

Status MapperConfig::validate() const {
  Result<occupancy::OccupancyGridOptions> options = gridOptions();
  if (!options) return options.status();
  if (Status s = options.value().validate(); !s) return Status::invalid("mapper: " + s.message());
  if (keyframe_every < 1 || keyframe_every > 100000)
    return Status::invalid("mapper: keyframe_every must be in [1, 100000]");
  return Status::ok();
}

Result<MapperNode> MapperNode::create(const MapperConfig& config) {
  if (Status s = config.validate(); !s) return s;
  Result<occupancy::OccupancyGrid> grid = occupancy::OccupancyGrid::create(config.gridOptions().value());
  if (!grid) return grid.status();
  return MapperNode(config, std::move(grid).value());
}

msg::MapKeyframe MapperNode::keyframe(std::int64_t stamp_ns) const {
  msg::MapKeyframe k;
  messages::fillHeader(k.mutable_header(), stamp_ns, stats_.keyframes + 1, "world", "mapper");
  k.set_delta_seq(delta_seq_);
  k.set_mapper_epoch(config_.epoch);
  messages::toProto(grid_.exportState(), &k);
  return k;
}

Status MapperNode::restore(const msg::MapKeyframe& keyframe) {
  Result<occupancy::GridState> state = messages::fromProto(keyframe);
  if (!state) return state.status();
  return grid_.importState(state.value());
}

msg::MapDelta MapperNode::deltaMessage(const edt::MapDelta& delta, std::int64_t stamp_ns, bool scroll_ahead) {
  msg::MapDelta out;
  ++delta_seq_;
  messages::fillHeader(out.mutable_header(), stamp_ns, delta_seq_, "world", "mapper");
  out.set_delta_seq(delta_seq_);
  out.set_mapper_epoch(config_.epoch);
  out.set_scroll_ahead(scroll_ahead);
  messages::toProto(grid_.geometry().config(), out.mutable_config());
  messages::toProto(delta, grid_.geometry().numLevels(), &out);
  return out;
}

Result<MapperOutput> MapperNode::onDisparity(const msg::Disparity& message,
                                             const std::vector<std::uint8_t>* bulk, const AheadSink& ahead) {
  Result<messages::DisparityData> d = messages::fromProto(message, bulk);
  const auto reject = [&](const Status& s) -> Result<MapperOutput> {
    ++stats_.invalid;
    stats_.last_error = s.message();
    return s;
  };
  if (!d) return reject(d.status());
  const std::uint64_t seq = message.header().seq();
  if (last_image_seq_ != 0 && seq <= last_image_seq_) {
    return reject(Status::invalid("mapper: image sequence " + std::to_string(seq) + " not after " +
                                  std::to_string(last_image_seq_) + " (duplicate or reordered)"));
  }
  if (Status s = messages::validateStampAfter(message.header().stamp_ns(), last_image_stamp_ns_); !s)
    return reject(Status::invalid("mapper: image " + std::to_string(seq) + ": " + s.message()));
  if (last_image_seq_ != 0) stats_.dropped += seq - last_image_seq_ - 1;
  const occupancy::DisparityFrame frame{d.value().disparity_px, d.value().camera, d.value().world_T_camera};
  if (Status s = frame.validate(); !s) return reject(s);
  // The grid is centred on the camera (the body is 0.1 m behind it; the difference is below a cell).
  Result<occupancy::ScrollReport> scrolled = grid_.scrollTo(d.value().world_T_camera.translation());
  if (!scrolled) return reject(scrolled.status());
  if (scrolled.value().moved()) {
    ++stats_.scrolls;
    stats_.vertical_scrolls += scrolled.value().old_centre.z() != scrolled.value().new_centre.z();
  }
  const std::int64_t stamp_ns = message.header().stamp_ns();
  edt::MapDelta delta;
  delta.addScroll(scrolled.value());
  if (config_.scroll_ahead && ahead && !delta.empty()) {
    ahead(deltaMessage(delta, stamp_ns, true));
    delta.clear();
  }
  Result<occupancy::UpdateReport> updated = grid_.integrateDisparity(frame);
  if (updated) {
    delta.addUpdate(updated.value());
  } else {  // the scroll happened: it still goes out, so consumers stay in step
    ++stats_.invalid;
    stats_.last_error = updated.status().message();
  }
  last_image_seq_ = seq;
  last_image_stamp_ns_ = stamp_ns;
  ++stats_.images;
  MapperOutput out;
  out.delta = deltaMessage(delta, stamp_ns, false);
  if (keyframe_requested_ || stats_.images % static_cast<std::uint64_t>(config_.keyframe_every) == 0) {
    keyframe_requested_ = false;
    out.keyframe_due = true;
    ++stats_.keyframes;
  }
  return out;
}

}  // namespace scrollgrid::services
