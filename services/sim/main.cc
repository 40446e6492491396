// scrollgrid_sim: the simulated world in real time: odometry and disparity images (camera noisy or
// ideal) or stereo pairs (sgbm, matched by scrollgrid-stereo) out at the camera rate, trajectories in; the
// goal on a latched topic. The flight clock starts with the first trajectory (the vehicle hovers at the start
// until then) and the process exits when the run monitor decides: success, collision or timeout, written to
// --out as summary.json, path.csv and trees.csv. With --forests N it flies N forests one after the other
// in one clock, a new goal for each (SimNode), until the last is decided or --flight-time has passed.

#include <algorithm>
#include <chrono>
#include <deque>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>

#include "runtime/runtime.h"
#include "scrollgrid/flight/flight.h"
#include "scrollgrid/messages/codec.h"
#include "sim_node.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

namespace {

// summary.json: the whole run (every forest's time, path length and clearance added up or minimised, the
// outcome of SimNode::advanceTo) and each forest apart under "forests".
struct Totals {
  double path_m = 0.0, clearance_m = std::numeric_limits<double>::infinity();
};
Totals totals(const SimNode& node) {
  Totals t;
  for (const ForestRun& r : node.forestRuns()) {
    t.path_m += r.metrics.path_length_m;
    t.clearance_m = std::min(t.clearance_m, r.metrics.min_tree_clearance_m);
  }
  return t;
}

void writeSummary(const std::string& dir, const SimNode& node, sim::RunOutcome outcome, double time_s,
                  const Health& health, double max_velocity_m_s, const std::string& planners) {
  const Totals total = totals(node);
  std::string forests;
  for (const ForestRun& r : node.forestRuns()) {
    const bool decided = r.metrics.outcome != sim::RunOutcome::kInProgress;
    forests += fmt::format(
        "{}{{\"seed\": {}, \"outcome\": \"{}\", \"start_s\": {}, \"time_s\": {}, \"path_length_m\": {}, "
        "\"min_tree_clearance_m\": {}, \"mission_m\": {}}}",
        forests.empty() ? "" : ", ", r.seed, sim::toString(r.metrics.outcome), r.start_s,
        decided ? r.metrics.outcome_time_s : r.metrics.elapsed_s, r.metrics.path_length_m,
        r.metrics.min_tree_clearance_m, r.mission.distanceM());
  }
  const sim::Mission& m = node.forestRuns().front().mission;
  double mission_m = 0.0;
  for (const ForestRun& r : node.forestRuns()) mission_m += r.mission.distanceM();
  std::filesystem::create_directories(dir);
  std::ofstream json(std::filesystem::path(dir) / "summary.json");
  json << "{\"outcome\": \"" << sim::toString(outcome) << "\", \"time_s\": " << time_s
       << ", \"path_length_m\": " << total.path_m << ", \"min_tree_clearance_m\": " << total.clearance_m
       << ", \"mission_m\": " << mission_m << ", \"frames\": " << node.stats().frames
       << ", \"trajectories\": " << node.stats().trajectories << ", \"invalid\": " << health.invalid
       << ", \"altitude_m\": " << m.start_m.z() << ", \"goal_m\": [" << node.mission().goal_m.x() << ", "
       << node.mission().goal_m.y() << ", " << node.mission().goal_m.z() << "]"
       << ", \"map\": \"pipeline\", \"planner\": \"" << planners << "\""
       << ", \"max_velocity_m_s\": " << max_velocity_m_s << ", \"latency_ms\": " << latencyJson(health)
       << ", \"forests\": [" << forests << "]}\n";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ScrollGrid simulator: forest, vehicle and stereo camera in real time"};
  CommonOptions common;
  addCommonOptions(app, &common);
  SimNodeConfig config;
  config.camera.mode = sim::DisparityMode::kNoisy;
  std::string camera = "noisy", out = "results/pipeline", trees = "mesh";
  double rate_hz = 20.0;
  app.add_option("--forests", config.forests, "Successive forests flown in one clock (seed, seed + 1, ...)")
      ->check(CLI::Range(1, 100000));
  app.add_option("--flight-time", config.flight_time_s, "End the run after this flight time, s (0: none)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_option("--seed", config.forest.seed, "Forest seed");
  app.add_option("--density", config.forest.density_per_m2, "Trees per square metre")
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--side", config.forest.side_m, "Forest side, m")->check(CLI::Range(5.0, 500.0));
  app.add_option("--trees", trees, "Tree kind: mesh (forest_gen's fir models) | cone (trunk and solid cone)");
  app.add_option("--world", config.world, "Fly this world file instead (.world, .sdf of forest_gen, or .bt)");
  app.add_option("--velocity", config.max_velocity_m_s, "Maximum velocity, m/s")
      ->check(CLI::Range(0.1, 20.0));
  app.add_option("--camera", camera, "noisy | ideal | sgbm");
  app.add_option("--rate", rate_hz, "Camera rate, Hz")->check(CLI::Range(1.0, 100.0));
  app.add_option("--render-threads", config.camera.render.threads,
                 "Threads rendering a stereo pair (sgbm camera): 1, or 2 (left and right at once)")
      ->check(CLI::Range(1, 2));
  app.add_flag("--yaw-along-velocity", config.yaw_along_velocity,
               "Turn the camera towards the direction of flight (at most 0.8 rad/s)");
  app.add_option("--out", out, "Where the flight's summary goes");
  CLI11_PARSE(app, argc, argv);
  Result<ConfigSection> cfg = ConfigSection::load(app, "sim", common);
  if (!cfg) return spdlog::error("{}", cfg.status().message()), 2;
  cfg.value()
      .read("seed", &config.forest.seed, "--seed")
      .read("density", &config.forest.density_per_m2, "--density")
      .read("side_m", &config.forest.side_m, "--side")
      .read("max_velocity_m_s", &config.max_velocity_m_s, "--velocity")
      .read("camera", &camera, "--camera")
      .read("trees", &trees, "--trees")
      .read("world", &config.world, "--world")
      .read("rate_hz", &rate_hz, "--rate")
      .read("render_threads", &config.camera.render.threads, "--render-threads")
      .read("forests", &config.forests, "--forests")
      .read("flight_time_s", &config.flight_time_s, "--flight-time")
      .read("yaw_along_velocity", &config.yaw_along_velocity, "--yaw-along-velocity");
  if (!cfg.value().status()) return spdlog::error("{}", cfg.value().status().message()), 2;
  Result<sim::TreeKind> kind = sim::parseTreeKind(trees);
  if (!kind) return spdlog::error("{}", kind.status().message()), 2;
  config.forest.trees = kind.value();
  Result<sim::DisparityMode> mode = sim::parseDisparityMode(camera);
  if (!mode) return spdlog::error("{}", mode.status().message()), 2;
  config.camera.mode = mode.value();
  Result<SimNode> node = SimNode::create(config);
  if (!node) return spdlog::error("{}", node.status().message()), 2;
  Result<std::unique_ptr<Bus>> bus = Bus::create("sim", common);
  if (!bus) return spdlog::error("{}", bus.status().message()), 1;
  Bus& b = *bus.value();
  // sgbm: stereo pairs for the stereo service; otherwise the disparity images themselves.
  auto images = transport::Writer::create(
                    b.participant(), node.value().publishesPairs() ? topics::kStereoPair : topics::kDisparity,
                    transport::Qos::kSensor)
                    .value();
  auto odometry =
      transport::Writer::create(b.participant(), topics::kOdometry, transport::Qos::kSensor).value();
  auto goal = transport::Writer::create(b.participant(), topics::kGoal, transport::Qos::kLatched).value();
  auto trajectories = b.reader(topics::kTrajectory, transport::Qos::kReliable);
  installSignalHandlers();
  b.publish(goal, node.value().goal(1));
  std::uint64_t goal_seq = node.value().goalSeq();
  spdlog::info("sim up: {} trees, mission {:.1f} m, {} forest(s), camera {} at {} Hz{}, domain {}",
               node.value().forest().trees().size(), node.value().mission().distanceM(), config.forests,
               camera, rate_hz, config.yaw_along_velocity ? ", yaw along velocity" : "", common.domain);
  // The path and the trees go to disk as they come, so a long run holds neither in memory.
  std::filesystem::create_directories(out);
  std::ofstream path_csv(std::filesystem::path(out) / "path.csv");
  std::ofstream trees_csv(std::filesystem::path(out) / "trees.csv");
  std::ofstream section_csv(std::filesystem::path(out) / "section.csv");
  path_csv << "time_s,x_m,y_m,z_m\n";
  flight::writeTreesCsv(trees_csv, node.value().forest());
  flight::writeSectionCsv(section_csv, node.value().forest(), node.value().mission().start_m.z());

  Health health;
  std::uint64_t traj_seq = 0;
  bool flying = false;
  long long frame = 0;
  sim::RunOutcome outcome = sim::RunOutcome::kInProgress;
  const auto started = std::chrono::steady_clock::now();
  auto last_health = started;
  // End-to-end latency: from publishing a disparity image to receiving the first trajectory planned on a
  // field that reflects it (the trajectory's stamp is its field's newest image).
  std::deque<std::pair<std::int64_t, std::int64_t>> sent;  // (image stamp, CLOCK_REALTIME at publish)
  std::int64_t last_planned_stamp = 0;
  std::string planners;
  auto takeTrajectories = [&] {
    for (const msg::Trajectory& t : takeMessages<msg::Trajectory>(trajectories, &health, &traj_seq)) {
      if (Status s = node.value().onTrajectory(t); !s) {
        spdlog::warn("dropped a trajectory: {}", s.message());
        continue;
      }
      if (!flying) spdlog::info("first trajectory from {}: flying", t.planner());
      if (planners.empty() || planners.substr(planners.rfind('+') + 1) != t.planner())
        planners += (planners.empty() ? "" : "+") + t.planner();  // in order of use (swaps)
      flying = true;
      const std::int64_t stamp = t.header().stamp_ns();
      if (stamp <= last_planned_stamp) continue;
      last_planned_stamp = stamp;
      auto it = std::lower_bound(sent.begin(), sent.end(), std::make_pair(stamp, std::int64_t{0}));
      if (it != sent.end() && it->first == stamp) {
        const double ms = static_cast<double>(transport::nowNs() - it->second) * 1e-6;
        health.latency_ms["end_to_end"].add(ms);
        if (ms > 15.0) spdlog::debug("slow end to end: {:.1f} ms, image {:.2f} s", ms, messages::toS(stamp));
      }
    }
  };
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / rate_hz));
  auto next_frame = std::chrono::steady_clock::now();
  while (!stopRequested() && outcome == sim::RunOutcome::kInProgress) {
    // Between frames, take trajectories as they arrive.
    for (auto now = std::chrono::steady_clock::now(); now < next_frame;
         now = std::chrono::steady_clock::now()) {
      trajectories.wait(static_cast<int>(std::max<long long>(
          1, std::chrono::duration_cast<std::chrono::milliseconds>(next_frame - now).count())));
      takeTrajectories();
    }
    next_frame = std::max(next_frame + period, std::chrono::steady_clock::now());  // late: no catching up
    takeTrajectories();
    const double t = static_cast<double>(frame) / rate_hz;
    if (flying) {
      outcome = node.value().advanceTo(t);
      const Eigen::Vector3d& p = node.value().state().position_m;
      path_csv << t << ',' << p.x() << ',' << p.y() << ',' << p.z() << '\n';
      ++frame;
    }
    if (node.value().goalSeq() != goal_seq && outcome == sim::RunOutcome::kInProgress) {
      goal_seq = node.value().goalSeq();
      const ForestRun& last = node.value().forestRuns().back();
      spdlog::info("forest {} (seed {}): {} after {:.1f} s; next forest, {:.1f} m", goal_seq - 1, last.seed,
                   sim::toString(last.metrics.outcome), last.metrics.elapsed_s,
                   node.value().mission().distanceM());
      flight::writeTreesCsv(trees_csv, node.value().forest(), /*header=*/false);
      flight::writeSectionCsv(section_csv, node.value().forest(), node.value().mission().start_m.z(),
                              /*header=*/false);
      b.publish(goal, node.value().goal(messages::toNs(t)));
    }
    b.publish(odometry, node.value().odometry());
    if (node.value().publishesPairs()) {
      msg::StereoPair p = node.value().renderStereoPair();
      sent.emplace_back(p.header().stamp_ns(), transport::nowNs());
      const std::string both = p.left_u8() + p.right_u8();
      b.publishBulk(images, &p, {reinterpret_cast<const std::uint8_t*>(both.data()), both.size()},
                    both.size(), [](msg::StereoPair& m) {
                      m.clear_left_u8();
                      m.clear_right_u8();
                    });
    } else {
      msg::Disparity d = node.value().renderDisparity();
      sent.emplace_back(d.header().stamp_ns(), transport::nowNs());
      const auto& px = d.disparity_px();
      b.publishBulk(images, &d, {reinterpret_cast<const std::uint8_t*>(px.data()), px.size() * sizeof(float)},
                    px.size() * sizeof(float), [](msg::Disparity& m) { m.clear_disparity_px(); });
    }
    if (sent.size() > 400) sent.pop_front();
    const auto now = std::chrono::steady_clock::now();
    if (now - last_health >= std::chrono::seconds(1)) {
      last_health = now;
      health.stats = {{"frames", static_cast<double>(node.value().stats().frames)},
                      {"flight_time_s", t},
                      {"trajectories", static_cast<double>(node.value().stats().trajectories)}};
      b.publishHealth(health, std::chrono::duration<double>(now - started).count());
      const Eigen::Vector3d& p = node.value().state().position_m;
      spdlog::info("t {:.1f} s at ({:.1f}, {:.1f}, {:.1f}), {:.1f} m to the goal", t, p.x(), p.y(), p.z(),
                   (node.value().mission().goal_m - p).norm());
    }
    if (outcome != sim::RunOutcome::kInProgress) {
      const std::vector<ForestRun>& runs = node.value().forestRuns();
      const double time_s = runs.size() == 1 ? runs[0].metrics.outcome_time_s : t;
      const Totals total = totals(node.value());
      spdlog::info("outcome: {} after {:.1f} s, {} forest(s), path {:.1f} m, min clearance {:.2f} m",
                   sim::toString(outcome), time_s, runs.size(), total.path_m, total.clearance_m);
      spdlog::info("sim latency: {}", latencySummary(health));
      if (!health.faults.empty()) spdlog::info("sim injected faults: {}", faultSummary(health));
      writeSummary(out, node.value(), outcome, time_s, health, config.max_velocity_m_s, planners);
    }
  }
  return outcome == sim::RunOutcome::kInProgress ? 0 : (outcome == sim::RunOutcome::kSuccess ? 0 : 3);
}
