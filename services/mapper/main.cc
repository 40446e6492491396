// scrollgrid_mapper: disparity images in, map deltas and keyframes out (mapper_node.h).

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include "mapper_node.h"
#include "runtime/runtime.h"
#include "scrollgrid/messages/codec.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid mapper: the scrolling multiresolution occupancy grid"};
  CommonOptions common;
  addCommonOptions(app, &common);
  MapperConfig config;
  std::string state_file;
  app.add_option("--map", config.map, "Map spec (key[@cell_m])");
  app.add_option(
      "--state-file", state_file,
      "Where the grid is saved with every keyframe and restored from on start, for a restart after a "
      "crash; a clean stop removes it (empty: not kept)");
  CLI11_PARSE(app, argc, argv);
  Result<ConfigSection> cfg = ConfigSection::load(app, "mapper", common);
  if (!cfg) return spdlog::error("{}", cfg.status().message()), 2;
  cfg.value()
      .read("map", &config.map, "--map")
      .read("keyframe_every", &config.keyframe_every)
      .read("scroll_ahead", &config.scroll_ahead)
      .read("vertical_deadband_m", &config.vertical_deadband_m)
      .read("max_hit_range_m", &config.max_hit_range_m)
      .read("disparity_min_support", &config.disparity_min_support)
      .read("hit_guard", &config.hit_guard);
  if (!cfg.value().status()) return spdlog::error("{}", cfg.value().status().message()), 2;
  config.epoch = static_cast<std::uint64_t>(transport::nowNs());
  Result<MapperNode> node = MapperNode::create(config);
  if (!node) return spdlog::error("{}", node.status().message()), 2;
  if (!state_file.empty()) {  // a restarted mapper continues its map
    std::ifstream in(state_file, std::ios::binary);
    msg::MapKeyframe saved;
    if (in && saved.ParseFromIstream(&in)) {
      if (Status s = node.value().restore(saved); !s) {
        spdlog::warn("ignoring the saved grid {}: {}", state_file, s.message());
      } else {
        spdlog::info("restored the grid saved at {:.1f} s from {}", messages::toS(saved.header().stamp_ns()),
                     state_file);
      }
    }
  }
  Result<std::unique_ptr<Bus>> bus = Bus::create("mapper", common);
  if (!bus) return spdlog::error("{}", bus.status().message()), 1;
  Bus& b = *bus.value();
  auto disparity = b.reader(topics::kDisparity, transport::Qos::kSensor);
  auto requests = b.reader(topics::kKeyframeRequest, transport::Qos::kReliable);
  auto deltas =
      transport::Writer::create(b.participant(), topics::kMapDelta, transport::Qos::kReliable).value();
  auto keyframes =
      transport::Writer::create(b.participant(), topics::kMapKeyframe, transport::Qos::kReliable).value();
  installSignalHandlers();
  spdlog::info("mapper up: map {}, domain {}, shared memory {}", config.map, common.domain,
               common.shared_memory);

  Health health;
  std::uint64_t last_seq = 0, last_request_seq = 0;
  const auto started = std::chrono::steady_clock::now();
  auto last_health = started;
  std::vector<std::uint8_t> bulk;
  while (!stopRequested()) {
    disparity.wait(50);
    for (const msg::KeyframeRequest& r :
         takeMessages<msg::KeyframeRequest>(requests, &health, &last_request_seq)) {
      spdlog::info("keyframe requested by {} (after delta {}): {}", r.header().source(), r.last_delta_seq(),
                   r.reason());
      node.value().requestKeyframe();
    }
    for (const msg::Disparity& d : takeMessages<msg::Disparity>(disparity, &health, &last_seq)) {
      const std::vector<std::uint8_t>* payload = nullptr;
      if (!b.payloadOf(d, &bulk, &health, "a disparity image", &payload)) continue;
      const auto t0 = std::chrono::steady_clock::now();
      Result<MapperOutput> out =
          node.value().onDisparity(d, payload, [&](const msg::MapDelta& ahead) { b.publish(deltas, ahead); });
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      health.latency_ms["map_update"].add(ms);
      if (out && ms > 5.0) {
        spdlog::debug("slow map update: {:.1f} ms, image {:.2f} s, {} changes", ms,
                      messages::toS(d.header().stamp_ns()), out.value().delta.change_level_size());
      }
      if (!out) {
        ++health.invalid;
        health.last_error = out.status().message();
        spdlog::warn("dropped a disparity image: {}", out.status().message());
        continue;
      }
      b.publish(deltas, out.value().delta);
      if (out.value().keyframe_due) {
        msg::MapKeyframe k = node.value().keyframe(d.header().stamp_ns());
        if (!state_file.empty()) {  // atomically: a kill mid-write leaves the previous file
          const std::string tmp = state_file + ".tmp";
          std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
          if (k.SerializeToOstream(&f) && f.flush()) std::filesystem::rename(tmp, state_file);
        }
        const std::string& cells = k.cells();  // valid until publishBulk clears it, after the copy
        b.publishBulk(keyframes, &k, {reinterpret_cast<const std::uint8_t*>(cells.data()), cells.size()},
                      cells.size(), [](msg::MapKeyframe& m) { m.clear_cells(); });
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_health >= std::chrono::seconds(1)) {
      last_health = now;
      const MapperStats& s = node.value().stats();
      health.stats = {{"images", static_cast<double>(s.images)},
                      {"keyframes", static_cast<double>(s.keyframes)},
                      {"scrolls", static_cast<double>(s.scrolls)},
                      {"vertical_scrolls", static_cast<double>(s.vertical_scrolls)},
                      {"delta_seq", static_cast<double>(node.value().lastDeltaSeq())}};
      if (!s.last_error.empty()) health.last_error = s.last_error;
      b.publishHealth(health, std::chrono::duration<double>(now - started).count());
    }
  }
  const double up_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const MapperStats& stats = node.value().stats();
  spdlog::info("mapper stopping: {} images ({:.1f} Hz), {} invalid, {} keyframes, {} scrolls ({} along z)",
               stats.images, stats.images / std::max(up_s, 1e-9), health.invalid, stats.keyframes,
               stats.scrolls, stats.vertical_scrolls);
  spdlog::info("mapper latency: {}", latencySummary(health));
  if (!health.faults.empty()) spdlog::info("mapper injected faults: {}", faultSummary(health));
  if (!state_file.empty()) {  // stopped on purpose: nothing to continue, nothing left behind
    std::error_code ignored;
    std::filesystem::remove(state_file, ignored);
    std::filesystem::remove(state_file + ".tmp", ignored);
  }
  return 0;
}
