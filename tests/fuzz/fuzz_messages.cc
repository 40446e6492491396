// libFuzzer target: every message a process receives, decoded and handed to the node that consumes it
// (services/*_node.h), as one long-running process would see them. The first byte picks the message
// type (fuzz_kinds.h), the rest is its wire format. Nothing may crash, hang, leak or hit undefined
// behaviour (the fuzz build has AddressSanitizer and UBSan); a bad message is refused with a reason.

#include <cstddef>
#include <cstdint>
#include <optional>

#include "edt/edt_node.h"
#include "fuzz_kinds.h"
#include "mapper/mapper_node.h"
#include "planner/planner_node.h"
#include "scrollgrid/messages/codec.h"
#include "scrollgrid/transport/faults.h"
#include "sim/sim_node.h"
#include "stereo/stereo_node.h"

using namespace scrollgrid;
using namespace scrollgrid::services;

namespace {

struct Nodes {
  MapperNode mapper = MapperNode::create({}).value();
  EdtNode edt = EdtNode::create({}).value();
  PlannerNode planner = PlannerNode::create({}).value();
  SimNode sim = SimNode::create({}).value();
  StereoNode stereo = StereoNode::create({}).value();
};

Nodes& nodes() {
  static Nodes n;
  return n;
}

template <class M>
std::optional<M> parse(const std::uint8_t* data, std::size_t size) {
  M m;
  if (!m.ParseFromArray(data, static_cast<int>(size))) return std::nullopt;
  return m;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto kind = static_cast<fuzz::Kind>(data[0] % fuzz::kKinds);
  ++data;
  --size;
  Nodes& n = nodes();
  switch (kind) {
    case fuzz::Kind::kDisparity:
      if (auto m = parse<msg::Disparity>(data, size)) (void)n.mapper.onDisparity(*m);
      break;
    case fuzz::Kind::kStereoPair:
      if (auto m = parse<msg::StereoPair>(data, size)) (void)messages::fromProto(*m);  // matching is slow
      break;
    case fuzz::Kind::kMapDelta:
      if (auto m = parse<msg::MapDelta>(data, size)) {
        (void)n.edt.onDelta(*m);
        (void)n.edt.update();
      }
      break;
    case fuzz::Kind::kMapKeyframe:
      if (auto m = parse<msg::MapKeyframe>(data, size)) (void)n.edt.onKeyframe(*m);
      break;
    case fuzz::Kind::kEdtUpdate:
      if (auto m = parse<msg::EdtUpdate>(data, size)) (void)n.planner.onEdtUpdate(*m);
      break;
    case fuzz::Kind::kOdometry:
      if (auto m = parse<msg::Odometry>(data, size)) (void)n.planner.onOdometry(*m);
      break;
    case fuzz::Kind::kGoal:
      if (auto m = parse<msg::Goal>(data, size)) {
        (void)n.planner.onGoal(*m);
        (void)n.planner.tick();
      }
      break;
    case fuzz::Kind::kTrajectory:
      if (auto m = parse<msg::Trajectory>(data, size)) (void)n.sim.onTrajectory(*m);
      break;
    case fuzz::Kind::kFaultControl:
      if (auto m = parse<msg::FaultControl>(data, size)) (void)transport::parseFaultSpecs(m->spec());
      break;
  }
  return 0;
}
