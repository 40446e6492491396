#pragma once
// The geometry of a mesh forest: instances of the tree models (position, yaw, uniform scale, as Gazebo
// places forest_gen's models) and, for an OctoMap world, its occupied leaves as boxes; one BVH over the
// instances' and boxes' world bounds, each model with its own BVH in its frame: exact distances, and exact
// first hits on boxes. Rays on the trees are cast with Embree over all the instances' triangles in world
// coordinates, single precision, built on the first ray (docs/SIMULATOR.md says why and what it costs).
// Brute-force twins in double precision for the tests.

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "scrollgrid/sim/bvh.h"
#include "scrollgrid/sim/tree_mesh.h"

namespace scrollgrid::sim {

struct MeshInstance {
  int model = 0;  // index into TreeModels
  Eigen::Vector2d position_m{0.0, 0.0};
  double yaw_rad = 0.0;
  double scale = 1.0;
};

struct SceneHit {
  double t_m = 0.0;
  int instance = -1;                      // index of the instance, -1 for a box
  bool bark = false;                      // on a model's trunk
  Eigen::Vector3d normal{0.0, 0.0, 1.0};  // unit, facing the ray
};

class MeshScene {
 public:
  MeshScene(std::shared_ptr<const TreeModels> models, std::vector<MeshInstance> instances,
            std::vector<Aabb> boxes = {});

  const TreeModels& models() const { return *models_; }
  const std::shared_ptr<const TreeModels>& sharedModels() const { return models_; }
  const std::vector<MeshInstance>& instances() const { return instances_; }
  const std::vector<Aabb>& boxes() const { return boxes_; }
  // The world bounds of everything in the scene (empty for an empty scene).
  Aabb bounds() const { return top_.empty() ? Aabb{} : top_.bounds(); }

  // The first hit along the unit direction d within (0, t_max]; a ray starting inside a box hits it at 0.
  std::optional<SceneHit> raycast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max) const;
  // raycast of n rays from one origin (a camera's), dirs[k] unit, each within t_max[k], into out[k]; the
  // same hits, cast in packets of 16.
  void raycastMany(const Eigen::Vector3d& o, const Eigen::Vector3d* dirs, const double* t_max, std::size_t n,
                   std::optional<SceneHit>* out) const;
  // The scene's cut by the plane z = z_m as segments in that plane: of every triangle the plane crosses
  // and the faces of every box it passes through (Forest::sectionAt).
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> sectionAt(double z_m) const;
  // Distance from p to the nearest surface: triangles unsigned, boxes signed (negative inside); max_m when
  // nothing is nearer. *nearest (if given) gets the instance (-1 for a box or nothing).
  double distanceM(const Eigen::Vector3d& p, double max_m = std::numeric_limits<double>::infinity(),
                   int* nearest = nullptr) const;
  // The same testing every triangle and box.
  std::optional<SceneHit> raycastBruteForce(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                            double t_max) const;
  double distanceBruteForceM(const Eigen::Vector3d& p, int* nearest = nullptr) const;

 private:
  struct Placed {
    double cos_yaw, sin_yaw, scale;
    Eigen::Vector3d offset;                                      // (x, y, 0)
    Eigen::Vector3d toModel(const Eigen::Vector3d& w) const;     // a world point in the model's frame
    Eigen::Vector3d dirToModel(const Eigen::Vector3d& w) const;  // a world direction (rotation only)
    Eigen::Vector3d dirToWorld(const Eigen::Vector3d& m) const;
  };
  // The hit of item i (instance, in double precision testing every triangle, or box) before t_max.
  std::optional<SceneHit> hitItem(std::uint32_t i, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                  double t_max) const;
  // The hit on triangle prim of Embree's scene.
  std::optional<SceneHit> treeHit(unsigned prim, const Eigen::Vector3d& world_normal, double t_m,
                                  const Eigen::Vector3d& d) const;
  // Lowers *best to the first box hit before it.
  void boxHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t_max,
              std::optional<SceneHit>* best) const;
  double itemDistanceM(std::uint32_t i, const Eigen::Vector3d& p, double max_m, bool brute_force) const;

  struct RayScene;  // Embree's device and scenes
  const RayScene& rayScene() const;

  std::shared_ptr<const TreeModels> models_;
  std::vector<MeshInstance> instances_;
  mutable std::once_flag ray_scene_once_;
  mutable std::shared_ptr<const RayScene> ray_scene_;
  std::vector<Placed> placed_;
  std::vector<Aabb> boxes_;
  Bvh top_;  // items: instances 0 .. n-1, then boxes n ..
};

// Signed distance from p to a box (negative inside) and the ray's entry into it (0 from inside).
double boxSignedDistance(const Aabb& box, const Eigen::Vector3d& p);
std::optional<SceneHit> rayBox(const Aabb& box, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                               double t_max);

}  // namespace scrollgrid::sim
