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
  OccupancyMirrorConfig mc;
  mc.map = config.map;
  mc.max_buffered_deltas = config.max_buffered_deltas;
  mc.keep_pending = true;
  Result<OccupancyMirror> mirror = OccupancyMirror::create(mc);
  if (!mirror) return mirror.status();
  edt::EdtOptions opt;
  opt.truncation_m = config.truncation_m;
  opt.threads = config.threads;
  Result<edt::MultiresEdt> e = edt::MultiresEdt::create(mirror.value().grid().geometry().config(), opt);
  if (!e) return e.status();
  return EdtNode(config, std::move(mirror).value(), std::move(e).value());
}

Status EdtNode::fail(const Status& s) {
  ++stats_.invalid;
  stats_.last_error = s.message();
  return s;
}

Status EdtNode::onDelta(const msg::MapDelta& message) {
  if (Status s = mirror_.onDelta(message); !s) return fail(s);
  return Status::ok();
}

Status EdtNode::onKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk) {
  if (Status s = mirror_.onKeyframe(message, bulk); !s) return fail(s);
  return Status::ok();
}

std::optional<msg::EdtUpdate> EdtNode::update() {
  if (mirror_.needsKeyframe()) return std::nullopt;
  if (mirror_.reloaded()) batch_next_ = true;
  const edt::MapDelta& pending = mirror_.pending();
  const bool observations_due = mirror_.awaitingObservations();
  const occupancy::OccupancyGrid& grid = mirror_.grid();
  const bool run = batch_next_ || !pending.empty();
  // Without new deltas, held runs go out once their image's observations are in (which changed nothing).
  if (!run && !(held_ && !observations_due)) return std::nullopt;
  edt::ChangeMask mask;
  if (!run) {
    mask = std::move(*held_);
    held_.reset();
  } else if (batch_next_ || !edt_.initialised()) {
    if (Status s = edt_.computeBatch(grid); !s) {
      (void)fail(s);
      return std::nullopt;
    }
    mask.full = true;
    ++stats_.batches;
  } else {
    Result<edt::ChangeMask> m = edt_.update(grid, pending);
    if (!m) {
      (void)fail(m.status());
      return std::nullopt;
    }
    mask = std::move(m).value();
    if (mask.full) ++stats_.batches;
  }
  const grid::Geometry& geo = grid.geometry();
  if (run) {
    batch_next_ = false;
    stats_.last_scrolls = pending.scrolls.size();
    stats_.last_changes = pending.changes.size();
    stats_.last_blocks = mask.full ? geo.cellsPerLevel() : mask.changedBlocks();
    stats_.last_edt = edt_.lastStats();
    mirror_.clearPending();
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
  if (observations_due) {  // a scroll sent ahead: publish once the image's observations are in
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
  messages::fillHeader(out.mutable_header(), mirror_.stampNs(), stats_.published, "world", "edt");
  out.set_edt_seq(stats_.published);
  out.set_edt_epoch(config_.epoch);
  messages::toProto(frame, &out);
  return out;
}

}  // namespace scrollgrid::services
