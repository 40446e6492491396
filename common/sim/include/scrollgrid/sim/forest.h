#pragma once
// Forests as forest_gen makes them (REFERENCE.md): trees placed uniformly and independently over a square,
// one of six kinds scaled by s ~ U(0.3, 1) and turned by a uniform yaw; a ground plane at z = 0. Two kinds
// of tree (TreeKind): forest_gen's own fir meshes (the default), or a vertical trunk cylinder with a solid
// conical crown (a harder forest: the cone through the branch tips blocks five to eight times the air at
// flight height). A forest may also be an OctoMap's occupied leaves. Exact clearance and ray queries
// against this true geometry.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::sim {

using Point3 = Eigen::Vector3d;

// One tree. For a cone tree the fields below are its geometry; for a mesh tree they are measured from its
// model at its scale (TreeModel): the trunk radius, the top, the lowest branch and the widest reach (the
// model lies inside the cylinder of that radius), used where a simple shape is enough.
struct Tree {
  Eigen::Vector2d position_m{0.0, 0.0};
  double trunk_radius_m = 0.3;
  double height_m = 12.0;       // top of trunk and crown
  double crown_base_m = 2.0;    // crown from here to height_m
  double crown_radius_m = 3.0;  // at the crown base, narrowing linearly to 0 at the top
  int shape = 0;         // index into the six shapes, or of the mesh model (Tree1 ... Tree6) of a mesh tree
  double scale = 1.0;    // s of the shape this tree was made from
  double yaw_rad = 0.0;  // uniform, as forest_gen; the geometry is symmetric, the bark texture is not

  // Radius of the tree's horizontal cross-section at height z_m (trunk or crown, whichever is wider); 0
  // above.
  double radiusAtHeightM(double z_m) const;
};

// The six tree shapes at scale 1 (height, trunk radius, crown base, crown radius in metres).
struct TreeShape {
  double height_m, trunk_radius_m, crown_base_m, crown_radius_m;
};
inline constexpr int kNumTreeShapes = 6;
const TreeShape& treeShape(int index);

enum class TreeKind { kMesh, kCone };
std::string_view toString(TreeKind kind);  // "mesh", "cone"
Result<TreeKind> parseTreeKind(std::string_view name);

struct ForestParams {
  TreeKind trees = TreeKind::kMesh;
  double side_m = 50.0;         // square [0, side] x [0, side]
  double density_per_m2 = 0.1;  // trees per square metre
  double min_scale = 0.3;
  double max_scale = 1.0;
  std::uint64_t seed = 1;
  // false (forest_gen): exactly round(side^2 * density) trees. true: the count is Poisson with that mean,
  // which makes the positions a homogeneous Poisson process over the square.
  bool poisson_count = false;
  Status validate() const;
};

enum class SurfaceKind { kGround, kTrunk, kCrown };

struct RayHit {
  double t_m = 0.0;  // distance along the unit ray direction
  SurfaceKind kind = SurfaceKind::kGround;
  int tree = -1;                 // index into trees(), -1 for the ground
  Point3 normal{0.0, 0.0, 1.0};  // outward unit normal at the hit (meaningless for a ray starting inside)
};

class MeshScene;
struct OctomapWorld;

class Forest {
 public:
  static Result<Forest> generate(const ForestParams& params);
  // Cone trees with the geometry in their fields.
  explicit Forest(std::vector<Tree> trees, double side_m);
  // Mesh trees (shape, position, yaw and scale read; the other fields are set from the models); fails when
  // the project's tree models cannot be loaded.
  static Result<Forest> withMeshTrees(std::vector<Tree> trees, double side_m);
  // The occupied leaves of an OctoMap, moved by offset_m (x, y), as the obstacles over [0, side]^2.
  static Forest fromOctomap(const OctomapWorld& world, const Eigen::Vector2d& offset_m, double side_m);
  // A forest of the same kind (and models) holding these trees instead; not for an OctoMap world.
  Forest withTrees(std::vector<Tree> trees) const;
  // The same forest moved by offset_m in x and y (trees or OctoMap leaves alike).
  Forest shifted(const Eigen::Vector2d& offset_m) const;

  TreeKind kind() const { return meshes_ ? TreeKind::kMesh : TreeKind::kCone; }
  bool isOctomap() const { return octomap_; }
  const std::vector<Tree>& trees() const { return trees_; }
  double sideM() const { return side_m_; }
  // The mesh geometry (nullptr for cone trees).
  const MeshScene* meshScene() const { return meshes_.get(); }
  // Signed distance from p to the nearest tree surface (negative inside a cone tree or an OctoMap leaf; a
  // mesh is a surface, its distance unsigned); the ground is not an obstacle here (its clearance is p.z()).
  double clearanceM(const Point3& p) const;
  // Whether some tree surface lies within r_m of p (the same as clearanceM(p) < r_m, sooner).
  bool within(const Point3& p, double r_m) const;
  // Index of the tree nearest to p (by clearanceM), -1 when there are none.
  int nearestTree(const Point3& p) const;
  // Distance along the unit direction dir from origin to the first surface (trees or ground z = 0) within
  // max_range_m, or nullopt. 0 when origin is inside a tree or below the ground.
  std::optional<double> raycast(const Point3& origin, const Point3& dir, double max_range_m) const;
  // The same with what was hit.
  std::optional<RayHit> raycastHit(const Point3& origin, const Point3& dir, double max_range_m) const;
  // raycastHit of n rays from one origin (a camera's), into out[k]; on mesh trees cast in packets.
  void raycastHits(const Point3& origin, const Point3* dirs, std::size_t n, double max_range_m,
                   std::optional<RayHit>* out) const;
  // raycastHit testing every tree, without the spatial index (the oracle of the index in tests).
  std::optional<RayHit> raycastHitBruteForce(const Point3& origin, const Point3& dir,
                                             double max_range_m) const;
  double maxTreeHeightM() const { return max_height_m_; }
  // The trees' cross-section at height z_m as segments in the plane (the triangles of mesh trees and the
  // faces of OctoMap leaves that the plane cuts), for plots; empty for cone trees, whose sections are the
  // discs of Tree::radiusAtHeightM.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> sectionAt(double z_m) const;

 private:
  Forest(std::vector<Tree> trees, double side_m, std::shared_ptr<const MeshScene> meshes, bool octomap);
  void buildIndex();
  // The first hit on a tree part along the ray that comes before best (initially the ground or nothing),
  // found with the index; replaces best.
  struct PartHit;
  void nearestTreePart(const Point3& o, const Point3& d, PartHit& best) const;

  std::vector<Tree> trees_;
  double side_m_ = 50.0;
  double max_height_m_ = 0.0;
  std::shared_ptr<const MeshScene> meshes_;  // mesh trees or OctoMap leaves; shared by copies
  bool octomap_ = false;
  // Uniform 2D grid over the trees: cell (i, j) lists the trunks whose disc overlaps it and, separately, the
  // crowns whose disc overlaps it with their height range, sorted by base, so that a ray skips the crowns out
  // of its height range inside the cell (crowns are wide, and most rays at flight height pass below most of
  // them).
  struct CrownItem {
    double base_m, top_m;  // the crown's height range [crown base, height]
    double slope;          // crown radius / (height - crown base): the radius at z is slope (top - z)
    std::uint32_t tree;
  };
  struct CellBounds {
    double trunk_top_m;             // highest trunk of the cell, -inf without trunks
    double crown_lo_m, crown_hi_m;  // lowest crown base and highest top of the cell, empty without crowns
  };
  double cell_m_ = 1.5;
  Eigen::Vector2d grid_min_m_{0.0, 0.0};
  int cells_x_ = 0, cells_y_ = 0;
  // CSR: the trunks of cell c are trunk_items_[trunk_start_[c] .. trunk_start_[c + 1]), the crowns likewise.
  std::vector<std::uint32_t> trunk_start_, crown_start_;
  std::vector<std::uint32_t> trunk_items_;
  std::vector<CrownItem> crown_items_;
  std::vector<CellBounds> cell_bounds_;
};

}  // namespace scrollgrid::sim
