// Triangle queries against naive references, the BVH against brute force, and forest_gen's tree models
// as its README measures them.

#include "scrollgrid/sim/tree_mesh.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "support/random.h"

namespace scrollgrid::sim {
namespace {

using Eigen::Vector3d;

Vector3d randomPoint(std::mt19937_64& rng, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  return {u(rng), u(rng), u(rng)};
}

Triangle randomTriangle(std::mt19937_64& rng, double half, double size) {
  const Vector3d c = randomPoint(rng, half);
  return {c + randomPoint(rng, size), c + randomPoint(rng, size), c + randomPoint(rng, size)};
}

// Reference distance: the plane's foot when it falls inside (barycentric by areas), else the nearest edge.
double referenceDistance(const Vector3d& p, const Triangle& t) {
  auto seg = [&](const Vector3d& a, const Vector3d& b) {
    const Vector3d e = b - a;
    const double u = std::clamp((p - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    return (p - (a + u * e)).norm();
  };
  const double edges = std::min({seg(t.a, t.b), seg(t.b, t.c), seg(t.c, t.a)});
  const Vector3d n = (t.b - t.a).cross(t.c - t.a).normalized();
  const Vector3d foot = p - n.dot(p - t.a) * n;
  const double area = (t.b - t.a).cross(t.c - t.a).norm();
  const double sum = (t.b - foot).cross(t.c - foot).norm() + (t.c - foot).cross(t.a - foot).norm() +
                     (t.a - foot).cross(t.b - foot).norm();
  if (sum <= area * (1.0 + 1e-12)) return std::min(edges, std::abs(n.dot(p - t.a)));
  return edges;
}

// Reference ray hit: the plane's parameter, then the foot inside by areas.
std::optional<double> referenceRay(const Vector3d& o, const Vector3d& d, const Triangle& t) {
  const Vector3d n = (t.b - t.a).cross(t.c - t.a);
  const double dn = d.dot(n);
  if (std::abs(dn) < 1e-12 * n.norm()) return std::nullopt;
  const double s = (t.a - o).dot(n) / dn;
  if (s <= 0.0) return std::nullopt;
  const Vector3d x = o + s * d;
  const double area = n.norm();
  const double sum =
      (t.b - x).cross(t.c - x).norm() + (t.c - x).cross(t.a - x).norm() + (t.a - x).cross(t.b - x).norm();
  if (sum > area * (1.0 + 1e-9)) return std::nullopt;
  return s;
}

TEST(PointTriangle, MatchesTheReferenceOnRandomCases) {
  std::mt19937_64 rng = test::seededRng(71);
  for (int i = 0; i < 20000; ++i) {
    const Triangle t = randomTriangle(rng, 1.0, 1.0);
    const Vector3d p = randomPoint(rng, 2.0);
    const double sut = std::sqrt(pointTriangleSquaredDistance(p, t));
    ASSERT_NEAR(sut, referenceDistance(p, t), 1e-9) << "case " << i;
  }
}

TEST(PointTriangle, DegenerateTriangleIsItsSegment) {
  const Triangle t{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_NEAR(std::sqrt(pointTriangleSquaredDistance({1.5, 1.0, 0.0}, t)), 1.0, 1e-12);
  EXPECT_NEAR(std::sqrt(pointTriangleSquaredDistance({3.0, 0.0, 0.0}, t)), 1.0, 1e-12);
}

TEST(RayTriangle, MatchesTheReferenceOnRandomCases) {
  std::mt19937_64 rng = test::seededRng(72);
  int hits = 0, checked = 0;
  for (int i = 0; i < 20000; ++i) {
    const Triangle t = randomTriangle(rng, 0.5, 1.0);
    const Vector3d o = randomPoint(rng, 3.0);
    const Vector3d d = (randomPoint(rng, 0.5) - o).normalized();
    const std::optional<double> sut = rayTriangle(o, d, t, 100.0);
    const std::optional<double> ref = referenceRay(o, d, t);
    // Near the edges the two formulas may disagree by rounding: judge only clear cases.
    if (ref.has_value() != sut.has_value()) {
      const double margin = referenceDistance(o + (ref ? *ref : *sut) * d, t);
      ASSERT_LT(margin, 1e-6) << "case " << i;
      continue;
    }
    ++checked;
    if (sut) {
      ++hits;
      ASSERT_NEAR(*sut, *ref, 1e-9) << "case " << i;
    }
  }
  EXPECT_GT(hits, 2000);
  EXPECT_GT(checked, 19900);
}

TEST(RayTriangle, RespectsTheRangeAndTheDirection) {
  const Triangle t{{1, -1, -1}, {1, 1, -1}, {1, 0, 2}};
  EXPECT_NEAR(rayTriangle({0, 0, 0}, {1, 0, 0}, t, 10.0).value(), 1.0, 1e-15);
  EXPECT_FALSE(rayTriangle({0, 0, 0}, {1, 0, 0}, t, 0.5).has_value());
  EXPECT_FALSE(rayTriangle({0, 0, 0}, {-1, 0, 0}, t, 10.0).has_value());
  EXPECT_NEAR(rayTriangle({2, 0, 0}, {-1, 0, 0}, t, 10.0).value(), 1.0, 1e-15);  // the back face
}

TriangleMesh randomSoup(std::uint64_t salt, int n) {
  std::mt19937_64 rng = test::seededRng(salt);
  std::vector<Triangle> tris;
  for (int i = 0; i < n; ++i) tris.push_back(randomTriangle(rng, 5.0, 0.4));
  return TriangleMesh(std::move(tris));
}

TEST(TriangleMesh, DistanceEqualsBruteForce) {
  const TriangleMesh sut = randomSoup(75, 3000);
  std::mt19937_64 rng = test::seededRng(76);
  for (int i = 0; i < 3000; ++i) {
    const Vector3d p = randomPoint(rng, 8.0);
    const double ref = sut.distanceBruteForceM(p);
    ASSERT_EQ(sut.distanceM(p), ref) << "point " << i;
    // The pruned search: exact below the bound, at least the bound above it.
    const double bound = 0.3;
    if (ref < bound)
      ASSERT_EQ(sut.distanceM(p, bound), ref) << "point " << i;
    else
      ASSERT_GE(sut.distanceM(p, bound), bound) << "point " << i;
    ASSERT_EQ(sut.within(p, 0.25), ref <= 0.25) << "point " << i;
  }
}

TEST(TriangleMesh, IdenticalTrianglesAndEmptyMeshes) {
  std::vector<Triangle> same(100, Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  const TriangleMesh sut(same);
  EXPECT_NEAR(sut.raycastBruteForce({0.2, 0.2, 1.0}, {0, 0, -1}, 5.0).value().t_m, 1.0, 1e-15);
  EXPECT_EQ(sut.raycastBruteForce({0.2, 0.2, 1.0}, {0, 0, -1}, 5.0)->triangle, 0u);  // ties: the lowest index
  EXPECT_NEAR(sut.distanceM({0.2, 0.2, 2.0}), 2.0, 1e-15);
  const TriangleMesh empty{std::vector<Triangle>{}};
  EXPECT_FALSE(empty.raycastBruteForce({0, 0, 0}, {1, 0, 0}, 10.0).has_value());
  EXPECT_EQ(empty.distanceM({0, 0, 0}), std::numeric_limits<double>::infinity());
}

TEST(Bvh, EveryItemIsReachableByItsOwnBox) {
  std::mt19937_64 rng = test::seededRng(77);
  std::vector<Aabb> boxes;
  for (int i = 0; i < 500; ++i) {
    Aabb b;
    const Vector3d c = randomPoint(rng, 10.0);
    b.grow(c), b.grow(c + randomPoint(rng, 0.5));
    boxes.push_back(b);
  }
  for (int leaf : {1, 4, 16}) {
    const Bvh sut(boxes, leaf);
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      const Vector3d c = 0.5 * (boxes[i].lo + boxes[i].hi);
      bool seen = false;
      sut.nearest(c, 1e-6, [&](std::uint32_t item, double&) { seen = seen || item == i; });
      ASSERT_TRUE(seen) << "item " << i << " leaf size " << leaf;
    }
  }
}

std::string forestGenModels() { return std::string(SCROLLGRID_FOREST_GEN_DIR) + "/models_low_res"; }

TEST(TreeModels, LoadAsTheGeneratorsReadmeMeasuresThem) {
  const Result<std::shared_ptr<const TreeModels>> sut = TreeModels::load(forestGenModels());
  ASSERT_TRUE(sut.isOk()) << sut.status().message();
  const double heights[] = {12.25, 11.67, 12.28, 9.47, 11.88, 14.85};
  // The README counts every face: these triangles and 1 777, 2 006, 2 194, 1 788, 2 580 and 2 309 lines.
  const std::size_t triangles[] = {4078, 4606, 4896, 4088, 9204, 4692};
  for (int i = 0; i < kNumTreeModels; ++i) {
    const TreeModel& m = sut.value()->model(i);
    EXPECT_EQ(m.name, "Tree" + std::to_string(i + 1));
    EXPECT_NEAR(m.height_m, heights[i], 0.006) << m.name;
    EXPECT_EQ(m.mesh.triangles().size(), triangles[i]) << m.name;
    EXPECT_NEAR(m.mesh.bounds().lo.z(), 0.0, 0.3) << m.name << ": the trunk's foot is on the ground";
    EXPECT_GT(m.trunk_radius_m, 0.05) << m.name;
    EXPECT_LT(m.trunk_radius_m, 0.6) << m.name;
    EXPECT_GT(m.crown_base_m, 0.0) << m.name;
    EXPECT_LT(m.crown_base_m, m.height_m) << m.name;
    EXPECT_GT(m.max_radius_m, 1.0) << m.name;
    // Z up: the tree is taller than wide.
    const Vector3d extent = m.mesh.bounds().hi - m.mesh.bounds().lo;
    EXPECT_GT(extent.z(), std::max(extent.x(), extent.y())) << m.name;
  }
}

TEST(TreeModels, StandardCopyIsLoadedOnceAndShared) {
  const auto a = TreeModels::standard(), b = TreeModels::standard();
  ASSERT_TRUE(a.isOk()) << a.status().message();
  EXPECT_EQ(a.value().get(), b.value().get());
}

TEST(TreeModels, MissingOrBrokenFilesAreRefusedNamingTheFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "scrollgrid_tree_models_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  Result<std::shared_ptr<const TreeModels>> sut = TreeModels::load(dir.string());
  ASSERT_FALSE(sut.isOk());
  EXPECT_NE(sut.status().message().find("Tree1.dae"), std::string::npos) << sut.status().message();
  EXPECT_NE(sut.status().message().find("no such file"), std::string::npos) << sut.status().message();
  for (int i = 1; i <= kNumTreeModels; ++i)
    std::filesystem::copy_file(forestGenModels() + "/Tree" + std::to_string(i) + ".dae",
                               dir / ("Tree" + std::to_string(i) + ".dae"));
  {
    std::ofstream broken(dir / "Tree3.dae", std::ios::trunc);
    broken << "<?xml version=\"1.0\"?><COLLADA><libr";
  }
  sut = TreeModels::load(dir.string());
  ASSERT_FALSE(sut.isOk());
  EXPECT_NE(sut.status().message().find("Tree3.dae"), std::string::npos) << sut.status().message();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace scrollgrid::sim
