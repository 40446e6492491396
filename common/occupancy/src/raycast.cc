#include "scrollgrid/occupancy/raycast.h"

#include <array>
#include <string>

namespace scrollgrid::occupancy {
namespace {

constexpr std::array<RayCaster, 3> kAllCasters = {RayCaster::kFinestBresenham, RayCaster::kMultiresBresenham,
                                                  RayCaster::kMultiresVoxelTraversal};

}  // namespace

std::string_view toString(RayCaster caster) {
  switch (caster) {
    case RayCaster::kFinestBresenham:
      return "finest_bresenham";
    case RayCaster::kMultiresBresenham:
      return "multires_bresenham";
    case RayCaster::kMultiresVoxelTraversal:
      return "multires_voxel_traversal";
  }
  return "unknown";
}

Result<RayCaster> parseRayCaster(std::string_view name) {
  std::string valid;
  for (RayCaster caster : kAllCasters) {
    if (name == toString(caster)) return caster;
    if (!valid.empty()) valid += ", ";
    valid += toString(caster);
  }
  return Status::invalid("unknown ray caster '" + std::string(name) + "'; valid names: " + valid);
}

}  // namespace scrollgrid::occupancy
