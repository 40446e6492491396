#pragma once
// The pipeline's nodes chained in one process through their serialized messages, at the pipeline's
// rates, with the transport's fault injection (transport/faults.h) on each data link: the deterministic
// twin of the multi-process pipeline (deploy/supervisord.conf) for tests and `scrollgrid faults`.
//
//   sim --disparity--> mapper --map_delta, map_keyframe--> edt --edt_update--> planner --trajectory--> sim
//   sim --odometry--> planner
//   mapper --map_delta, map_keyframe--> planner (its occupancy mirror: a planner with a safe stop)
// The requests (keyframe_request, field_request) are calls, as small reliable messages would be. Links
// are named by their topic's last part, as in SCROLLGRID_FAULTS.

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "edt/edt_node.h"
#include "mapper/mapper_node.h"
#include "planner/planner_node.h"
#include "scrollgrid/transport/faults.h"
#include "sim/sim_node.h"

namespace scrollgrid::services {

struct ChainConfig {
  SimNodeConfig sim;
  MapperConfig mapper;
  EdtNodeConfig edt;
  PlannerNodeConfig planner;
  double camera_hz = 20.0;
  int edt_every = 2;                                   // camera frames per EDT run (10 Hz)
  int planner_every = 10;                              // camera frames per replanning tick (2 Hz)
  std::map<std::string, transport::FaultSpec> faults;  // link -> spec ("*": every link without its own)
  double faults_from_s = 0.0;                          // faults apply in [from, until) of simulated time
  double faults_until_s = std::numeric_limits<double>::infinity();
  double timeout_s = 120.0;
  Status validate() const;
};

struct ChainReport {
  sim::RunOutcome outcome = sim::RunOutcome::kInProgress;
  double time_s = 0.0;
  std::map<std::string, transport::FaultCounters> injected;  // per link
  std::uint64_t undecodable = 0;  // payloads the faults damaged past parsing (dropped, as a Bus does)
  std::uint64_t rejected = 0;     // messages a node refused (its own stats say why)
  std::vector<double> resync_s;   // each loss of sync of the EDT: from the gap to in sync again
  double out_of_sync_s = 0.0;     // simulated time the EDT spent out of sync after its first sync
  std::uint64_t ticks = 0, fallback_ticks = 0;  // replanning ticks, and those that braked
  std::uint64_t full_field_requests = 0;        // ticks on which the planner asked for a full field
};

// How far the EDT and the planner are from what the mapper's grid implies (NodeChain::checkSync).
struct SyncCheck {
  bool edt_synced = false;            // not waiting for a keyframe
  long long state_differences = -1;   // active cells whose state differs between mirror and mapper (-1:
                                      // the grids are at different offsets)
  double max_distance_error_m = 0.0;  // EDT distances against a batch EDT of the mapper's grid
  long long planner_differences = 0;  // active cells where the planner's field differs from the EDT's
  bool ok() const {
    return edt_synced && state_differences == 0 && max_distance_error_m < 1e-5 && planner_differences == 0;
  }
};

class NodeChain {
 public:
  static Result<NodeChain> create(const ChainConfig& config);

  // One camera frame: the simulator advances, then every node does its part of the frame.
  sim::RunOutcome step();
  // Steps until the flight's outcome is decided (success, collision or timeout).
  const ChainReport& run();
  double timeS() const { return static_cast<double>(frame_) / config_.camera_hz; }
  int frame() const { return frame_; }

  SimNode& sim() { return sim_; }
  MapperNode& mapper() { return mapper_; }
  EdtNode& edt() { return edt_; }
  PlannerNode& planner() { return planner_; }
  // Replaces the planner process (a swap or a restart): the new one has no field and no odometry yet.
  void replacePlanner(PlannerNode planner) { planner_ = std::move(planner); }
  // Replaces the mapper (a restart: empty grid, a new epoch).
  void replaceMapper(MapperNode mapper) { mapper_ = std::move(mapper); }
  const ChainReport& report() const { return report_; }
  // Compares the EDT's mirror with the mapper's grid, the EDT's distances with a batch EDT of that grid,
  // and the planner's field with the EDT's (costs a batch EDT).
  SyncCheck checkSync() const;

 private:
  NodeChain(ChainConfig config, SimNode sim, MapperNode mapper, EdtNode edt, PlannerNode planner)
      : config_(std::move(config)),
        sim_(std::move(sim)),
        mapper_(std::move(mapper)),
        edt_(std::move(edt)),
        planner_(std::move(planner)) {}

  struct Link {
    std::optional<transport::FaultInjector> faults;
    std::uint64_t seq = 0;
  };
  // Serializes m, passes it through the link's faults and hands what comes out, parsed, to deliver.
  template <class M, class Deliver>
  void send(const std::string& link, const M& m, Deliver&& deliver);

  ChainConfig config_;
  SimNode sim_;
  MapperNode mapper_;
  EdtNode edt_;
  PlannerNode planner_;
  std::map<std::string, Link> links_;
  int frame_ = 0;
  std::uint64_t goal_seq_ = 1;
  bool edt_was_synced_ = false;
  std::optional<double> sync_lost_at_s_;
  ChainReport report_;
};

}  // namespace scrollgrid::services
