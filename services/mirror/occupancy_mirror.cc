#include "occupancy_mirror.h"

#include <algorithm>

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/occupancy/grid_specs.h"

namespace scrollgrid::services {

Status OccupancyMirrorConfig::validate() const {
  if (Result<occupancy::GridSpec> s = occupancy::parseGridSpec(map); !s) return s.status();
  if (max_buffered_deltas > 100000)
    return Status::invalid("mirror: max_buffered_deltas must be at most 100000");
  return Status::ok();
}

Result<OccupancyMirror> OccupancyMirror::create(const OccupancyMirrorConfig& config) {
  if (Status s = config.validate(); !s) return s;
  Result<occupancy::OccupancyGrid> grid =
      occupancy::OccupancyGrid::create(occupancy::parseGridSpec(config.map).value().options);
  if (!grid) return grid.status();
  return OccupancyMirror(config, std::move(grid).value());
}

Status OccupancyMirror::fail(const Status& s) {
  ++stats_.invalid;
  stats_.last_error = s.message();
  return s;
}

void OccupancyMirror::buffer(const msg::MapDelta& message) {
  if (config_.max_buffered_deltas == 0) return;
  if (buffered_.size() >= config_.max_buffered_deltas) buffered_.pop_front();
  buffered_.push_back(message);
}

void OccupancyMirror::loseSync(const msg::MapDelta* keep) {
  synced_ = false;
  buffered_.clear();
  if (keep != nullptr) buffer(*keep);
}

Status OccupancyMirror::apply(const edt::MapDelta& delta) {
  const grid::Geometry& geo = grid_.geometry();
  for (const edt::ScrollStep& step : delta.scrolls) {
    for (int l = 0; l < geo.numLevels(); ++l) {
      if (step.old_offsets[l] != geo.offset(l))
        return Status::invalid("mirror: a delta's scroll starts elsewhere than the mirror");
    }
    Result<occupancy::ScrollReport> r = grid_.scrollToOffsets(step.new_offsets);
    if (!r) return r.status();
    if (config_.keep_pending) pending_.addScroll(r.value());
  }
  for (const occupancy::CellChange& c : delta.changes) {
    if (Status s = grid_.setValue(c.level, c.cell, c.value); !s) return s;
  }
  if (config_.keep_pending) pending_.addChanges(delta.changes);
  return Status::ok();
}

Status OccupancyMirror::onDelta(const msg::MapDelta& message) {
  Result<edt::MapDelta> d = messages::fromProto(message, grid_.geometry().config());
  if (!d) return fail(d.status());
  const std::uint64_t seq = message.delta_seq();
  if (seq == 0) return fail(Status::invalid("mirror: delta sequence numbers start at 1"));
  if (synced_ && message.mapper_epoch() != epoch_) {  // a restarted mapper: its map starts afresh
    ++stats_.restarts;
    loseSync(nullptr);
  }
  if (!synced_) {
    buffer(message);
    return Status::ok();
  }
  if (seq <= last_seq_) {
    ++stats_.duplicates;
    return Status::ok();
  }
  if (seq != last_seq_ + 1) {
    ++stats_.gaps;
    loseSync(&message);
    return Status::ok();
  }
  if (Status s = apply(d.value()); !s) {
    loseSync(nullptr);  // the mirror no longer matches: resynchronise from a keyframe
    return fail(s);
  }
  last_seq_ = seq;
  observations_due_ = message.scroll_ahead();
  if (!observations_due_) stamp_ns_ = std::max(stamp_ns_, message.header().stamp_ns());
  ++stats_.deltas;
  return Status::ok();
}

Status OccupancyMirror::onKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk) {
  Result<occupancy::GridState> state = messages::fromProto(message, bulk);
  if (!state) return fail(state.status());
  if (synced_ && message.mapper_epoch() == epoch_ && message.delta_seq() <= last_seq_) return Status::ok();
  if (Status s = grid_.importState(state.value()); !s) return fail(s);
  ++stats_.keyframes;
  synced_ = true;
  pending_.clear();
  reloaded_ = true;
  last_seq_ = message.delta_seq();
  observations_due_ = false;  // a keyframe follows a whole image
  epoch_ = message.mapper_epoch();
  stamp_ns_ = message.header().stamp_ns();
  // Replay what arrived meanwhile: deltas after the keyframe's, while they are consecutive.
  std::deque<msg::MapDelta> buffered = std::move(buffered_);
  buffered_.clear();
  for (const msg::MapDelta& d : buffered) {
    if (d.mapper_epoch() != epoch_ || d.delta_seq() <= last_seq_) continue;
    if (Status s = onDelta(d); !s) return s;
  }
  return Status::ok();
}

}  // namespace scrollgrid::services
