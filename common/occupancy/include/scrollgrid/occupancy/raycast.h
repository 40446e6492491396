#pragma once
// The three ray casters of thesis appendix A on the multiresolution geometry.

#include <string_view>

#include "scrollgrid/base/status.h"
#include "scrollgrid/grid/geometry.h"

namespace scrollgrid::occupancy {

enum class RayCaster : std::uint8_t {
  kFinestBresenham,         // A.1: integer Bresenham on the finest lattice, each cell mapped to its owner
  kMultiresBresenham,       // A.2: Bresenham restarted on each coarser lattice when leaving a level
  kMultiresVoxelTraversal,  // A.3: Amanatides-Woo traversal switching level when leaving a window
};

std::string_view toString(RayCaster caster);
Result<RayCaster> parseRayCaster(std::string_view name);

// Visits, in order from the origin, the cells (each at its owner level) the ray from origin_m to end_m
// passes through, the end cell excluded: visit(int level, const grid::Index3& cell). A cell may be
// visited more than once in a row. Returns true when end_m lies inside the outer window, and then
// *end_level and *end_cell name its owner cell (the caller marks it a hit). An end outside the outer
// window is clipped at its boundary and every cell up to the boundary is visited (a free ray).
// Precondition: origin_m lies inside the finest level.
template <class Visitor>
bool castRay(const grid::Geometry& geometry, RayCaster caster, const grid::Point3& origin_m,
             const grid::Point3& end_m, Visitor&& visit, int* end_level, grid::Index3* end_cell);

}  // namespace scrollgrid::occupancy

#include "scrollgrid/occupancy/impl/raycast_inl.h"
