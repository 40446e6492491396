// libFuzzer target: OctoMap .bt bytes (common/sim octomap_world). parseOctomap must read them or refuse
// them with a reason, never crash, hang or hand octomap a stream it would misread (reading past the end,
// nodes below depth 16). A world it returns must hold: at least one occupied box, every box non-empty,
// finite and inside the bounds, no more occupied boxes than leaves; the area share lies in [0, 1].

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "scrollgrid/sim/octomap_world.h"

namespace {

// forest_gen's maps are 5-62 KB; larger inputs only make executions slower (the checks are linear).
constexpr std::size_t kMaxBytes = 256 * 1024;

void require(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size > kMaxBytes) return 0;
  using namespace scrollgrid::sim;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const scrollgrid::Result<OctomapWorld> read = parseOctomap(bytes, "fuzz input");
  if (!read) {
    require(!read.status().message().empty());
    return 0;
  }
  const OctomapWorld& world = read.value();
  require(world.resolution_m > 0.0 && world.resolution_m <= 10.0);
  require(!world.occupied.empty() && world.occupied.size() <= world.leaves);
  require(world.bounds.min_m.allFinite() && world.bounds.max_m.allFinite());
  for (const Box& b : world.occupied) {
    require(b.min_m.allFinite() && b.max_m.allFinite());
    require((b.min_m.array() < b.max_m.array()).all());
    require((b.min_m.array() >= world.bounds.min_m.array()).all());
    require((b.max_m.array() <= world.bounds.max_m.array()).all());
  }
  for (double z_m : {0.0, 1.0, 1.05}) {
    const double share = occupiedAreaShare(world, z_m);
    require(share >= 0.0 && share <= 1.0);
  }
  // A small dense grid around the origin (at most 40^3 cells whatever the resolution).
  const Box window{{-2.0, -2.0, -2.0}, {2.0, 2.0, 2.0}};
  (void)voxelise(world, window, 0.1);
  return 0;
}
