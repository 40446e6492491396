// `scrollgrid fly`: one flight through a generated forest or a world file (sensing, mapping, EDT, planning
// and the vehicle in simulated time, flight.h). Prints progress and a summary, and writes into --out: a
// top-down plot (flight.svg) of the trees at flight altitude, the grid's level windows and the flown path,
// the path (path.csv), every replanning tick (ticks.csv), the trees (trees.csv), the forest as a Gazebo
// world (forest.world, with the tree models linked beside it) and the summary (summary.json).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "commands.h"
#include "scrollgrid/flight/flight.h"
#include "scrollgrid/occupancy/grid_specs.h"
#include "scrollgrid/planning/planner.h"
#include "scrollgrid/sim/world.h"

namespace scrollgrid::tools {
namespace {

struct FlyOptions {
  flight::FlightConfig config;
  std::string camera = "noisy";
  std::string yaw = "auto";
  DepthFilterChoice depth_filter;
  std::string plan_rate = "auto";
  std::string out = "results/fly";
  bool quiet = false;
};

// The SVG plot: world x to the right, y up, 1 m = `scale` px.
bool writeSvg(const std::string& path, const sim::Forest& forest, const flight::FlightResult& r,
              double altitude_m, const std::string& title) {
  std::ofstream svg(path);
  if (!svg) return false;
  double x0 = std::min(r.mission.start_m.x(), 0.0) - 3,
         x1 = std::max(r.mission.goal_m.x(), forest.sideM()) + 3;
  double y0 = -3, y1 = forest.sideM() + 3;
  const double scale = 14.0;
  const double w = (x1 - x0) * scale, h = (y1 - y0) * scale + 40;
  const auto X = [&](double x) { return (x - x0) * scale; };
  const auto Y = [&](double y) { return 40 + (y1 - y) * scale; };
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" font-family=\"sans-serif\">\n"
      "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
      w, h);
  svg << buf;
  svg << "<text x=\"10\" y=\"24\" font-size=\"16\">" << title << "</text>\n";
  svg << "<rect x=\"" << X(0) << "\" y=\"" << Y(forest.sideM()) << "\" width=\"" << forest.sideM() * scale
      << "\" height=\"" << forest.sideM() * scale
      << "\" fill=\"none\" stroke=\"#bbb\" stroke-dasharray=\"4 4\"/>\n";
  // Mesh trees and OctoMap leaves: their cut at flight altitude; cone trees: their discs.
  const auto section = forest.sectionAt(altitude_m);
  if (!section.empty()) {
    svg << "<path fill=\"none\" stroke=\"#2e7d32\" stroke-width=\"1.2\" d=\"";
    for (const auto& [a, b] : section)
      svg << 'M' << X(a.x()) << ' ' << Y(a.y()) << 'L' << X(b.x()) << ' ' << Y(b.y());
    svg << "\"/>\n";
  }
  for (const sim::Tree& t : forest.trees()) {
    if (!section.empty()) break;
    const double radius = t.radiusAtHeightM(altitude_m);
    if (radius <= 0) continue;
    std::snprintf(buf, sizeof buf,
                  "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.1f\" fill=\"#2e7d32\" fill-opacity=\"0.7\"/>\n",
                  X(t.position_m.x()), Y(t.position_m.y()), radius * scale);
    svg << buf;
  }
  // Level windows at a few instants along the flight, finest darkest.
  const char* colours[] = {"#1565c0", "#6a1b9a", "#ef6c00", "#795548", "#9e9e9e"};
  const std::size_t step = std::max<std::size_t>(1, r.extents.size() / 4);
  for (std::size_t i = 0; i < r.extents.size(); i += step) {
    const flight::GridExtent& e = r.extents[i];
    for (std::size_t l = 0; l < e.lo_m.size(); ++l) {
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"none\" stroke=\"%s\" "
                    "stroke-opacity=\"0.6\"/>\n",
                    X(e.lo_m[l].x()), Y(e.hi_m[l].y()), (e.hi_m[l].x() - e.lo_m[l].x()) * scale,
                    (e.hi_m[l].y() - e.lo_m[l].y()) * scale, colours[std::min<std::size_t>(l, 4)]);
      svg << buf;
    }
  }
  svg << "<polyline fill=\"none\" stroke=\"#d32f2f\" stroke-width=\"2\" points=\"";
  for (const Eigen::Vector3d& p : r.path_m) svg << X(p.x()) << ',' << Y(p.y()) << ' ';
  svg << "\"/>\n";
  for (const auto& [p, colour] :
       {std::pair{r.mission.start_m, "#000"}, std::pair{r.mission.goal_m, "#d32f2f"}}) {
    std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"5\" fill=\"%s\"/>\n", X(p.x()),
                  Y(p.y()), colour);
    svg << buf;
  }
  svg << "<text x=\"10\" y=\"" << h - 8
      << "\" font-size=\"12\" fill=\"#555\">trees at flight altitude (green), level windows (blue: finest), "
         "flown path (red), start (black), goal (red)</text>\n</svg>\n";
  return static_cast<bool>(svg);
}

int runFly(FlyOptions& o) {
  Result<sim::DisparityMode> mode = sim::parseDisparityMode(o.camera);
  if (!mode) {
    std::fprintf(stderr, "fly: %s\n", mode.status().message().c_str());
    return 2;
  }
  o.config.camera.mode = mode.value();
  o.config.yaw_along_velocity = yawAlongVelocity(o.yaw, o.config.planner);
  applyDepthFilter(o.depth_filter, &o.config);
  applyPlanRate(o.plan_rate, &o.config);
  if (Status s = o.config.validate(); !s) {
    std::fprintf(stderr, "fly: %s\n", s.message().c_str());
    return 2;
  }
  const flight::FlightConfig& c = o.config;
  // The forest first: a bad world file is refused before anything is flown.
  Result<sim::Forest> forest = flight::makeForest(c);
  if (!forest) {
    std::fprintf(stderr, "fly: %s\n", forest.status().message().c_str());
    return 2;
  }
  std::printf(
      "ScrollGrid flight: map %s, planner %s, max velocity %.1f m/s, camera %s at %.0f Hz, EDT and "
      "replanning at %.0f Hz\n",
      c.map.c_str(), c.planner.c_str(), c.max_velocity_m_s, o.camera.c_str(), c.camera_rate_hz,
      c.plan_rate_hz);
  if (!c.world.empty()) {
    std::printf(
        "world: %s, %.0f m x %.0f m, %s\n\n", c.world.c_str(), forest.value().sideM(), forest.value().sideM(),
        forest.value().isOctomap() ? "OctoMap leaves"
                                   : (std::to_string(forest.value().trees().size()) + " mesh trees").c_str());
  } else {
    std::printf("forest: %.0f m x %.0f m, %.2f trees/m^2, %s trees, seed %llu\n\n", c.forest.side_m,
                c.forest.side_m, c.forest.density_per_m2, std::string(sim::toString(c.forest.trees)).c_str(),
                static_cast<unsigned long long>(c.forest.seed));
  }
  double next_print_s = 0.0;
  const auto progress = [&](double t, const flight::FlightResult& so_far) {
    if (o.quiet || t + 1e-9 < next_print_s) return;
    next_print_s += 2.0;
    const Eigen::Vector3d& p = so_far.path_m.back();
    std::printf("t %6.1f s  position (%6.1f, %5.1f, %4.1f) m  to goal %5.1f m  fallback ticks %d\n", t, p.x(),
                p.y(), p.z(), (so_far.mission.goal_m - p).norm(), so_far.fallback_ticks);
    std::fflush(stdout);
  };
  Result<flight::FlightResult> flown = flight::fly(c, progress);
  if (!flown) {
    std::fprintf(stderr, "fly: %s\n", flown.status().message().c_str());
    return 1;
  }
  const flight::FlightResult& r = flown.value();
  const sim::RunMetrics& m = r.run;
  std::printf("\noutcome: %s after %.1f s (mission %.1f m, timeout %.0f s)\n",
              std::string(sim::toString(m.outcome)).c_str(), m.outcome_time_s, r.mission.distanceM(),
              3.0 * r.mission.distanceM() / c.max_velocity_m_s + 10.0);
  std::printf("path %.1f m, min clearance to trees %.2f m (robot radius %.2f m), squared jerk %.1f m^2/s^5\n",
              m.path_length_m, m.min_tree_clearance_m, c.monitor.robot_radius_m, r.squared_jerk_m2_s5);
  std::printf(
      "replanning ticks %d, braking fallbacks %d, re-initialisations %d; tracking error mean %.3f m, max "
      "%.3f m\n",
      r.ticks, r.fallback_ticks, r.resets, r.mean_tracking_error_m, r.max_tracking_error_m);
  std::printf(
      "mean ms per step: scroll %.3f, occupancy %.3f (per frame, %d frames), EDT %.3f, planning %.3f "
      "(per tick)\n",
      r.times.scroll_ms, r.times.occupancy_ms, r.times.frames, r.times.edt_ms, r.times.plan_ms);

  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) {
    std::fprintf(stderr, "fly: cannot create %s: %s\n", o.out.c_str(), ec.message().c_str());
    return 1;
  }
  const std::string svg = (fs::path(o.out) / "flight.svg").string();
  char title[256];
  std::snprintf(title, sizeof title, "%s, %s, v_max %.1f m/s: %s", c.map.c_str(), c.planner.c_str(),
                c.max_velocity_m_s, std::string(sim::toString(m.outcome)).c_str());
  std::ofstream path_csv(fs::path(o.out) / "path.csv"), trees_csv(fs::path(o.out) / "trees.csv"),
      json(fs::path(o.out) / "summary.json");
  path_csv << "time_s,x_m,y_m,z_m,tracking_error_m\n";
  for (std::size_t k = 0; k < r.path_m.size(); ++k) {
    path_csv << k / c.camera_rate_hz << ',' << r.path_m[k].x() << ',' << r.path_m[k].y() << ','
             << r.path_m[k].z() << ',' << r.tracking_error_m[k] << '\n';
  }
  std::ofstream ticks_csv(fs::path(o.out) / "ticks.csv");
  ticks_csv << "time_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s,field_distance_m,true_clearance_m,fallback,"
               "planned_clearance_m,cost_smoothness,cost_endpoint,cost_collision,cost_limits,evaluations,"
               "plan_end_x_m,"
               "plan_end_y_m,plan_end_z_m\n";
  for (const flight::TickRecord& k : r.tick_log) {
    ticks_csv << k.time_s << ',' << k.position_m.x() << ',' << k.position_m.y() << ',' << k.position_m.z()
              << ',' << k.velocity_m_s.x() << ',' << k.velocity_m_s.y() << ',' << k.velocity_m_s.z() << ','
              << k.field_distance_m << ',' << k.true_clearance_m << ','
              << planning::fallbackReasonName(k.fallback) << ',' << k.planned_clearance_m << ','
              << k.cost.smoothness << ',' << k.cost.endpoint << ',' << k.cost.collision << ','
              << k.cost.limits << ',' << k.evaluations << ',' << k.plan_end_m.x() << ',' << k.plan_end_m.y()
              << ',' << k.plan_end_m.z() << '\n';
  }
  flight::writeTreesCsv(trees_csv, forest.value());
  std::ofstream section_csv(fs::path(o.out) / "section.csv");
  flight::writeSectionCsv(section_csv, forest.value(), r.mission.start_m.z());
  if (!forest.value().isOctomap()) {
    if (Status s = sim::saveWorld((fs::path(o.out) / "forest.world").string(), forest.value()); !s) {
      std::fprintf(stderr, "fly: %s\n", s.message().c_str());
      return 1;
    }
  }

  json << "{\"map\": \"" << c.map << "\", \"planner\": \"" << c.planner
       << "\", \"max_velocity_m_s\": " << c.max_velocity_m_s << ", \"altitude_m\": " << c.mission.altitude_m
       << ", \"goal_m\": [" << r.mission.goal_m.x() << ", " << r.mission.goal_m.y() << ", "
       << r.mission.goal_m.z() << "]"
       << ", \"outcome\": \"" << sim::toString(m.outcome) << "\", \"time_s\": " << m.outcome_time_s
       << ", \"path_length_m\": " << m.path_length_m
       << ", \"min_tree_clearance_m\": " << m.min_tree_clearance_m
       << ", \"squared_jerk_m2_s5\": " << r.squared_jerk_m2_s5 << ", \"ticks\": " << r.ticks
       << ", \"fallback_ticks\": " << r.fallback_ticks << ", \"mean_ms\": {\"scroll\": " << r.times.scroll_ms
       << ", \"occupancy\": " << r.times.occupancy_ms << ", \"edt\": " << r.times.edt_ms
       << ", \"planning\": " << r.times.plan_ms << "}}\n";
  if (!writeSvg(svg, forest.value(), r, c.mission.altitude_m, title) || !path_csv || !trees_csv ||
      !section_csv || !json) {
    std::fprintf(stderr, "fly: writing into %s failed\n", o.out.c_str());
    return 1;
  }
  std::printf("\nwrote %s (top-down plot), path.csv, ticks.csv, trees.csv, section.csv, %ssummary.json\n",
              svg.c_str(), forest.value().isOctomap() ? "" : "forest.world, ");
  return r.success() ? 0 : 3;
}

}  // namespace

void addFlyCommand(CLI::App& app, std::function<int()>* run) {
  static FlyOptions o;
  flight::FlightConfig& c = o.config;
  auto* cmd = app.add_subcommand("fly",
                                 "Fly one generated forest: sensing, mapping, EDT and planning in simulated "
                                 "time; writes a top-down plot");
  cmd->add_option("--map", c.map,
                  "Map spec: uniform64 | uniform256 | multires64L3 | multires64x32L3 [@cell_m]")
      ->capture_default_str();
  cmd->add_option("--planner", c.planner, "ewok | guided | safe")->capture_default_str();
  cmd->add_option("--velocity", c.max_velocity_m_s, "Maximum velocity, m/s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 20.0));
  cmd->add_option("--density", c.forest.density_per_m2, "Trees per square metre")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--seed", c.forest.seed, "Forest seed")->capture_default_str();
  addTreesOption(cmd, &c.forest.trees);
  cmd->add_option("--world", c.world,
                  "Fly this world instead of a generated forest: a Gazebo world of forest_gen (.world, .sdf) "
                  "or an OctoMap (.bt)");
  cmd->add_option("--mission-seed", c.mission.seed, "Seed of the start-goal line")->capture_default_str();
  cmd->add_option("--camera", o.camera, "sgbm | noisy | ideal")->capture_default_str();
  cmd->add_option("--camera-seed", c.camera.seed, "Seed of the camera's noise")->capture_default_str();
  cmd->add_option("--camera-rate", c.camera_rate_hz, "Camera and mapping rate, Hz")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 200.0));
  cmd->add_flag("--delay-plans", c.delay_plans, "Commit each plan after its measured compute time");
  addYawOption(cmd, &o.yaw);
  addDepthFilterOption(cmd, &o.depth_filter);
  addPlanRateOption(cmd, &o.plan_rate);
  cmd->add_option("--robot-radius", c.monitor.robot_radius_m, "Collision radius of the outcome, m")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  cmd->add_option("--out", o.out, "Output directory")->capture_default_str();
  cmd->add_flag("--quiet", o.quiet, "No progress lines");
  cmd->callback([run] { *run = [] { return runFly(o); }; });
}

}  // namespace scrollgrid::tools
