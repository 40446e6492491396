#pragma once
// A mirror of the mapper's occupancy kept from its map deltas and keyframes: the one implementation the
// EDT service (its input) and the planner service (the safe stop's seen-free space) share. Deltas apply in
// sequence; a gap (lost deltas), a delta that does not fit the mirror or a new mapper epoch (a restarted
// mapper) takes it out of sync until a keyframe arrives. Deltas received meanwhile are buffered and those
// after the keyframe's replayed, so that the mirror's cell states equal the mapper's again.

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "scrollgrid/base/status.h"
#include "scrollgrid/edt/map_delta.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::services {

struct OccupancyMirrorConfig {
  std::string map = "multires64x32L3@0.15";  // occupancy::parseGridSpec, the mapper's
  std::size_t max_buffered_deltas = 400;     // while waiting for a keyframe (10-20 s at 20 Hz)
  // Collect what was applied (pending()) for a consumer that updates from it (the EDT); off, nothing is
  // collected.
  bool keep_pending = false;
  Status validate() const;
};

struct MirrorStats {
  std::uint64_t deltas = 0;      // applied
  std::uint64_t invalid = 0;     // rejected messages
  std::uint64_t gaps = 0;        // sequence gaps noticed (deltas lost)
  std::uint64_t restarts = 0;    // a new mapper epoch (the mapper restarted)
  std::uint64_t duplicates = 0;  // deltas at or before the last applied one, ignored
  std::uint64_t keyframes = 0;   // keyframes imported
  std::string last_error;
};

class OccupancyMirror {
 public:
  static Result<OccupancyMirror> create(const OccupancyMirrorConfig& config);

  // A map delta. Errors (counted) for invalid messages and for a delta that does not fit the mirror (which
  // then waits for a keyframe); a gap is not an error, it makes needsKeyframe().
  Status onDelta(const msg::MapDelta& message);
  // A keyframe (its cells inline or in bulk). Ignored when in sync and not newer than the mirror.
  Status onKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk = nullptr);
  // True until the first keyframe and after a gap or a mapper restart, until the next keyframe.
  bool needsKeyframe() const { return !synced_; }
  bool synced() const { return synced_; }
  std::uint64_t lastDeltaSeq() const { return last_seq_; }
  std::uint64_t epoch() const { return epoch_; }      // of the mapper the mirror follows (0: none yet)
  std::int64_t stampNs() const { return stamp_ns_; }  // of the newest image the mirror reflects
  // The last delta applied was a scroll sent ahead (msg::MapDelta::scroll_ahead): its image's
  // observations are still to come.
  bool awaitingObservations() const { return synced_ && observations_due_; }

  // keep_pending: the scrolls and changes applied since clearPending(), coalesced, and whether a keyframe
  // replaced the whole grid meanwhile (pending() then holds only what came after it).
  const edt::MapDelta& pending() const { return pending_; }
  bool reloaded() const { return reloaded_; }
  void clearPending() {
    pending_.clear();
    reloaded_ = false;
  }

  const occupancy::OccupancyGrid& grid() const { return grid_; }
  const MirrorStats& stats() const { return stats_; }

 private:
  OccupancyMirror(const OccupancyMirrorConfig& config, occupancy::OccupancyGrid grid)
      : config_(config), grid_(std::move(grid)) {}
  // Applies a decoded delta; an error means the mirror no longer matches the mapper.
  Status apply(const edt::MapDelta& delta);
  Status fail(const Status& s);
  void buffer(const msg::MapDelta& message);  // the oldest goes when max_buffered_deltas are held
  void loseSync(const msg::MapDelta* keep);   // waits for a keyframe, keeping only *keep (if any)

  OccupancyMirrorConfig config_;
  occupancy::OccupancyGrid grid_;
  MirrorStats stats_;
  bool synced_ = false;
  std::uint64_t last_seq_ = 0;
  std::uint64_t epoch_ = 0;
  std::int64_t stamp_ns_ = 0;
  bool observations_due_ = false;
  edt::MapDelta pending_;
  bool reloaded_ = false;
  std::deque<msg::MapDelta> buffered_;  // received while waiting for a keyframe
};

}  // namespace scrollgrid::services
