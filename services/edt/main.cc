// scrollgrid_edt: map deltas and keyframes in, EDT updates (distances and change masks) out, at its own
// rate (edt_node.h).

#include <algorithm>
#include <chrono>
#include <span>

#include "edt_node.h"
#include "runtime/runtime.h"
#include "scrollgrid/messages/codec.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid EDT: the truncated incremental multiresolution distance transform"};
  CommonOptions common;
  addCommonOptions(app, &common);
  EdtNodeConfig config;
  double rate_hz = 10.0;
  app.add_option("--map", config.map, "Map spec (key[@cell_m])");
  app.add_option("--rate", rate_hz, "EDT runs per second")->check(CLI::Range(0.1, 100.0));
  app.add_option("--threads", config.threads, "Threads sharing each EDT pass")->check(CLI::Range(1, 64));
  CLI11_PARSE(app, argc, argv);
  Result<ConfigSection> cfg = ConfigSection::load(app, "edt", common);
  if (!cfg) return spdlog::error("{}", cfg.status().message()), 2;
  cfg.value()
      .read("map", &config.map, "--map")
      .read("rate_hz", &rate_hz, "--rate")
      .read("truncation_m", &config.truncation_m)
      .read("threads", &config.threads, "--threads")
      .read("full_every", &config.full_every);
  if (!cfg.value().status()) return spdlog::error("{}", cfg.value().status().message()), 2;
  config.epoch = static_cast<std::uint64_t>(transport::nowNs());
  Result<EdtNode> node = EdtNode::create(config);
  if (!node) return spdlog::error("{}", node.status().message()), 2;
  Result<std::unique_ptr<Bus>> bus = Bus::create("edt", common);
  if (!bus) return spdlog::error("{}", bus.status().message()), 1;
  Bus& b = *bus.value();
  auto deltas = b.reader(topics::kMapDelta, transport::Qos::kReliable);
  auto keyframes = b.reader(topics::kMapKeyframe, transport::Qos::kReliable);
  auto updates =
      transport::Writer::create(b.participant(), topics::kEdtUpdate, transport::Qos::kReliable).value();
  auto requests =
      transport::Writer::create(b.participant(), topics::kKeyframeRequest, transport::Qos::kReliable).value();
  auto field_requests = b.reader(topics::kFieldRequest, transport::Qos::kReliable);
  installSignalHandlers();
  spdlog::info("edt up: map {}, {} Hz, T = {} m, {} thread(s), domain {}", config.map, rate_hz,
               config.truncation_m, config.threads, common.domain);

  Health health;
  std::uint64_t delta_msg_seq = 0, keyframe_msg_seq = 0, request_seq = 0, field_request_seq = 0;
  const auto started = std::chrono::steady_clock::now();
  auto last_health = started, last_request = started - std::chrono::seconds(10);
  std::vector<std::uint8_t> bulk;
  double edt_ms_sum = 0.0;
  int edt_runs = 0;
  std::uint64_t waited_for_held = 0;  // the held run (EdtNodeStats::held) last waited for
  const auto takeDeltas = [&] {
    for (const msg::MapDelta& d : takeMessages<msg::MapDelta>(deltas, &health, &delta_msg_seq)) {
      const bool was_synced = !node.value().needsKeyframe();
      if (Status s = node.value().onDelta(d); !s) spdlog::warn("dropped a map delta: {}", s.message());
      if (was_synced && node.value().needsKeyframe())
        spdlog::warn("map delta gap before {}: waiting for a keyframe", d.delta_seq());
    }
  };
  // Runs the EDT on what was applied; publishes the update unless it is held (edt_node.h).
  const auto runUpdate = [&] {
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t held = node.value().stats().held;
    std::optional<msg::EdtUpdate> u = node.value().update();
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const bool was_held = node.value().stats().held > held;
    if (was_held) health.latency_ms["edt_ahead"].add(ms);
    if (ms > 5.0 && (u || was_held)) {
      const EdtNodeStats& st = node.value().stats();
      spdlog::debug(
          "slow update: {:.1f} ms, {} ({:.1f} / {:.1f} / {:.1f} ms z/x/y), {} scrolls, {} changes, {} "
          "blocks, {} vertices{}",
          ms, u ? fmt::format("image {:.2f} s", messages::toS(u->header().stamp_ns())) : "held",
          st.last_edt.pass_ms[0], st.last_edt.pass_ms[1], st.last_edt.pass_ms[2], st.last_scrolls,
          st.last_changes, st.last_blocks, st.last_edt.vertices, st.last_edt.batch ? ", batch" : "");
    }
    if (!u) return;
    edt_ms_sum += ms;
    health.latency_ms["edt_update"].add(ms);
    ++edt_runs;
    const auto& distances = u->distances_m();  // valid until publishBulk clears it
    b.publishBulk(updates, &*u,
                  {reinterpret_cast<const std::uint8_t*>(distances.data()), distances.size() * sizeof(float)},
                  node.value().edt().geometry().totalCells() * sizeof(float),
                  [](msg::EdtUpdate& m) { m.clear_distances_m(); });
  };
  // Runs when deltas arrive, at most rate_hz times a second (deltas in between are coalesced).
  const auto step = [&] {
    for (const msg::MapKeyframe& k : takeMessages<msg::MapKeyframe>(keyframes, &health, &keyframe_msg_seq)) {
      if (!node.value().needsKeyframe()) continue;
      const std::vector<std::uint8_t>* payload = nullptr;
      if (!b.payloadOf(k, &bulk, &health, "a keyframe", &payload)) continue;
      if (Status s = node.value().onKeyframe(k, payload); !s) {
        spdlog::warn("dropped a keyframe: {}", s.message());
      } else {
        spdlog::info("resynchronised from keyframe after delta {}", k.delta_seq());
      }
    }
    for (const msg::KeyframeRequest& r :
         takeMessages<msg::KeyframeRequest>(field_requests, &health, &field_request_seq)) {
      spdlog::info("full field requested by {} (after update {}): {}", r.header().source(),
                   r.last_delta_seq(), r.reason());
      node.value().requestFullField();
    }
    takeDeltas();
    const auto now = std::chrono::steady_clock::now();
    if (node.value().needsKeyframe() && now - last_request >= std::chrono::milliseconds(500)) {
      last_request = now;
      msg::KeyframeRequest r;
      messages::fillHeader(r.mutable_header(), transport::nowNs(), ++request_seq, "world", "edt");
      r.set_last_delta_seq(node.value().lastDeltaSeq());
      const MirrorStats& st = node.value().mirrorStats();
      r.set_reason(st.restarts > 0 ? "mapper restarted" : st.gaps > 0 ? "delta gap" : "start");
      b.publish(requests, r);
    }
    runUpdate();
    // A scroll sent ahead of its image's observations was run while the mapper integrates the image:
    // the observations follow within the mapper's update time; finish the image with them. (Deltas that
    // arrived together are applied together: an image and the next one's scroll go out with the next.)
    // Waited for at most 100 ms per held run: a mapper that died mid-image does not stall every step.
    if (node.value().awaitingObservations() && node.value().stats().held != waited_for_held) {
      waited_for_held = node.value().stats().held;
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::milliseconds(100);
      while (node.value().awaitingObservations() && !stopRequested() &&
             std::chrono::steady_clock::now() < give_up) {
        deltas.wait(static_cast<int>(std::max<long long>(
            1,
            std::chrono::duration_cast<std::chrono::milliseconds>(give_up - std::chrono::steady_clock::now())
                .count())));
        takeDeltas();
        runUpdate();
      }
      if (node.value().awaitingObservations())
        spdlog::warn("no observations 100 ms after the scroll sent ahead of delta {}; held until they come",
                     node.value().lastDeltaSeq());
    }
    if (now - last_health >= std::chrono::seconds(1)) {
      last_health = now;
      const EdtNodeStats& s = node.value().stats();
      const MirrorStats& m = node.value().mirrorStats();
      health.stats = {{"deltas", static_cast<double>(m.deltas)},
                      {"gaps", static_cast<double>(m.gaps)},
                      {"mapper_restarts", static_cast<double>(m.restarts)},
                      {"keyframes", static_cast<double>(m.keyframes)},
                      {"updates", static_cast<double>(s.published)},
                      {"held_runs", static_cast<double>(s.held)},
                      {"edt_ms_mean", edt_runs ? edt_ms_sum / edt_runs : 0.0},
                      {"patches", static_cast<double>(s.patches)},
                      {"synced", node.value().needsKeyframe() ? 0.0 : 1.0}};
      health.invalid = s.invalid;
      if (!s.last_error.empty()) health.last_error = s.last_error;
      b.publishHealth(health, std::chrono::duration<double>(now - started).count());
    }
  };
  runOnData(deltas, std::chrono::milliseconds(static_cast<int>(1000.0 / rate_hz)),
            std::chrono::milliseconds(100), step);
  const double up_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const EdtNodeStats& st = node.value().stats();
  spdlog::info(
      "edt stopping: {} updates published ({:.1f} Hz, mean {:.2f} ms) after {} runs ({} on scrolls sent "
      "ahead), {} gaps, {} mapper restarts, {} keyframes",
      st.published, st.published / std::max(up_s, 1e-9), edt_runs ? edt_ms_sum / edt_runs : 0.0, st.updates,
      st.held, node.value().mirrorStats().gaps, node.value().mirrorStats().restarts,
      node.value().mirrorStats().keyframes);
  spdlog::info("edt patches: {} of {} updates, {:.0f} distances each on average ({} in a full field)",
               st.patches, st.published, st.patches ? static_cast<double>(st.patch_cells) / st.patches : 0.0,
               node.value().edt().geometry().totalCells());
  spdlog::info("edt latency: {}", latencySummary(health));
  if (!health.faults.empty()) spdlog::info("edt injected faults: {}", faultSummary(health));
  return 0;
}
