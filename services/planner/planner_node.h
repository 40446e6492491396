#pragma once
// The planner service's logic: the latest distance field (a copy of the EDT service's distances), the
// latest odometry and the goal; a replanning tick makes a trajectory message, the spline the controller
// flies from the tick on (planning::controllerUpdate). Any planning::Planner works behind it (ewok,
// guided, safe; a user's own through the same topics). A planner with a safe stop (safe) also needs the
// occupancy, to know which space has been seen free: the node then keeps a mirror of the mapper's grid
// from the map deltas and keyframes the EDT takes too (OccupancyMirror), and hands it to the planner's
// field only while it is in sync.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "mirror/occupancy_mirror.h"
#include "scrollgrid/edt/edt_field.h"
#include "scrollgrid/edt/multires_edt.h"
#include "scrollgrid/messages.pb.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/planning/planner.h"
#include "scrollgrid/planning/reference.h"

namespace scrollgrid::services {

struct PlannerNodeConfig {
  std::string planner = "ewok";  // planning::makePlanner
  std::string map = "multires64x32L3@0.15";
  double max_velocity_m_s = 2.0;  // the vehicle's limit; a goal may ask for less (onGoal)
  bool deterministic = false;     // the guided planner's wall-clock budget binds in a live pipeline
  Status validate() const;
};

struct PlannerNodeStats {
  std::uint64_t fields = 0, odometry = 0, ticks = 0, fallbacks = 0, invalid = 0;
  std::uint64_t patches = 0;          // of the fields, applied as a patch
  std::uint64_t skipped_patches = 0;  // patches without their base (an update was missed, or the EDT
                                      // restarted: another epoch)
  std::uint64_t unsynced_ticks = 0;   // ticks needing the occupancy while the mirror was out of sync
  std::string last_fallback = "none";
  std::string last_error;
};

class PlannerNode {
 public:
  static Result<PlannerNode> create(const PlannerNodeConfig& config);

  // A full field replaces ours; a patch applies when it follows the field we hold (the same edt_epoch,
  // edt_seq - 1), else it is skipped (counted) and the field stays as it was until the next full one:
  // behind() is true then, and the field's stamp ages until the planner's staleness check brakes.
  Status onEdtUpdate(const msg::EdtUpdate& message, const std::vector<std::uint8_t>* bulk = nullptr);
  bool behind() const { return behind_; }
  // No field yet, or behind(): the EDT should send a full field (services/planner/main.cc asks).
  bool needsFullField() const { return edt_seq_ == 0 || behind_; }
  std::uint64_t edtSeq() const { return edt_seq_; }
  std::uint64_t edtEpoch() const { return edt_epoch_; }
  const edt::MultiresEdt& field() const { return *field_; }
  // The occupancy mirror, kept only when the planner has a safe stop (needsOccupancy()); without one,
  // deltas and keyframes are ignored. Invalid ones are refused and counted (OccupancyMirror::onDelta).
  bool needsOccupancy() const { return mirror_ != nullptr; }
  Status onMapDelta(const msg::MapDelta& message);
  Status onMapKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk = nullptr);
  // The mirror is in sync with the mapper (a keyframe imported, no gap since, the same mapper epoch).
  // Ticks while it is not (counted: unsynced_ticks) see nothing as seen free, so a safe planner brakes.
  bool occupancySynced() const { return mirror_ != nullptr && mirror_->synced(); }
  const OccupancyMirror* occupancy() const { return mirror_.get(); }
  Status onOdometry(const msg::Odometry& message);
  // A new reference, and the velocity limit: the goal's max_velocity_m_s, at most the configured one. A
  // goal whose limit the planner refuses is rejected (counted), and the planner keeps the last one.
  Status onGoal(const msg::Goal& message);
  // A replanning tick at the odometry's time; nullopt before odometry and a goal have arrived (a
  // missing or stale field is the planner's business: it brakes).
  std::optional<msg::Trajectory> tick();

  const PlannerNodeStats& stats() const { return stats_; }
  const planning::Planner& planner() const { return *planner_; }

 private:
  PlannerNode(const PlannerNodeConfig& config, std::unique_ptr<planning::Planner> planner,
              std::unique_ptr<edt::MultiresEdt> field, std::unique_ptr<OccupancyMirror> mirror)
      : config_(config),
        planner_(std::move(planner)),
        field_(std::move(field)),
        mirror_(std::move(mirror)),
        view_(*field_) {}
  Status fail(const Status& s);

  PlannerNodeConfig config_;
  std::unique_ptr<planning::Planner> planner_;
  std::unique_ptr<edt::MultiresEdt> field_;  // distances only (importState); stable for view_
  std::unique_ptr<OccupancyMirror> mirror_;  // null unless the planner has a safe stop
  edt::EdtField view_;
  std::optional<messages::OdometryData> odometry_;  // the latest, decoded
  std::int64_t field_stamp_ns_ = 0;                 // of the newest image the field reflects
  std::uint64_t edt_seq_ = 0;                       // of the update the field is at (0: none yet)
  std::uint64_t edt_epoch_ = 0;                     // of the EDT process that sent it
  bool behind_ = false;
  std::optional<planning::LineReference> reference_;
  std::uint64_t seq_ = 0;
  PlannerNodeStats stats_;
};

}  // namespace scrollgrid::services
