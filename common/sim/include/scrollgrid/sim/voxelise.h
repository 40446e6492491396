#pragma once
// Voxelisations of mesh worlds on the dense grids of octomap_world.h (voxeliseDims(box, cell_m) cells,
// x fastest: cell (i, j, k) at index i + n_x (j + n_y k), its box [min + (i, j, k) cell, min + (i + 1,
// j + 1, k + 1) cell]), so that a mesh forest and one of forest_gen's octomaps compare cell by cell:
//  - touched: a cell is occupied when a triangle meets its closed box (exact separating-axis test). This
//    is what the README's mesh row counts ("cells touched by a triangle").
//  - generator rule: what rotors_simulator's gazebo_octomap_plugin did to make forest_gen's octomaps. A
//    cell is occupied when one of the three axis-aligned segments of length cell_m through its centre
//    (centre +- cell_m / 2 along x, along y, along z) crosses a triangle or Gazebo's ground plane
//    (GeneratorParams; over a box from z = 0 the whole bottom layer); then free space is flood-filled
//    (6-connected, inside the grid) from two seeds, the cells holding the box's xy centre + cell_m / 2 in
//    the top and in the bottom layer (a seed in an occupied cell fills nothing), and every free cell that
//    was not reached is set occupied (enclosed space: the trunks' hollow interiors). When both seeds are
//    occupied everything becomes occupied, as in forest_gen's degenerate forest6.bt.
// Both iterate over each triangle's cells (the cells its world bounding box meets) rather than over each
// cell's candidate triangles: the same pairs, found without a per-cell BVH query. A segment through a
// cell's centre lies inside the cell's closed box, so only these pairs can decide either rule.
// Plus the comparison of two grids (IoU) and the occupied area share of a height layer.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/sim/forest.h"
#include "scrollgrid/sim/mesh_scene.h"
#include "scrollgrid/sim/octomap_world.h"
#include "scrollgrid/sim/tree_mesh.h"

namespace scrollgrid::sim {

// ---------------------------------------------------------------------------------------------------
// Primitive tests

// Whether the triangle and the closed axis-aligned box (centre, half extents >= 0) share a point: the
// separating axis test over the box's three face normals, the triangle's normal and the nine cross
// products of box axes with triangle edges (Akenine-Moller, "Fast 3D triangle-box overlap testing",
// 2001). Touching counts as overlap; a degenerate (zero-area) triangle is tested as the segment or point
// it is.
bool triangleBoxOverlap(const Triangle& tri, const Eigen::Vector3d& centre_m, const Eigen::Vector3d& half_m);

// Whether the closed segment centre_m +- half_length_m along the axis (0 x, 1 y, 2 z) meets the triangle:
// the segment's line pierces the triangle's projection on the other two axes (edges included) within the
// segment. A triangle parallel to the axis (zero projected area) is never met.
bool axisSegmentHitsTriangle(const Triangle& tri, const Eigen::Vector3d& centre_m, int axis,
                             double half_length_m);

// ---------------------------------------------------------------------------------------------------
// Voxelisations (grids of voxeliseDims(box, cell_m) cells, 1 occupied, 0 free)

// The world triangles of the scene's instances (world = Rz(yaw) s model + (x, y, 0), as MeshScene places
// them) whose bounding boxes meet the closed region, instance by instance in the models' triangle order.
// The scene's boxes are not triangles and are left out.
std::vector<Triangle> worldTriangles(const MeshScene& scene, const Box& region);

// touched over world triangles, over a scene (its instances' triangles, and its boxes, e.g. an OctoMap
// world's leaves, as solids: a cell counts when its interior overlaps a box's interior) and over a
// forest: mesh trees and OctoMap leaves through the scene, cone trees by the exact rule of
// voxeliseConeTrees.
std::vector<std::uint8_t> voxeliseTouched(const std::vector<Triangle>& triangles, const Box& box,
                                          double cell_m);
std::vector<std::uint8_t> voxeliseTouched(const MeshScene& scene, const Box& box, double cell_m);
std::vector<std::uint8_t> voxeliseTouched(const Forest& forest, const Box& box, double cell_m);

// Cone trees (Tree's fields: the trunk the solid cylinder rho <= trunk_radius_m, 0 <= z <= height_m; the
// crown the solid cone rho <= crown_radius_m (h - z) / (h - crown_base_m), crown_base_m <= z <= h): a cell
// counts when its closed box meets the solid. Exact: the cone's horizontal sections shrink with height, so
// the box meets the crown exactly when the box's xy rectangle comes within the section's radius at the
// lowest height the box and the crown share (likewise for the trunk at any shared height).
std::vector<std::uint8_t> voxeliseConeTrees(const std::vector<Tree>& trees, const Box& box, double cell_m);

struct GeneratorParams {
  // Gazebo's ground plane z = ground_z_m, collision geometry in forest_gen's worlds: a vertical segment
  // that reaches it (closed, within 1e-9 cells) meets it. Over a box from z = 0 the bottom layer's
  // segments end on the plane, so the whole bottom layer is occupied (as in every forest_gen octomap)
  // and the bottom seed is always blocked.
  bool ground_plane = true;
  double ground_z_m = 0.0;
};

// The first step of the generator rule alone: the cells one of whose three centre segments meets a
// triangle (scene boxes: a segment whose open extent overlaps a box's interior), or the ground plane.
std::vector<std::uint8_t> voxeliseSegments(const std::vector<Triangle>& triangles, const Box& box,
                                           double cell_m, const GeneratorParams& params = {});
std::vector<std::uint8_t> voxeliseSegments(const MeshScene& scene, const Box& box, double cell_m,
                                           const GeneratorParams& params = {});

// The flood fill's two seeds (cell indices), top layer first: the cell holding the box's xy centre +
// cell_m / 2 (clamped into the grid), in the grid's top layer (k = n_z - 1) and in its bottom layer (0).
std::array<Eigen::Vector3i, 2> generatorSeeds(const Box& box, double cell_m);

struct FloodFillStats {
  std::size_t reached = 0;   // free cells reached from the seeds
  std::size_t enclosed = 0;  // free cells not reached, now occupied
  int seeds_blocked = 0;     // seeds that lay in occupied cells (0, 1 or 2)
};

// The second step: flood-fills the free cells (0) of grid (dims) 6-connected from the seeds and sets every
// free cell not reached to occupied (1). A seed outside the grid is a programmer error (CHECK).
FloodFillStats fillEnclosed(std::vector<std::uint8_t>& grid, const Eigen::Vector3i& dims,
                            const std::array<Eigen::Vector3i, 2>& seeds);

// The whole generator rule: voxeliseSegments, then fillEnclosed from generatorSeeds(box, cell_m).
std::vector<std::uint8_t> voxeliseGeneratorRule(const std::vector<Triangle>& triangles, const Box& box,
                                                double cell_m, const GeneratorParams& params = {},
                                                FloodFillStats* stats = nullptr);
std::vector<std::uint8_t> voxeliseGeneratorRule(const MeshScene& scene, const Box& box, double cell_m,
                                                const GeneratorParams& params = {},
                                                FloodFillStats* stats = nullptr);

// ---------------------------------------------------------------------------------------------------
// Comparisons

struct GridOverlap {
  std::size_t a = 0, b = 0;  // occupied cells of each grid
  std::size_t both = 0;      // occupied in both
  std::size_t either = 0;    // occupied in at least one
  // Intersection over union, 1 when neither grid has an occupied cell.
  double iou() const { return either == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(either); }
};
// Grids of different sizes are a programmer error (CHECK).
GridOverlap compareGrids(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b);
double gridIoU(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b);

// Which layers stand for a height z (layer k is [min_z + k cell_m, min_z + (k + 1) cell_m], counted from
// the box's min z; "on a boundary" is within 1e-6 cells of one).
enum class LayerRule {
  kAround,      // occupiedAreaShare's: the layer whose closed extent holds z, both beside a boundary
  kContaining,  // the one half-open layer [k, k + 1) holding z: the layer above a boundary
  kBelow,       // the one half-open layer (k, k + 1] holding z: the layer below a boundary
};

// Share in [0, 1] of the grid's 2D cells (n_x n_y) whose voxel at height z_m is occupied (with two
// layers, either occupied). Layers outside the grid are ignored; 0 when none is inside. For an OctoMap
// voxelised over its bounds (min z 0) kAround equals occupiedAreaShare.
double layerOccupiedShare(const std::vector<std::uint8_t>& grid, const Box& box, double cell_m, double z_m,
                          LayerRule rule = LayerRule::kAround);

// The z extent [box.min z, top] that holds every layer layerOccupiedShare reads (either rule) for heights
// up to max_height_m: the top of the highest of them (a whole number of cells above min z).
double layerTopM(const Box& box, double cell_m, double max_height_m);

}  // namespace scrollgrid::sim
