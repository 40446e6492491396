#pragma once
// Triangle meshes with exact ray and distance queries (a BVH, with brute-force twins for the tests), and
// forest_gen's six fir-tree models loaded from its COLLADA files (common/sim/data/forest_gen, BSD licence
// and provenance beside them).
//
// A model's frame is forest_gen's: metres, Z up, the trunk's foot at the origin. Gazebo places a model
// with pose (x, y, 0, 0, 0, yaw) and a uniform scale s: world = Rz(yaw) * s * model + (x, y, 0).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/base/status.h"
#include "scrollgrid/sim/bvh.h"

namespace scrollgrid::sim {

struct Triangle {
  Eigen::Vector3d a, b, c;
  Aabb box() const;
};

// The ray o + t d hits the triangle (either side) at some t in (0, t_max]: that t, else nullopt.
std::optional<double> rayTriangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Triangle& tri,
                                  double t_max);
// Squared distance from p to the closest point of the triangle (its face, edges or corners).
double pointTriangleSquaredDistance(const Eigen::Vector3d& p, const Triangle& tri);

struct MeshHit {
  double t_m = 0.0;
  std::uint32_t triangle = 0;
  Eigen::Vector3d normal{0.0, 0.0, 1.0};  // unit, facing the ray's origin (surfaces are two-sided)
};

class TriangleMesh {
 public:
  TriangleMesh() = default;
  explicit TriangleMesh(std::vector<Triangle> triangles);

  const std::vector<Triangle>& triangles() const { return triangles_; }
  const Aabb& bounds() const { return bounds_; }
  // Unsigned distance from p to the surface when it is below max_m, else infinity (a pruned search).
  double distanceM(const Eigen::Vector3d& p, double max_m = std::numeric_limits<double>::infinity()) const;
  // Whether any triangle lies within r_m of p (stops at the first).
  bool within(const Eigen::Vector3d& p, double r_m) const;
  // distanceM testing every triangle (the oracle of the BVH in tests).
  double distanceBruteForceM(const Eigen::Vector3d& p) const;
  // The first hit along the ray (d need not be unit: t is in units of |d|) within (0, t_max], testing
  // every triangle in double precision: the oracle of the scene's rays (Embree, mesh_scene.h).
  std::optional<MeshHit> raycastBruteForce(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                           double t_max) const;

 private:
  MeshHit hitAt(double t, std::uint32_t tri, const Eigen::Vector3d& d) const;
  std::vector<Triangle> triangles_;
  Aabb bounds_;
  Bvh bvh_;
};

// Reads the triangles of a mesh file with assimp (COLLADA and what else it reads), with the file's unit
// and up axis applied, returned Z up in metres; line and point primitives (forest_gen's models hold some
// 1 800 lines each beside their triangles) are no surface and are left out. An error names the file and
// the reason.
Result<std::vector<Triangle>> loadMeshFile(const std::string& path);

// One of forest_gen's tree models at scale 1, with the measurements that stand for it where a simple
// shape is needed (the forest's bounding cylinders, the trees' CSV, the texture's bark).
struct TreeModel {
  std::string name;                // the file's stem: "Tree1" ... "Tree6"
  TriangleMesh mesh;               // model frame: metres, Z up, trunk foot at the origin
  std::vector<std::uint8_t> bark;  // per triangle: 1 on the trunk, 0 on branches
  double height_m = 0.0;           // top of the mesh
  double trunk_radius_m = 0.0;     // median distance from the axis of the vertices below 0.5 m (the foot)
  double crown_base_m = 0.0;       // the lowest point of the mesh farther than 2 trunk radii from the axis
  double max_radius_m = 0.0;       // the farthest point from the axis: the model lies in this cylinder
};

inline constexpr int kNumTreeModels = 6;

class TreeModels {
 public:
  // Loads Tree1.dae ... Tree6.dae from dir.
  static Result<std::shared_ptr<const TreeModels>> load(const std::string& dir);
  // The project's own copy (the directory set at build time, or $SCROLLGRID_TREE_MODELS), loaded once per
  // process and shared.
  static Result<std::shared_ptr<const TreeModels>> standard();
  static std::string standardDirectory();

  const TreeModel& model(int index) const;
  const std::string& directory() const { return directory_; }

 private:
  std::string directory_;
  std::vector<TreeModel> models_;
};

}  // namespace scrollgrid::sim
