// Forests from and to world files: a generated forest survives a Gazebo world, forest_gen's worlds and
// octomaps load into the forest's frame, and bad paths are refused naming the file.

#include "scrollgrid/sim/world.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "scrollgrid/sim/mesh_scene.h"

namespace scrollgrid::sim {
namespace {

namespace fs = std::filesystem;

std::string forestGen(const std::string& rel) { return std::string(SCROLLGRID_FOREST_GEN_DIR) + "/" + rel; }

fs::path freshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(World, GeneratedForestSurvivesItsGazeboWorld) {
  ForestParams p;
  p.seed = 12;
  const Forest forest = Forest::generate(p).value();
  const fs::path dir = freshDir("scrollgrid_world_test");
  const std::string path = (dir / "forest.world").string();
  ASSERT_TRUE(saveWorld(path, forest).isOk());
  EXPECT_TRUE(fs::is_directory(dir / "models_low_res" / "."));
  EXPECT_TRUE(fs::exists(dir / "models_low_res" / "Tree1.dae"));
  const Result<Forest> sut = loadWorld(path);
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  EXPECT_EQ(sut.value().kind(), TreeKind::kMesh);
  EXPECT_EQ(sut.value().sideM(), 50.0);
  ASSERT_EQ(sut.value().trees().size(), forest.trees().size());
  for (std::size_t i = 0; i < forest.trees().size(); ++i) {
    const Tree &a = sut.value().trees()[i], &b = forest.trees()[i];
    EXPECT_NEAR((a.position_m - b.position_m).norm(), 0.0, 1e-12) << "tree " << i;
    EXPECT_EQ(a.shape, b.shape) << "tree " << i;
    EXPECT_EQ(a.yaw_rad, b.yaw_rad) << "tree " << i;
    EXPECT_EQ(a.scale, b.scale) << "tree " << i;
  }
  fs::remove_all(dir);
}

TEST(World, ForestGensWorldAndOctomapLoadIntoTheSameSquare) {
  const Result<Forest> mesh = loadWorld(forestGen("worlds/forest0.world"));
  ASSERT_TRUE(mesh.isOk()) << mesh.status().message();
  EXPECT_EQ(mesh.value().trees().size(), 20u);
  EXPECT_EQ(mesh.value().sideM(), 10.0);
  const Result<Forest> octo = loadWorld(forestGen("octomaps/forest0.bt"));
  ASSERT_TRUE(octo.isOk()) << octo.status().message();
  EXPECT_TRUE(octo.value().isOctomap());
  EXPECT_EQ(octo.value().sideM(), 10.0);
  // The same trunks in both: at each tree's foot, 0.5 m up, the octomap holds an obstacle within a cell
  // or two of the trunk's surface.
  for (const Tree& t : mesh.value().trees()) {
    const Point3 p(t.position_m.x(), t.position_m.y(), 0.5);
    EXPECT_LT(octo.value().clearanceM(p), t.trunk_radius_m + 0.2) << "tree at " << t.position_m.transpose();
  }
}

TEST(World, BadPathsAreRefusedNamingTheFile) {
  const Result<Forest> unknown = loadWorld("/tmp/forest.obj");
  ASSERT_FALSE(unknown.isOk());
  EXPECT_NE(unknown.status().message().find("/tmp/forest.obj"), std::string::npos);
  EXPECT_NE(unknown.status().message().find("unknown format"), std::string::npos);
  for (const char* missing : {"/nonexistent/a.world", "/nonexistent/a.bt"}) {
    const Result<Forest> sut = loadWorld(missing);
    ASSERT_FALSE(sut.isOk()) << missing;
    EXPECT_NE(sut.status().message().find(missing), std::string::npos) << sut.status().message();
  }
  const Forest octo = loadWorld(forestGen("octomaps/forest0.bt")).value();
  EXPECT_FALSE(saveWorld("/tmp/scrollgrid_octomap.world", octo).isOk());
}

}  // namespace
}  // namespace scrollgrid::sim
