#pragma once
// The distance-transform service's logic: a mirror of the mapper's occupancy kept from map deltas and
// keyframes, and the truncated incremental EDT run on it at the service's own rate, coalescing the deltas
// received since the last run. A gap in the delta sequence (or a delta that does not fit the mirror)
// stops applying deltas until a keyframe arrives; deltas after the keyframe's are buffered and replayed,
// so the mirror's cell states equal the mapper's again and the distances equal a batch EDT of the
// mapper's grid (tests/services/pipeline_test.cc). A scroll the mapper sent ahead of its image's
// observations (msg::MapDelta::scroll_ahead) can be run at once; that update is held, not published,
// and its change mask goes out merged into the next one, which reflects the image.

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/occupancy/occupancy_grid.h"

namespace scrollgrid::services {

struct EdtNodeConfig {
  std::string map = "multires64x32L3@0.15";
  double truncation_m = 1.0;
  int threads = 1;  // threads sharing each EDT pass (edt::EdtOptions::threads)
  std::size_t max_buffered_deltas =
      400;  // while waiting for a keyframe (10-20 s at 20 Hz: 1-2 deltas an image)
  // Updates carry only the distances of the changed blocks (a patch); all distances after a full
  // recompute and when a consumer asks (requestFullField: it joined or missed an update); with
  // full_every > 0 also every full_every-th update (a full field costs about 10 ms more than a patch).
  int full_every = 0;
  // Identifies this EDT's run (the service sets its start time), sent in every update (edt_epoch): the
  // planner applies a patch only to a field of the same run, whose edt_seq starts again at 1.
  std::uint64_t epoch = 1;
  Status validate() const;
};

struct EdtNodeStats {
  std::uint64_t deltas = 0;       // applied to the mirror
  std::uint64_t invalid = 0;      // rejected messages
  std::uint64_t gaps = 0;         // sequence gaps noticed (deltas lost)
  std::uint64_t restarts = 0;     // a new mapper epoch (the mapper restarted)
  std::uint64_t duplicates = 0;   // deltas at or before the last applied one, ignored
  std::uint64_t keyframes = 0;    // keyframes imported
  std::uint64_t updates = 0;      // EDT runs
  std::uint64_t held = 0;         // of which on a scroll sent ahead, not published on their own
  std::uint64_t published = 0;    // updates published (their edt_seq)
  std::uint64_t batches = 0;      // of which full recomputes
  std::uint64_t patches = 0;      // updates published as a patch
  std::uint64_t patch_cells = 0;  // distances in those patches
  // The last update: what it consumed and did (for the slow-update log).
  std::size_t last_scrolls = 0, last_changes = 0, last_blocks = 0;
  edt::UpdateStats last_edt;
  std::string last_error;
};

class EdtNode {
 public:
  static Result<EdtNode> create(const EdtNodeConfig& config);

  // A map delta. Errors (counted) for invalid messages; a gap is not an error, it makes needsKeyframe().
  Status onDelta(const msg::MapDelta& message);
  Status onKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk = nullptr);
  // True until the first keyframe and after a gap, until the next keyframe.
  bool needsKeyframe() const { return !synced_; }
  // The next update carries all distances.
  void requestFullField() { full_next_ = true; }
  std::uint64_t lastDeltaSeq() const { return last_seq_; }

  // Runs the EDT on the deltas applied since the last run; nullopt when out of sync, nothing changed, or
  // the last delta was a scroll sent ahead (the run is held: awaitingObservations()). The update holds a
  // patch or all distances (EdtNodeConfig::full_every), and the changes of the held runs before it.
  std::optional<msg::EdtUpdate> update();
  // The last delta applied was a scroll sent ahead: the image's observations are still to come.
  bool awaitingObservations() const { return synced_ && observations_due_; }

  const occupancy::OccupancyGrid& mirror() const { return mirror_; }
  const edt::MultiresEdt& edt() const { return edt_; }
  const EdtNodeStats& stats() const { return stats_; }

 private:
  EdtNode(const EdtNodeConfig& config, occupancy::OccupancyGrid mirror, edt::MultiresEdt edt)
      : config_(config), mirror_(std::move(mirror)), edt_(std::move(edt)) {}
  // Applies a decoded delta to the mirror; an error means the mirror no longer matches the mapper.
  Status apply(const edt::MapDelta& delta);
  Status fail(const Status& s);

  EdtNodeConfig config_;
  occupancy::OccupancyGrid mirror_;
  edt::MultiresEdt edt_;
  EdtNodeStats stats_;
  bool synced_ = false;
  bool batch_next_ = true;  // the next run recomputes everything (first run, after a keyframe)
  bool full_next_ = false;  // the next update carries all distances
  std::uint64_t last_seq_ = 0;
  std::uint64_t epoch_ = 0;              // of the mapper the mirror follows
  std::int64_t stamp_ns_ = 0;            // newest data the mirror reflects
  edt::MapDelta pending_;                // applied to the mirror, not yet to the EDT
  bool observations_due_ = false;        // the last delta applied was sent ahead of its observations
  std::optional<edt::ChangeMask> held_;  // changes of held runs, not yet published
  std::deque<msg::MapDelta> buffered_;   // received while waiting for a keyframe
};

}  // namespace scrollgrid::services
