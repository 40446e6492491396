// libFuzzer target: Gazebo SDF world files (common/sim world_file). The input is parsed as a forest_gen
// world; it must be read or refused with a message naming the document, never crash. What is read must
// survive formatWorld -> parseWorld bit for bit. Seeds: the ten forest_gen worlds (tools/fuzz.sh).

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "scrollgrid/sim/world_file.h"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "world_file_fuzz: %s\n", what);
  std::abort();
}

bool sameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using scrollgrid::sim::TreePlacement;
  const std::string_view xml(reinterpret_cast<const char*>(data), size);
  const scrollgrid::Result<std::vector<TreePlacement>> trees = scrollgrid::sim::parseWorld(xml, "fuzz.world");
  if (!trees) {
    if (trees.status().message().rfind("fuzz.world", 0) != 0) fail("message does not start with the name");
    return 0;
  }
  if (trees.value().empty()) fail("an empty tree list was accepted");
  const scrollgrid::Result<std::vector<TreePlacement>> again =
      scrollgrid::sim::parseWorld(scrollgrid::sim::formatWorld(trees.value()), "formatted");
  if (!again) fail(again.status().message().c_str());
  if (again.value().size() != trees.value().size()) fail("round trip changed the number of trees");
  for (std::size_t i = 0; i < trees.value().size(); ++i) {
    const TreePlacement& a = trees.value()[i];
    const TreePlacement& b = again.value()[i];
    if (a.mesh != b.mesh || !sameBits(a.position_m.x(), b.position_m.x()) ||
        !sameBits(a.position_m.y(), b.position_m.y()) || !sameBits(a.yaw_rad, b.yaw_rad) ||
        !sameBits(a.scale, b.scale))
      fail("round trip changed a tree");
  }
  return 0;
}
