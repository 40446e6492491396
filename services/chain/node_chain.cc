#include "chain/node_chain.h"

#include <cmath>

#include "scrollgrid/grid/box.h"

namespace scrollgrid::services {

Status ChainConfig::validate() const {
  if (!(camera_hz > 0.0 && camera_hz <= 1000.0))
    return Status::invalid("chain: camera_hz must be in (0, 1000]");
  if (edt_every < 1 || planner_every < 1)
    return Status::invalid("chain: edt_every and planner_every must be >= 1");
  if (!(timeout_s > 0.0)) return Status::invalid("chain: timeout_s must be positive");
  for (const auto& [link, spec] : faults) {
    if (Status s = spec.validate(); !s)
      return Status::invalid("chain: faults on " + link + ": " + s.message());
  }
  return Status::ok();
}

Result<NodeChain> NodeChain::create(const ChainConfig& config) {
  if (Status s = config.validate(); !s) return s;
  Result<SimNode> sim = SimNode::create(config.sim);
  if (!sim) return sim.status();
  Result<MapperNode> mapper = MapperNode::create(config.mapper);
  if (!mapper) return mapper.status();
  Result<EdtNode> edt = EdtNode::create(config.edt);
  if (!edt) return edt.status();
  Result<PlannerNode> planner = PlannerNode::create(config.planner);
  if (!planner) return planner.status();
  NodeChain chain(config, std::move(sim).value(), std::move(mapper).value(), std::move(edt).value(),
                  std::move(planner).value());
  if (Status s = chain.planner_.onGoal(chain.sim_.goal(0)); !s) return s;
  return chain;
}

template <class M, class Deliver>
void NodeChain::send(const std::string& link, const M& m, Deliver&& deliver) {
  Link& l = links_[link];
  const double t = timeS();
  const bool active = t >= config_.faults_from_s && t < config_.faults_until_s;
  const transport::FaultSpec spec =
      active ? transport::faultSpecFor(config_.faults, link).value_or(transport::FaultSpec{})
             : transport::FaultSpec{};
  if (!l.faults) l.faults.emplace(spec);
  l.faults->setSpec(spec);
  const std::int64_t now_ns = std::llround(t * 1e9);
  transport::Received r;
  r.seq = ++l.seq;
  r.publish_ns = r.receive_ns = now_ns;
  const std::string bytes = m.SerializeAsString();
  r.payload.assign(bytes.begin(), bytes.end());
  for (const transport::Received& out : l.faults->apply({std::move(r)}, now_ns)) {
    M parsed;
    if (!parsed.ParseFromArray(out.payload.data(), static_cast<int>(out.payload.size()))) {
      ++report_.undecodable;
      continue;
    }
    if (Status s = deliver(parsed); !s) ++report_.rejected;
  }
  report_.injected[link] = l.faults->counters();
}

sim::RunOutcome NodeChain::step() {
  const int k = frame_;
  const double t = timeS();
  const sim::RunOutcome outcome = sim_.advanceTo(t);
  if (sim_.goalSeq() != goal_seq_) {  // the next forest (the goal topic is reliable and latched)
    goal_seq_ = sim_.goalSeq();
    if (Status s = planner_.onGoal(sim_.goal(std::llround(t * 1e9))); !s) ++report_.rejected;
  }
  report_.outcome = outcome;
  report_.time_s = t;
  send("odometry", sim_.odometry(), [&](const msg::Odometry& m) { return planner_.onOdometry(m); });
  std::optional<MapperOutput> mapped;
  const bool edt_runs = k % config_.edt_every == 0;
  // A scroll sent ahead reaches the EDT first; on frames where the EDT runs it starts on it at once, as
  // the service does while the mapper integrates (the run is held until the observations are in).
  // Map deltas and keyframes reach the EDT and the planner's occupancy mirror (when it keeps one) alike.
  const auto onDelta = [&](const msg::MapDelta& m) -> Status {
    Status e = edt_.onDelta(m);
    Status p = planner_.onMapDelta(m);
    return !e ? e : p;
  };
  const MapperNode::AheadSink ahead = [&](const msg::MapDelta& d) {
    send("map_delta", d, onDelta);
    if (edt_runs && edt_.awaitingObservations()) (void)edt_.update();  // held: publishes nothing
  };
  send("disparity", sim_.renderDisparity(), [&](const msg::Disparity& m) -> Status {
    Result<MapperOutput> out = mapper_.onDisparity(m, nullptr, ahead);
    if (!out) return out.status();
    mapped = std::move(out).value();
    return Status::ok();
  });
  if (mapped) {
    send("map_delta", mapped->delta, onDelta);
  }
  if (edt_.needsKeyframe()) mapper_.requestKeyframe();
  if (mapped && mapped->keyframe_due) {
    send("map_keyframe", mapper_.keyframe(mapped->delta.header().stamp_ns()),
         [&](const msg::MapKeyframe& m) -> Status {
           Status e = edt_.onKeyframe(m);
           Status p = planner_.onMapKeyframe(m);
           return !e ? e : p;
         });
  }
  // Loss of sync: from the first gap to the keyframe that ends it.
  const bool synced = !edt_.needsKeyframe();
  if (synced && sync_lost_at_s_) {
    report_.resync_s.push_back(t - *sync_lost_at_s_);
    sync_lost_at_s_.reset();
  }
  if (!synced && edt_was_synced_ && !sync_lost_at_s_) sync_lost_at_s_ = t;
  if (!synced && edt_was_synced_) report_.out_of_sync_s += 1.0 / config_.camera_hz;
  edt_was_synced_ = edt_was_synced_ || synced;

  if (edt_runs) {
    if (planner_.needsFullField()) edt_.requestFullField();
    if (std::optional<msg::EdtUpdate> u = edt_.update()) {
      send("edt_update", *u, [&](const msg::EdtUpdate& m) { return planner_.onEdtUpdate(m); });
    }
  }
  if (k % config_.planner_every == 0) {
    const std::uint64_t fallbacks = planner_.stats().fallbacks;
    if (std::optional<msg::Trajectory> tr = planner_.tick()) {
      ++report_.ticks;
      if (planner_.stats().fallbacks > fallbacks) ++report_.fallback_ticks;
      if (planner_.needsFullField()) ++report_.full_field_requests;
      send("trajectory", *tr, [&](const msg::Trajectory& m) { return sim_.onTrajectory(m); });
    }
  }
  ++frame_;
  return outcome;
}

SyncCheck NodeChain::checkSync() const {
  SyncCheck c;
  c.edt_synced = !edt_.needsKeyframe();
  const occupancy::OccupancyGrid& a = edt_.mirror();
  const occupancy::OccupancyGrid& b = mapper_.grid();
  const grid::Geometry& geo = b.geometry();
  for (int l = 0; l < geo.numLevels(); ++l) {
    if (a.geometry().offset(l) != geo.offset(l)) return c;
  }
  edt::EdtOptions opt;
  opt.incremental = false;
  opt.truncation_m = config_.edt.truncation_m;
  Result<edt::MultiresEdt> batch = edt::MultiresEdt::create(geo.config(), opt);
  if (!batch || !batch.value().computeBatch(b)) return c;
  c.state_differences = 0;
  for (int l = 0; l < geo.numLevels(); ++l) {
    grid::forEachCell(grid::windowBox(geo.offset(l), geo.dims()), [&](const grid::Index3& v) {
      if (!geo.isActive(l, v)) return;
      if (a.state(l, v) != b.state(l, v)) ++c.state_differences;
      const double d = edt_.edt().distanceM(l, v);
      c.max_distance_error_m = std::max(c.max_distance_error_m, std::abs(d - batch.value().distanceM(l, v)));
      if (std::abs(planner_.field().distanceM(l, v) - d) > 1e-6) ++c.planner_differences;
    });
  }
  return c;
}

const ChainReport& NodeChain::run() {
  while (step() == sim::RunOutcome::kInProgress && timeS() <= config_.timeout_s) {
  }
  return report_;
}

}  // namespace scrollgrid::services
