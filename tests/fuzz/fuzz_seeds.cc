// Writes the seed corpora of the fuzz targets from real messages: a short flight of the nodes (sim,
// mapper, edt, planner) and a rendered stereo pair, each message prefixed by its kind (fuzz_kinds.h).
//
//   fuzz_seeds OUT_DIR        -> OUT_DIR/messages/*, OUT_DIR/config/*, OUT_DIR/bulk/*

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "edt/edt_node.h"
#include "fuzz_kinds.h"
#include "mapper/mapper_node.h"
#include "planner/planner_node.h"
#include "sim/sim_node.h"

using namespace scrollgrid;
using namespace scrollgrid::services;
namespace fs = std::filesystem;

namespace {

void write(const fs::path& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

void writeMessage(const fs::path& dir, const std::string& name, fuzz::Kind kind,
                  const google::protobuf::Message& m) {
  write(dir / name, std::string(1, static_cast<char>(kind)) + m.SerializeAsString());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];
  for (const char* d : {"messages", "config", "bulk"}) fs::create_directories(out / d);
  const fs::path msgs = out / "messages";

  SimNodeConfig sc;
  sc.forest.side_m = 20.0;
  sc.forest.density_per_m2 = 0.05;
  sc.camera.mode = sim::DisparityMode::kNoisy;
  SimNode sim = SimNode::create(sc).value();
  MapperNode mapper = MapperNode::create({}).value();
  EdtNode edt = EdtNode::create({}).value();
  PlannerNode planner = PlannerNode::create({}).value();
  const msg::Goal goal = sim.goal(0);
  writeMessage(msgs, "goal", fuzz::Kind::kGoal, goal);
  (void)planner.onGoal(goal);
  for (int k = 0; k < 6; ++k) {
    sim.advanceTo(0.05 * k);
    const msg::Odometry odom = sim.odometry();
    (void)planner.onOdometry(odom);
    const msg::Disparity image = sim.renderDisparity();
    MapperOutput mo = mapper.onDisparity(image).value();
    (void)edt.onDelta(mo.delta);
    if (k == 0) {
      const msg::MapKeyframe kf = mapper.keyframe(image.header().stamp_ns());
      writeMessage(msgs, "keyframe", fuzz::Kind::kMapKeyframe, kf);
      (void)edt.onKeyframe(kf);
    }
    std::optional<msg::EdtUpdate> u = edt.update();
    if (u) (void)planner.onEdtUpdate(*u);
    std::optional<msg::Trajectory> t = planner.tick();
    const std::string n = std::to_string(k);
    if (k == 0 || k == 5) {
      writeMessage(msgs, "odometry" + n, fuzz::Kind::kOdometry, odom);
      writeMessage(msgs, "disparity" + n, fuzz::Kind::kDisparity, image);
      writeMessage(msgs, "delta" + n, fuzz::Kind::kMapDelta, mo.delta);
      if (u) writeMessage(msgs, "edt_update" + n, fuzz::Kind::kEdtUpdate, *u);  // full at 0, a patch later
      if (t) writeMessage(msgs, "trajectory" + n, fuzz::Kind::kTrajectory, *t);
    }
  }
  SimNodeConfig pairs = sc;
  pairs.camera.mode = sim::DisparityMode::kSgbm;
  SimNode stereo_sim = SimNode::create(pairs).value();
  stereo_sim.advanceTo(0.0);
  writeMessage(msgs, "stereo_pair", fuzz::Kind::kStereoPair, stereo_sim.renderStereoPair());
  msg::FaultControl fc;
  fc.set_process("edt");
  fc.set_spec("map_delta:drop=0.3,burst=10;*:delay_ms=2,jitter_ms=1");
  writeMessage(msgs, "fault_control", fuzz::Kind::kFaultControl, fc);

  write(out / "config" / "pipeline.yaml",
        "faults:\n  map_delta: {drop: 0.1, burst: 10}\nedt:\n  rate_hz: 10\n  faults:\n    '*': {delay_ms: "
        "2}\n");
  write(out / "config" / "spec", "map_delta:drop=0.3,burst=10;edt_update:corrupt=0.1,truncate=0.1,seed=3");
  write(out / "config" / "grid", "multires64x32L3@0.15");
  // fuzz_bulk: slot, generation, size, crc and the segment bytes to overwrite (fuzz_bulk.cc).
  write(out / "bulk" / "valid", std::string(32, '\0'));
  std::printf("seeds written to %s\n", out.c_str());
  return 0;
}
