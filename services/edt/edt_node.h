#pragma once
// The distance-transform service's logic: a mirror of the mapper's occupancy kept from map deltas and
// keyframes (OccupancyMirror, services/mirror), and the truncated incremental EDT run on it at the
// service's own rate, coalescing the deltas received since the last run. After a gap in the delta
// sequence (or a delta that does not fit the mirror) the EDT waits for the mirror's resynchronisation from
// a keyframe, so the mirror's cell states equal the mapper's again and the distances equal a batch EDT of
// the mapper's grid (tests/services/pipeline_test.cc). A scroll the mapper sent ahead of its image's
// observations (msg::MapDelta::scroll_ahead) can be run at once; that update is held, not published,
// and its change mask goes out merged into the next one, which reflects the image.

#include <cstdint>
#include <optional>
#include <string>

#include "mirror/occupancy_mirror.h"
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

// The mirror's own (deltas, gaps, restarts, keyframes...) are OccupancyMirror::stats().
struct EdtNodeStats {
  std::uint64_t invalid = 0;      // rejected messages (the mirror's) and failed EDT runs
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
  bool needsKeyframe() const { return mirror_.needsKeyframe(); }
  // The next update carries all distances.
  void requestFullField() { full_next_ = true; }
  std::uint64_t lastDeltaSeq() const { return mirror_.lastDeltaSeq(); }

  // Runs the EDT on the deltas applied since the last run; nullopt when out of sync, nothing changed, or
  // the last delta was a scroll sent ahead (the run is held: awaitingObservations()). The update holds a
  // patch or all distances (EdtNodeConfig::full_every), and the changes of the held runs before it.
  std::optional<msg::EdtUpdate> update();
  // The last delta applied was a scroll sent ahead: the image's observations are still to come.
  bool awaitingObservations() const { return mirror_.awaitingObservations(); }

  const occupancy::OccupancyGrid& mirror() const { return mirror_.grid(); }
  const MirrorStats& mirrorStats() const { return mirror_.stats(); }
  const edt::MultiresEdt& edt() const { return edt_; }
  const EdtNodeStats& stats() const { return stats_; }

 private:
  EdtNode(const EdtNodeConfig& config, OccupancyMirror mirror, edt::MultiresEdt edt)
      : config_(config), mirror_(std::move(mirror)), edt_(std::move(edt)) {}
  Status fail(const Status& s);

  EdtNodeConfig config_;
  OccupancyMirror mirror_;  // keeps what it applied (pending()) until the EDT has run on it
  edt::MultiresEdt edt_;
  EdtNodeStats stats_;
  bool batch_next_ = true;  // the next run recomputes everything (first run; after a keyframe: reloaded())
  bool full_next_ = false;  // the next update carries all distances
  std::optional<edt::ChangeMask> held_;  // changes of held runs, not yet published
};

}  // namespace scrollgrid::services
