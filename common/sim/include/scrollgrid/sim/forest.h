#pragma once
// Forests in the style of forest_gen (REFERENCE.md): trees placed uniformly and independently over a square,
// each a vertical trunk cylinder with a conical crown, scaled by s ~ U(0.3, 1); a ground plane at z = 0.
// Exact clearance and ray queries against this true geometry.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "scrollgrid/base/status.h"

namespace scrollgrid::sim {

using Point3 = Eigen::Vector3d;

struct Tree {
  Eigen::Vector2d position_m{0.0, 0.0};
  double trunk_radius_m = 0.3;
  double height_m = 12.0;       // top of trunk and crown
  double crown_base_m = 2.0;    // crown from here to height_m
  double crown_radius_m = 3.0;  // at the crown base, narrowing linearly to 0 at the top
};

struct ForestParams {
  double side_m = 50.0;        // square [0, side] x [0, side]
  double density_per_m2 = 0.1; // trees per square metre
  double min_scale = 0.3;
  double max_scale = 1.0;
  std::uint64_t seed = 1;
  Status validate() const;
};

class Forest {
 public:
  static Result<Forest> generate(const ForestParams& params);
  explicit Forest(std::vector<Tree> trees, double side_m) : trees_(std::move(trees)), side_m_(side_m) {}

  const std::vector<Tree>& trees() const { return trees_; }
  double sideM() const { return side_m_; }
  // Distance from p to the nearest tree surface (negative inside a tree); the ground is not an obstacle here.
  double clearanceM(const Point3& p) const;
  // Distance along the unit direction dir from origin to the first surface (trees or ground z = 0) within
  // max_range_m, or nullopt.
  std::optional<double> raycast(const Point3& origin, const Point3& dir, double max_range_m) const;

 private:
  std::vector<Tree> trees_;
  double side_m_ = 50.0;
};

}  // namespace scrollgrid::sim
