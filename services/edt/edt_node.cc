#include "edt_node.h"

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/occupancy/grid_specs.h"

namespace scrollgrid::services {

Status EdtNodeConfig::validate() const {
  if (Result<occupancy::GridSpec> s = occupancy::parseGridSpec(map); !s) return s.status();
  if (!(truncation_m > 0.0) || truncation_m > 100.0)
    return Status::invalid("edt: truncation must be in (0, 100] m");
  if (threads < 1 || threads > 64) return Status::invalid("edt: threads must be 1 to 64");
  if (max_buffered_deltas > 100000) return Status::invalid("edt: max_buffered_deltas must be at most 100000");
  if (full_every < 0 || full_every > 100000)
    return Status::invalid("edt: full_every must be in [0, 100000] (0: only on request)");
  return Status::ok();
}

Result<EdtNode> EdtNode::create(const EdtNodeConfig& config) {
  if (Status s = config.validate(); !s) return s;
  const occupancy::GridSpec spec = occupancy::parseGridSpec(config.map).value();
  Result<occupancy::OccupancyGrid> mirror = occupancy::OccupancyGrid::create(spec.options);
  if (!mirror) return mirror.status();
  edt::EdtOptions opt;
  opt.truncation_m = config.truncation_m;
  opt.threads = config.threads;
  Result<edt::MultiresEdt> e = edt::MultiresEdt::create(spec.options.grid, opt);
  if (!e) return e.status();
  return EdtNode(config, std::move(mirror).value(), std::move(e).value());
}

Status EdtNode::fail(const Status& s) {
  ++stats_.invalid;
  stats_.last_error = s.message();
  return s;
}

Status EdtNode::apply(const edt::MapDelta& delta) {
  const grid::Geometry& geo = mirror_.geometry();
  for (const edt::ScrollStep& step : delta.scrolls) {
    for (int l = 0; l < geo.numLevels(); ++l) {
      if (step.old_offsets[l] != geo.offset(l))
        return Status::invalid("edt: a delta's scroll starts elsewhere than the mirror");
    }
    Result<occupancy::ScrollReport> r = mirror_.scrollToOffsets(step.new_offsets);
    if (!r) return r.status();
    pending_.addScroll(r.value());
  }
  for (const occupancy::CellChange& c : delta.changes) {
    if (Status s = mirror_.setValue(c.level, c.cell, c.value); !s) return s;
  }
  pending_.addChanges(delta.changes);
  return Status::ok();
}

Status EdtNode::onDelta(const msg::MapDelta& message) {
  Result<edt::MapDelta> d = messages::fromProto(message, mirror_.geometry().config());
  if (!d) return fail(d.status());
  const std::uint64_t seq = message.delta_seq();
  if (seq == 0) return fail(Status::invalid("edt: delta sequence numbers start at 1"));
  if (synced_ && message.mapper_epoch() != epoch_) {  // a restarted mapper: its map starts afresh
    ++stats_.restarts;
    synced_ = false;
    buffered_.clear();
  }
  if (!synced_) {
    if (buffered_.size() >= config_.max_buffered_deltas) buffered_.pop_front();
    buffered_.push_back(message);
    return Status::ok();
  }
  if (seq <= last_seq_) {
    ++stats_.duplicates;
    return Status::ok();
  }
  if (seq != last_seq_ + 1) {
    ++stats_.gaps;
    synced_ = false;
    buffered_.clear();
    buffered_.push_back(message);
    return Status::ok();
  }
  if (Status s = apply(d.value()); !s) {
    synced_ = false;  // the mirror no longer matches: resynchronise from a keyframe
    buffered_.clear();
    return fail(s);
  }
  last_seq_ = seq;
  observations_due_ = message.scroll_ahead();
  if (!observations_due_) stamp_ns_ = std::max(stamp_ns_, message.header().stamp_ns());
  ++stats_.deltas;
  return Status::ok();
}

Status EdtNode::onKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk) {
  Result<occupancy::GridState> state = messages::fromProto(message, bulk);
  if (!state) return fail(state.status());
  if (synced_ && message.mapper_epoch() == epoch_ && message.delta_seq() <= last_seq_) return Status::ok();
  if (Status s = mirror_.importState(state.value()); !s) return fail(s);
  ++stats_.keyframes;
  synced_ = true;
  batch_next_ = true;
  pending_.clear();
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

std::optional<msg::EdtUpdate> EdtNode::update() {
  if (!synced_) return std::nullopt;
  const bool run = batch_next_ || !pending_.empty();
  // Without new deltas, held runs go out once their image's observations are in (which changed nothing).
  if (!run && !(held_ && !observations_due_)) return std::nullopt;
  edt::ChangeMask mask;
  if (!run) {
    mask = std::move(*held_);
    held_.reset();
  } else if (batch_next_ || !edt_.initialised()) {
    if (Status s = edt_.computeBatch(mirror_); !s) {
      (void)fail(s);
      return std::nullopt;
    }
    mask.full = true;
    ++stats_.batches;
  } else {
    Result<edt::ChangeMask> m = edt_.update(mirror_, pending_);
    if (!m) {
      (void)fail(m.status());
      return std::nullopt;
    }
    mask = std::move(m).value();
    if (mask.full) ++stats_.batches;
  }
  const grid::Geometry& geo = mirror_.geometry();
  if (run) {
    batch_next_ = false;
    stats_.last_scrolls = pending_.scrolls.size();
    stats_.last_changes = pending_.changes.size();
    stats_.last_blocks = mask.full ? mirror_.geometry().cellsPerLevel() : mask.changedBlocks();
    stats_.last_edt = edt_.lastStats();
    pending_.clear();
    ++stats_.updates;
    mask.coarsest_level = geo.numLevels() - 1;
    mask.dims_cells = geo.dims();
    mask.coarse_offset = geo.offset(geo.numLevels() - 1);
    if (mask.blocks.size() != static_cast<std::size_t>(geo.dims().prod())) {
      mask.blocks.assign(static_cast<std::size_t>(geo.dims().prod()), 1);  // a full mask flags everything
    }
  }
  if (held_) mask.merge(*held_);
  held_.reset();
  if (observations_due_) {  // a scroll sent ahead: publish once the image's observations are in
    held_ = std::move(mask);
    ++stats_.held;
    return std::nullopt;
  }
  ++stats_.published;
  messages::EdtFrame frame;
  const bool periodic =
      config_.full_every > 0 && (stats_.published - 1) % static_cast<std::uint64_t>(config_.full_every) == 0;
  frame.patch = !mask.full && !full_next_ && !periodic;
  full_next_ = false;
  if (frame.patch) {
    frame.state.config = geo.config();
    frame.state.offsets = geo.offsets();
    frame.state.truncation_m = edt_.truncationM();
    frame.state.distances_m = edt_.exportPatch(mask);
    ++stats_.patches;
    stats_.patch_cells += frame.state.distances_m.size();
  } else {
    frame.state = edt_.exportState();
  }
  frame.mask = std::move(mask);
  msg::EdtUpdate out;
  messages::fillHeader(out.mutable_header(), stamp_ns_, stats_.published, "world", "edt");
  out.set_edt_seq(stats_.published);
  out.set_edt_epoch(config_.epoch);
  messages::toProto(frame, &out);
  return out;
}

}  // namespace scrollgrid::services
