#include "scrollgrid/sim/world.h"

#include <cmath>
#include <filesystem>

#include "scrollgrid/sim/octomap_world.h"
#include "scrollgrid/sim/tree_mesh.h"
#include "scrollgrid/sim/world_file.h"

namespace scrollgrid::sim {

Result<WorldFormat> worldFormatOf(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".world" || ext == ".sdf") return WorldFormat::kSdf;
  if (ext == ".bt") return WorldFormat::kOctomap;
  return Status::invalid("world " + path + ": unknown format '" + ext +
                         "' (a Gazebo world .world or .sdf, or an OctoMap .bt)");
}

Result<Forest> loadWorld(const std::string& path) {
  Result<WorldFormat> format = worldFormatOf(path);
  if (!format) return format.status();
  if (format.value() == WorldFormat::kOctomap) {
    Result<OctomapWorld> map = readOctomap(path);
    if (!map) return map.status();
    const Box& b = map.value().bounds;
    const double side = std::max(b.max_m.x() - b.min_m.x(), b.max_m.y() - b.min_m.y());
    if (!(side > 0.0)) return Status::invalid("world " + path + ": the OctoMap's bounds are empty");
    return Forest::fromOctomap(map.value(), -b.min_m.head<2>(), side);
  }
  Result<std::vector<TreePlacement>> placements = readWorldFile(path);
  if (!placements) return placements.status();
  double half = 0.0;
  for (const TreePlacement& p : placements.value()) half = std::max(half, p.position_m.cwiseAbs().maxCoeff());
  const double side = std::max(1.0, std::ceil(2.0 * half));
  std::vector<Tree> trees;
  trees.reserve(placements.value().size());
  for (const TreePlacement& p : placements.value()) {
    Tree t;
    t.shape = p.mesh;
    t.position_m = p.position_m + Eigen::Vector2d::Constant(side / 2.0);
    t.yaw_rad = p.yaw_rad;
    t.scale = p.scale;
    trees.push_back(t);
  }
  Result<Forest> forest = Forest::withMeshTrees(std::move(trees), side);
  if (!forest) return Status::invalid("world " + path + ": " + forest.status().message());
  return forest;
}

Status saveWorld(const std::string& path, const Forest& forest) {
  if (forest.isOctomap())
    return Status::invalid("world " + path + ": an OctoMap world has no trees to write");
  std::vector<TreePlacement> placements;
  placements.reserve(forest.trees().size());
  for (const Tree& t : forest.trees())
    placements.push_back(
        {t.shape, t.position_m - Eigen::Vector2d::Constant(forest.sideM() / 2.0), t.yaw_rad, t.scale});
  if (placements.empty()) return Status::invalid("world " + path + ": the forest has no trees");
  if (Status s = writeWorldFile(path, placements); !s) return s;
  const std::filesystem::path models = std::filesystem::path(path).parent_path() / "models_low_res";
  std::error_code ec;
  if (!std::filesystem::exists(std::filesystem::symlink_status(models, ec))) {
    std::filesystem::create_directory_symlink(std::filesystem::absolute(TreeModels::standardDirectory()),
                                              models, ec);
    if (ec)
      return Status::invalid("world " + path + ": cannot link the tree models beside it: " + ec.message());
  }
  return Status::ok();
}

}  // namespace scrollgrid::sim
