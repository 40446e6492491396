// scrollgrid_stereo: rectified stereo pairs in, disparity images out (stereo_node.h). Only the newest pair
// waiting is matched: a late image is worth less than the next one.

#include <algorithm>
#include <chrono>

#include "runtime/runtime.h"
#include "scrollgrid/messages/codec.h"
#include "stereo_node.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid stereo: OpenCV StereoSGBM on rectified pairs, 160x120 disparity out"};
  CommonOptions common;
  addCommonOptions(app, &common);
  StereoNodeConfig config;
  app.add_option("--block-size", config.sgbm.block_size, "SGBM block size, px (odd)");
  app.add_option("--num-disparities", config.sgbm.num_disparities, "0: scaled from the VI-Sensor's 64");
  CLI11_PARSE(app, argc, argv);
  Result<ConfigSection> cfg = ConfigSection::load(app, "stereo", common);
  if (!cfg) return spdlog::error("{}", cfg.status().message()), 2;
  cfg.value()
      .read("block_size", &config.sgbm.block_size, "--block-size")
      .read("num_disparities", &config.sgbm.num_disparities, "--num-disparities")
      .read("uniqueness_ratio", &config.sgbm.uniqueness_ratio)
      .read("min_valid_fraction", &config.min_valid_fraction);
  if (!cfg.value().status()) return spdlog::error("{}", cfg.value().status().message()), 2;
  Result<StereoNode> node = StereoNode::create(config);
  if (!node) return spdlog::error("{}", node.status().message()), 2;
  Result<std::unique_ptr<Bus>> bus = Bus::create("stereo", common);
  if (!bus) return spdlog::error("{}", bus.status().message()), 1;
  Bus& b = *bus.value();
  auto pairs = b.reader(topics::kStereoPair, transport::Qos::kSensor);
  auto disparity =
      transport::Writer::create(b.participant(), topics::kDisparity, transport::Qos::kSensor).value();
  installSignalHandlers();
  spdlog::info("stereo up: SGBM block {} px, domain {}", config.sgbm.block_size, common.domain);

  Health health;
  std::uint64_t last_seq = 0, skipped = 0;
  const auto started = std::chrono::steady_clock::now();
  auto last_health = started;
  std::vector<std::uint8_t> bulk;
  while (!stopRequested()) {
    pairs.wait(50);
    std::vector<msg::StereoPair> taken = takeMessages<msg::StereoPair>(pairs, &health, &last_seq);
    if (!taken.empty()) {
      skipped += taken.size() - 1;
      const msg::StereoPair& p = taken.back();
      const auto t0 = std::chrono::steady_clock::now();
      const Status read = p.has_bulk() ? b.getBulk(p.bulk(), &bulk) : Status::ok();
      Result<msg::Disparity> d =
          read.isOk() ? node.value().onPair(p, p.has_bulk() ? &bulk : nullptr) : Result<msg::Disparity>(read);
      if (!d) {
        ++health.invalid;
        health.last_error = d.status().message();
        spdlog::warn("dropped a stereo pair: {}", d.status().message());
      }
      if (d) {
        health.latency_ms["sgbm"].add(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
        msg::Disparity& out = d.value();
        const auto& px = out.disparity_px();
        b.publishBulk(disparity, &out,
                      {reinterpret_cast<const std::uint8_t*>(px.data()), px.size() * sizeof(float)},
                      px.size() * sizeof(float), [](msg::Disparity& m) { m.clear_disparity_px(); });
      }
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_health >= std::chrono::seconds(1)) {
      last_health = now;
      health.stats = {{"pairs", static_cast<double>(node.value().stats().pairs)},
                      {"skipped", static_cast<double>(skipped)}};
      b.publishHealth(health, std::chrono::duration<double>(now - started).count());
    }
  }
  const double up_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  spdlog::info("stereo stopping: {} pairs ({:.1f} Hz), {} invalid, {} skipped (a newer one waiting)",
               node.value().stats().pairs, node.value().stats().pairs / std::max(up_s, 1e-9), health.invalid,
               skipped);
  spdlog::info("stereo latency: {}", latencySummary(health));
  if (!health.faults.empty()) spdlog::info("stereo injected faults: {}", faultSummary(health));
  return 0;
}
