#include "planner_node.h"

#include <algorithm>

#include "scrollgrid/messages/codec.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/planning/committed_trajectory.h"
#include "scrollgrid/planning/planner_factory.h"

namespace scrollgrid::services {

Status PlannerNodeConfig::validate() const {
  if (Result<occupancy::GridSpec> s = occupancy::parseGridSpec(map); !s) return s.status();
  if (!(max_velocity_m_s > 0.0) || max_velocity_m_s > 20.0)
    return Status::invalid("planner: max velocity in (0, 20] m/s");
  return Status::ok();
}

Result<PlannerNode> PlannerNode::create(const PlannerNodeConfig& config) {
  if (Status s = config.validate(); !s) return s;
  Result<std::unique_ptr<planning::Planner>> p =
      planning::makePlanner(config.planner, config.max_velocity_m_s, config.deterministic);
  if (!p) return p.status();
  edt::EdtOptions opt;
  opt.incremental = false;
  Result<edt::MultiresEdt> field =
      edt::MultiresEdt::create(occupancy::parseGridSpec(config.map).value().options.grid, opt);
  if (!field) return field.status();
  // The safe stop asks the field what has been seen free: only the occupancy knows.
  const auto* rh = dynamic_cast<const planning::RecedingHorizonPlanner*>(p.value().get());
  std::unique_ptr<OccupancyMirror> mirror;
  if (rh != nullptr && rh->options().safe_stop) {
    OccupancyMirrorConfig mc;
    mc.map = config.map;
    Result<OccupancyMirror> m = OccupancyMirror::create(mc);
    if (!m) return m.status();
    mirror = std::make_unique<OccupancyMirror>(std::move(m).value());
  }
  return PlannerNode(config, std::move(p).value(),
                     std::make_unique<edt::MultiresEdt>(std::move(field).value()), std::move(mirror));
}

Status PlannerNode::fail(const Status& s) {
  ++stats_.invalid;
  stats_.last_error = s.message();
  return s;
}

Status PlannerNode::onEdtUpdate(const msg::EdtUpdate& message, const std::vector<std::uint8_t>* bulk) {
  Result<messages::EdtFrame> f = messages::fromProto(message, bulk);
  if (!f) return fail(f.status());
  if (f.value().state.truncation_m != field_->truncationM()) {
    return fail(Status::invalid("planner: the field's truncation differs from ours"));
  }
  if (f.value().patch) {
    // Only onto the field it was made from: an EDT that restarted numbers its updates from 1 again, and
    // its first patches do not apply to the previous instance's field.
    if (edt_seq_ == 0 || message.edt_epoch() != edt_epoch_ || message.edt_seq() != edt_seq_ + 1) {
      ++stats_.skipped_patches;
      behind_ = true;
      return Status::ok();
    }
    if (Status s = field_->importPatch(f.value().state.offsets, f.value().mask, f.value().state.distances_m);
        !s)
      return fail(s);
    ++stats_.patches;
  } else if (Status s = field_->importState(f.value().state); !s) {
    return fail(s);
  }
  edt_seq_ = message.edt_seq();
  edt_epoch_ = message.edt_epoch();
  behind_ = false;
  view_.setStampS(messages::toS(message.header().stamp_ns()));
  field_stamp_ns_ = message.header().stamp_ns();
  ++stats_.fields;
  return Status::ok();
}

Status PlannerNode::onMapDelta(const msg::MapDelta& message) {
  if (mirror_ == nullptr) return Status::ok();
  if (Status s = mirror_->onDelta(message); !s) return fail(s);
  return Status::ok();
}

Status PlannerNode::onMapKeyframe(const msg::MapKeyframe& message, const std::vector<std::uint8_t>* bulk) {
  if (mirror_ == nullptr) return Status::ok();
  if (Status s = mirror_->onKeyframe(message, bulk); !s) return fail(s);
  return Status::ok();
}

Status PlannerNode::onOdometry(const msg::Odometry& message) {
  Result<messages::OdometryData> o = messages::fromProto(message);
  if (!o) return fail(o.status());
  if (odometry_ && o.value().time_s < odometry_->time_s) {
    return fail(Status::invalid("planner: odometry older than the last one"));
  }
  odometry_ = o.value();
  ++stats_.odometry;
  return Status::ok();
}

Status PlannerNode::onGoal(const msg::Goal& message) {
  Result<messages::GoalData> g = messages::fromProto(message);
  if (!g) return fail(g.status());
  Result<planning::LineReference> r = planning::LineReference::create(
      g.value().start_m, g.value().goal_m, g.value().speed_m_s, g.value().start_time_s);
  if (!r) return fail(r.status());
  const double limit = std::min(g.value().max_velocity_m_s, config_.max_velocity_m_s);
  if (Status s = planner_->setMaxVelocity(limit); !s) return fail(s);
  reference_ = r.value();
  return Status::ok();
}

std::optional<msg::Trajectory> PlannerNode::tick() {
  if (!odometry_ || !reference_) return std::nullopt;
  const planning::VehicleState state{odometry_->time_s, odometry_->position_m, odometry_->velocity_m_s};
  if (mirror_ != nullptr) {
    view_.setOccupancy(mirror_->synced() ? &mirror_->grid() : nullptr);
    if (!mirror_->synced()) ++stats_.unsynced_ticks;
  }
  Result<planning::TickReport> r = planner_->tick(state, view_, *reference_);
  if (!r) {
    (void)fail(r.status());
    return std::nullopt;
  }
  const planning::TickReport& rep = r.value();
  ++stats_.ticks;
  stats_.fallbacks += rep.braking() ? 1 : 0;
  stats_.last_fallback = planning::fallbackReasonName(rep.fallback);
  const planning::UniformBspline flown = planning::controllerUpdate(rep);
  messages::TrajectoryUpdate t;
  t.planner = std::string(planner_->name());
  t.order = flown.order();
  t.dt_s = flown.dtS();
  t.start_time_s = flown.startTimeS();
  t.control_points_m = flown.controlPoints();
  t.reset = rep.reset;
  t.fallback = stats_.last_fallback;
  t.planned_clearance_m = rep.planned_min_clearance_m;
  t.look_at_m = rep.look_at_m;
  msg::Trajectory out;
  // Stamped with the newest image the field reflects, so the end-to-end latency can be measured.
  messages::fillHeader(out.mutable_header(), field_stamp_ns_, ++seq_, "world", "planner");
  messages::toProto(t, &out);
  return out;
}

}  // namespace scrollgrid::services
