#pragma once
// Forests in the style of forest_gen (REFERENCE.md): trees placed uniformly and independently over a square,
// each a vertical trunk cylinder with a conical crown, one of six shapes scaled by s ~ U(0.3, 1); a ground
// plane at z = 0. Exact clearance and ray queries against this true geometry.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"

namespace scrollgrid::sim {

using Point3 = Eigen::Vector3d;

struct Tree {
  Eigen::Vector2d position_m{0.0, 0.0};
  double trunk_radius_m = 0.3;
  double height_m = 12.0;       // top of trunk and crown
  double crown_base_m = 2.0;    // crown from here to height_m
  double crown_radius_m = 3.0;  // at the crown base, narrowing linearly to 0 at the top
  int shape = 0;         // index into the six shapes (texture variety; geometry is in the fields above)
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

struct ForestParams {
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

class Forest {
 public:
  static Result<Forest> generate(const ForestParams& params);
  explicit Forest(std::vector<Tree> trees, double side_m);

  const std::vector<Tree>& trees() const { return trees_; }
  double sideM() const { return side_m_; }
  // Signed distance from p to the nearest tree surface (negative inside a tree); the ground is not an
  // obstacle here (its clearance is p.z()).
  double clearanceM(const Point3& p) const;
  // Index of the tree nearest to p (by clearanceM), -1 when there are none.
  int nearestTree(const Point3& p) const;
  // Distance along the unit direction dir from origin to the first surface (trees or ground z = 0) within
  // max_range_m, or nullopt. 0 when origin is inside a tree or below the ground.
  std::optional<double> raycast(const Point3& origin, const Point3& dir, double max_range_m) const;
  // The same with what was hit.
  std::optional<RayHit> raycastHit(const Point3& origin, const Point3& dir, double max_range_m) const;
  // raycastHit testing every tree, without the spatial index (the oracle of the index in tests).
  std::optional<RayHit> raycastHitBruteForce(const Point3& origin, const Point3& dir,
                                             double max_range_m) const;
  double maxTreeHeightM() const { return max_height_m_; }

 private:
  void buildIndex();
  // The first hit on a tree part along the ray that comes before best (initially the ground or nothing),
  // found with the index; replaces best.
  struct PartHit;
  void nearestTreePart(const Point3& o, const Point3& d, PartHit& best) const;

  std::vector<Tree> trees_;
  double side_m_ = 50.0;
  double max_height_m_ = 0.0;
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
