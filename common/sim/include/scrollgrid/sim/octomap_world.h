#pragma once
// Worlds read from OctoMap binary trees (.bt, e.g. forest_gen's octomaps): the occupied leaves as
// axis-aligned boxes, plus the measurements and voxelisation used to compare them with other worlds.
// liboctomap is a private dependency of scrollgrid_sim: no octomap type appears here.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::sim {

// An axis-aligned box, half-open: a point p is inside when min_m <= p < max_m on every axis, so a point
// on a face shared by two neighbouring boxes belongs to exactly one of them.
struct Box {
  Eigen::Vector3d min_m{0.0, 0.0, 0.0};
  Eigen::Vector3d max_m{0.0, 0.0, 0.0};
  bool contains(const Eigen::Vector3d& p_m) const {
    return (p_m.array() >= min_m.array()).all() && (p_m.array() < max_m.array()).all();
  }
};

struct OctomapWorld {
  double resolution_m = 0.1;  // the tree's finest leaf edge
  // One box per occupied leaf, in the tree's leaf order: finest leaves are resolution_m cubes, pruned
  // coarse leaves (a whole occupied subtree merged into one node) stay one big box each.
  std::vector<Box> occupied;
  // The metric bounding box of all leaves, free and occupied: octree->getMetricMin/Max's box, computed
  // from the leaves' keys in double (octomap's goes through float coordinates), so it lies exactly on
  // multiples of resolution_m like the boxes.
  Box bounds;
  std::size_t leaves = 0;  // all leaves, free and occupied
};

// Reads an OctoMap binary tree (.bt of an OcTree). Occupied is the tree's own rule (isNodeOccupied, its
// occupancy threshold; in a .bt every leaf is stored as clamped free or clamped occupied). The header
// and the whole node stream are validated before octomap sees them; an error names the file and what
// is wrong with it: a missing or unreadable file, not a .bt (first line), a .ot (full-data) file, a
// tree type other than OcTree, a bad or missing size / res (res must lie in (0, 10] m), a truncated or
// over-long node stream, a node count different from `size`, nodes deeper than the tree's 16 levels,
// zero occupied leaves, non-finite bounds. Never a partial world.
Result<OctomapWorld> readOctomap(const std::string& path);

// The same on a .bt file's bytes in memory; name_for_errors stands for the file in the messages.
Result<OctomapWorld> parseOctomap(std::string_view bytes, std::string_view name_for_errors);

// Share in [0, 1] of the 2D cells (edge resolution_m, tiling the bounds' xy) whose voxel at height z_m
// is occupied. The voxels at z_m are those of the tree's grid (layer boundaries at integer multiples of
// resolution_m) whose closed extent [k res, (k + 1) res] holds z_m: the one layer containing z_m, or the
// two layers touching it when z_m lies on a boundary (within 1e-6 cells), as the README's heights
// 0.6 ... 3.0 m do at 0.1 m; a cell counts when either is occupied. This "layer around h" is the rule
// that reproduces forest_gen's README table (octomap_world_test.cc; the layer above alone or the layer
// below alone give 2.9 / 4.5 / 9.2 / 14.9 / 24.0 % and 2.7 / 3.7 / 8.3 / 14.0 / 23.3 % against
// 3.0 / 5.2 / 12.7 / 21.6 / 36.7 %). A voxel is occupied when its centre lies in an occupied box
// (voxelise), counted without a dense grid (a union of the boxes' cell rectangles, O(n log n) in the
// boxes of the layers), so a world of huge coarse leaves costs no memory. 0 when the bounds hold no cell.
double occupiedAreaShare(const OctomapWorld& world, double z_m);

// Cells per axis of voxelise's grid: n_i = ceil((box.max_m_i - box.min_m_i) / cell_m) (a whole
// number of cells within 1e-9 counts as whole; 0 for an empty or inverted extent). cell_m must be > 0
// and the grid at most 2^31 cells (programmer errors: CHECK).
Eigen::Vector3i voxeliseDims(const Box& box, double cell_m);

// Dense occupancy of the grid of cubes of edge cell_m from box.min_m (dims voxeliseDims(box, cell_m)),
// x fastest: cell (i, j, k) is at index i + n_x (j + n_y k), its centre at box.min_m + (i + 0.5, j + 0.5,
// k + 0.5) cell_m, and it is 1 when that centre lies in an occupied box of the world (Box::contains),
// else 0. The last cells may reach past box.max_m when the extent is not a whole number of cells.
std::vector<std::uint8_t> voxelise(const OctomapWorld& world, const Box& box, double cell_m);

}  // namespace scrollgrid::sim
