// scrollgrid_planner: EDT updates, odometry and the goal in, trajectories out at the replanning rate
// (planner_node.h). Any planner of planning::makePlanner; a user's own process can replace this one on the
// same topics (docs/MESSAGES.md). The safe planner also takes the mapper's deltas and keyframes for its
// occupancy mirror; it asks for no keyframe itself (the mapper's periodic ones, and those the EDT asks
// for, resynchronise it).

#include <algorithm>
#include <chrono>

#include "planner_node.h"
#include "runtime/runtime.h"
#include "scrollgrid/messages/codec.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid planner: receding-horizon B-spline trajectory optimisation"};
  CommonOptions common;
  addCommonOptions(app, &common);
  PlannerNodeConfig config;
  double rate_hz = 2.0;
  bool on_field = false;
  app.add_option("--planner", config.planner, "ewok | guided | safe");
  app.add_option("--map", config.map, "Map spec of the EDT service (key[@cell_m])");
  app.add_option("--velocity", config.max_velocity_m_s,
                 "The vehicle's velocity limit (m/s); a goal may ask for less");
  app.add_option("--rate", rate_hz, "Replanning ticks per second")->check(CLI::Range(0.1, 50.0));
  app.add_flag("--on-field", on_field, "Also tick as soon as a new distance field arrives");
  CLI11_PARSE(app, argc, argv);
  Result<ConfigSection> cfg = ConfigSection::load(app, "planner", common);
  if (!cfg) return spdlog::error("{}", cfg.status().message()), 2;
  cfg.value()
      .read("planner", &config.planner, "--planner")
      .read("map", &config.map, "--map")
      .read("max_velocity_m_s", &config.max_velocity_m_s, "--velocity")
      .read("rate_hz", &rate_hz, "--rate")
      .read("tick_on_field", &on_field, "--on-field");
  if (!cfg.value().status()) return spdlog::error("{}", cfg.value().status().message()), 2;
  Result<PlannerNode> node = PlannerNode::create(config);
  if (!node) return spdlog::error("{}", node.status().message()), 2;
  Result<std::unique_ptr<Bus>> bus = Bus::create("planner", common);
  if (!bus) return spdlog::error("{}", bus.status().message()), 1;
  Bus& b = *bus.value();
  auto fields = b.reader(topics::kEdtUpdate, transport::Qos::kReliable);
  auto odometry = b.reader(topics::kOdometry, transport::Qos::kSensor);
  auto goals = b.reader(topics::kGoal, transport::Qos::kLatched);
  auto trajectories =
      transport::Writer::create(b.participant(), topics::kTrajectory, transport::Qos::kReliable).value();
  auto field_requests =
      transport::Writer::create(b.participant(), topics::kFieldRequest, transport::Qos::kReliable).value();
  // Only a planner that needs the occupancy subscribes to the map (the others would copy it for nothing).
  std::optional<transport::Reader> deltas, keyframes;
  if (node.value().needsOccupancy()) {
    deltas.emplace(b.reader(topics::kMapDelta, transport::Qos::kReliable));
    keyframes.emplace(b.reader(topics::kMapKeyframe, transport::Qos::kReliable));
  }
  installSignalHandlers();
  spdlog::info("planner up: {} at {} Hz{}, map {}, at most {} m/s, domain {}", config.planner, rate_hz,
               on_field ? " and on every new field" : "", config.map, config.max_velocity_m_s, common.domain);

  Health health;
  std::uint64_t field_seq = 0, odom_seq = 0, goal_seq = 0, delta_seq = 0, keyframe_seq = 0;
  bool occupancy_synced = false;  // as last logged
  const auto started = std::chrono::steady_clock::now();
  auto last_health = started, last_tick = started - std::chrono::seconds(10), last_request = last_tick;
  std::uint64_t request_seq = 0;
  std::vector<std::uint8_t> bulk;
  double plan_ms_sum = 0.0;
  int ticks = 0;
  const auto period = std::chrono::duration<double>(1.0 / rate_hz);
  while (!stopRequested()) {
    fields.wait(10);  // wakes as soon as a field arrives
    bool new_field = false;
    for (const msg::Goal& g : takeMessages<msg::Goal>(goals, &health, &goal_seq)) {
      if (Status s = node.value().onGoal(g); !s) {
        spdlog::warn("dropped a goal: {}", s.message());
      } else {
        spdlog::info("goal ({:.1f}, {:.1f}, {:.1f}) at most {} m/s", g.goal_m().x(), g.goal_m().y(),
                     g.goal_m().z(), std::min(g.max_velocity_m_s(), config.max_velocity_m_s));
      }
    }
    for (const msg::Odometry& o : takeMessages<msg::Odometry>(odometry, &health, &odom_seq)) {
      if (Status s = node.value().onOdometry(o); !s) spdlog::warn("dropped odometry: {}", s.message());
    }
    for (const msg::EdtUpdate& u : takeMessages<msg::EdtUpdate>(fields, &health, &field_seq)) {
      const std::vector<std::uint8_t>* payload = nullptr;
      if (!b.payloadOf(u, &bulk, &health, "an EDT update", &payload)) continue;
      const bool was_behind = node.value().behind();
      if (Status s = node.value().onEdtUpdate(u, payload); !s) {
        spdlog::warn("dropped an EDT update: {}", s.message());
      } else if (node.value().behind()) {
        if (!was_behind)
          spdlog::warn("missed an EDT update before {}: waiting for a full field", u.edt_seq());
      } else {
        new_field = true;
        if (was_behind) spdlog::info("full field {}: up to date again", u.edt_seq());
      }
    }
    if (keyframes) {  // keyframes first: one replays the deltas buffered while out of sync
      for (const msg::MapKeyframe& k : takeMessages<msg::MapKeyframe>(*keyframes, &health, &keyframe_seq)) {
        if (node.value().occupancySynced()) continue;
        const std::vector<std::uint8_t>* cells = nullptr;
        if (!b.payloadOf(k, &bulk, &health, "a map keyframe", &cells)) continue;
        if (Status s = node.value().onMapKeyframe(k, cells); !s)
          spdlog::warn("dropped a map keyframe: {}", s.message());
      }
      for (const msg::MapDelta& d : takeMessages<msg::MapDelta>(*deltas, &health, &delta_seq)) {
        if (Status s = node.value().onMapDelta(d); !s) spdlog::warn("dropped a map delta: {}", s.message());
      }
      if (node.value().occupancySynced() != occupancy_synced) {
        occupancy_synced = node.value().occupancySynced();
        if (occupancy_synced) {
          spdlog::info("occupancy mirror in sync at delta {}", node.value().occupancy()->lastDeltaSeq());
        } else {
          spdlog::warn(
              "occupancy mirror out of sync after delta {}: nothing counts as seen free until a keyframe",
              node.value().occupancy()->lastDeltaSeq());
        }
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (node.value().needsFullField() && now - last_request >= std::chrono::milliseconds(500)) {
      last_request = now;
      msg::KeyframeRequest r;
      messages::fillHeader(r.mutable_header(), transport::nowNs(), ++request_seq, "world", "planner");
      r.set_last_delta_seq(node.value().edtSeq());
      r.set_reason(node.value().behind() ? "missed an update" : "start");
      b.publish(field_requests, r);
    }
    if (now - last_tick >= period || (on_field && new_field)) {
      last_tick = now;
      const auto t0 = std::chrono::steady_clock::now();
      if (std::optional<msg::Trajectory> t = node.value().tick()) {
        const double ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        plan_ms_sum += ms;
        health.latency_ms["plan_tick"].add(ms);
        if (ms > 5.0) {
          spdlog::debug("slow tick: {:.1f} ms, field of image {:.2f} s", ms,
                        messages::toS(t->header().stamp_ns()));
        }
        ++ticks;
        b.publish(trajectories, *t);
        if (t->fallback() != "none") spdlog::info("tick {}: braking ({})", ticks, t->fallback());
      }
    }
    if (now - last_health >= std::chrono::seconds(1)) {
      last_health = now;
      const PlannerNodeStats& s = node.value().stats();
      health.stats = {{"ticks", static_cast<double>(s.ticks)},
                      {"fallbacks", static_cast<double>(s.fallbacks)},
                      {"fields", static_cast<double>(s.fields)},
                      {"patches", static_cast<double>(s.patches)},
                      {"skipped_patches", static_cast<double>(s.skipped_patches)},
                      {"plan_ms_mean", ticks ? plan_ms_sum / ticks : 0.0}};
      if (const OccupancyMirror* m = node.value().occupancy()) {
        health.stats["occupancy_synced"] = m->synced() ? 1.0 : 0.0;
        health.stats["occupancy_gaps"] = static_cast<double>(m->stats().gaps);
        health.stats["occupancy_keyframes"] = static_cast<double>(m->stats().keyframes);
        health.stats["unsynced_ticks"] = static_cast<double>(s.unsynced_ticks);
      }
      health.invalid = s.invalid;
      b.publishHealth(health, std::chrono::duration<double>(now - started).count());
    }
  }
  const double up_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  spdlog::info("planner stopping: {} ticks ({:.2f} Hz, mean {:.2f} ms), {} fallbacks",
               node.value().stats().ticks, node.value().stats().ticks / std::max(up_s, 1e-9),
               ticks ? plan_ms_sum / ticks : 0.0, node.value().stats().fallbacks);
  if (const OccupancyMirror* m = node.value().occupancy()) {
    spdlog::info(
        "planner occupancy: {} deltas, {} gaps, {} mapper restarts, {} keyframes, {} invalid; {} ticks out "
        "of sync",
        m->stats().deltas, m->stats().gaps, m->stats().restarts, m->stats().keyframes, m->stats().invalid,
        node.value().stats().unsynced_ticks);
  }
  spdlog::info("planner latency: {}", latencySummary(health));
  if (!health.faults.empty()) spdlog::info("planner injected faults: {}", faultSummary(health));
  return 0;
}
