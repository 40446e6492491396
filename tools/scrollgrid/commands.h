#pragma once
// Subcommands of build/bin/scrollgrid, one file each.

#include <functional>
#include <map>
#include <string>

#include <CLI/CLI.hpp>

#include "scrollgrid/flight/flight.h"
#include "scrollgrid/sim/forest.h"

namespace scrollgrid::tools {

// --trees mesh|cone: the kind of tree of the generated forests (every command that makes forests).
inline void addTreesOption(CLI::App* cmd, sim::TreeKind* kind) {
  static const std::map<std::string, sim::TreeKind> kKinds{{"mesh", sim::TreeKind::kMesh},
                                                           {"cone", sim::TreeKind::kCone}};
  cmd->add_option("--trees", *kind,
                  "Tree kind: mesh (forest_gen's fir models) | cone (trunk and solid cone, harder)")
      ->transform(CLI::CheckedTransformer(kKinds, CLI::ignore_case))
      ->default_str("mesh");
}

// --yaw auto|heading|velocity: where the camera looks (FlightConfig::yaw_along_velocity). auto: along the
// velocity for the safe planner, whose stops must lie in space the camera has seen, else along the
// mission's heading (the thesis's experiments).
inline void addYawOption(CLI::App* cmd, std::string* yaw) {
  cmd->add_option("--yaw", *yaw,
                  "Camera heading: velocity (turns towards the flight) | heading (the mission's) | auto "
                  "(velocity for the safe planner, else heading)")
      ->check(CLI::IsMember({"auto", "heading", "velocity"}))
      ->capture_default_str();
}
inline bool yawAlongVelocity(const std::string& yaw, const std::string& planner) {
  return yaw == "velocity" || (yaw == "auto" && planner == "safe");
}

// --depth-filter auto|on|off: the mapper's filter of the disparities (FlightConfig::max_hit_range_m,
// disparity_min_support, hit_guard). on: obstacles only within kFilterHitRangeM (farther points clear
// their ray up to it), and isolated disparities (fewer than kFilterMinSupport agreeing neighbours)
// dropped: without it the safe planner's route search and stops meet the phantom obstacles of a matcher's
// gross errors and of spurious far matches in the sky; and a hit holds the unknown cells around it
// against the image's misses, so that a branch seen edge-on is not cleared by the rays passing along it
// (docs/results/safe_planner.md). auto: on for the safe planner, else off (the thesis).
// --hit-guard auto|on|off sets the guard alone (auto: as the filter).
inline constexpr double kFilterHitRangeM = 8.0;
inline constexpr int kFilterMinSupport = 2;
struct DepthFilterChoice {
  std::string filter = "auto";
  std::string hit_guard = "auto";
};
inline void addDepthFilterOption(CLI::App* cmd, DepthFilterChoice* choice) {
  cmd->add_option("--depth-filter", choice->filter,
                  "Mapper's disparity filter: on (obstacles within 8 m, isolated disparities dropped, hits "
                  "guard the unknown cells around them) | off | auto (on for the safe planner)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  cmd->add_option("--hit-guard", choice->hit_guard,
                  "A hit holds the unknown cells around it against the image's misses: on | off | auto "
                  "(as --depth-filter)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
}
// Sets config's depth filter from --depth-filter and --hit-guard.
inline void applyDepthFilter(const DepthFilterChoice& choice, flight::FlightConfig* config) {
  const bool on = choice.filter == "on" || (choice.filter == "auto" && config->planner == "safe");
  if (on) {
    config->max_hit_range_m = kFilterHitRangeM;
    config->disparity_min_support = kFilterMinSupport;
  }
  config->hit_guard = choice.hit_guard == "auto" ? on : choice.hit_guard == "on";
}

// --plan-rate auto|HZ: the EDT's and the planner's tick rate (FlightConfig::plan_rate_hz). auto: 10 Hz
// for the safe planner (a refused commit is retried on the next field, docs/PLANNING.md, "The safe
// stop"), else 2 Hz, one tick per knot (REFERENCE.md).
inline void addPlanRateOption(CLI::App* cmd, std::string* rate) {
  cmd->add_option("--plan-rate", *rate, "EDT and replanning rate, Hz, 0.1-50, or auto (10 for safe, else 2)")
      ->check([](const std::string& v) -> std::string {
        if (v == "auto") return "";
        try {
          std::size_t used = 0;
          const double hz = std::stod(v, &used);
          if (used == v.size() && hz >= 0.1 && hz <= 50.0) return "";
        } catch (const std::exception&) {
        }
        return "--plan-rate is auto or a rate in [0.1, 50] Hz, not '" + v + "'";
      })
      ->capture_default_str();
}
inline void applyPlanRate(const std::string& rate, flight::FlightConfig* config) {
  config->plan_rate_hz = rate != "auto" ? std::stod(rate) : config->planner == "safe" ? 10.0 : 2.0;
}

// Each registers its subcommand on app and sets *run to the function that executes it (returns the exit
// code).
void addMemoryCommand(CLI::App& app, std::function<int()>* run);
void addDemoCommand(CLI::App& app, std::function<int()>* run);
void addFlyCommand(CLI::App& app, std::function<int()>* run);
void addTrialsCommand(CLI::App& app, std::function<int()>* run);
void addTimingCommand(CLI::App& app, std::function<int()>* run);
void addLatencyCommand(CLI::App& app, std::function<int()>* run);
void addInjectCommand(CLI::App& app, std::function<int()>* run);
void addFaultsCommand(CLI::App& app, std::function<int()>* run);
void addHealthCommand(CLI::App& app, std::function<int()>* run);
void addGeometryCommand(CLI::App& app, std::function<int()>* run);

}  // namespace scrollgrid::tools
